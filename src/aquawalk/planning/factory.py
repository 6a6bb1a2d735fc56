"""Build a planner by name: ``make_planner(params, method, model)``."""

from __future__ import annotations

from ..errors import ParameterError
from ..hydro import UnderwaterPendulum
from ..params import Params, changed_fields
from .methods import METHODS
from .mpc import MpcPlanner
from .mpc_constrained import ConstrainedMpcPlanner
from .planner import JerkModel, Planner, planner_pendulum
from .preview import PreviewPlanner


def method_dt(params: Params, method: str) -> float:
    """The sample time (s) of a method: ``[preview] dt`` for preview control, else ``[mpc] dt``."""
    check_method(method)
    return params.preview.dt if method == "preview" else params.mpc.dt


def check_method(method: str) -> None:
    if method not in METHODS:
        raise ParameterError("method", method, "must be one of " + ", ".join(repr(m) for m in METHODS))


def make_planner(params: Params, method: str = "mpc", model: str = "full") -> Planner:
    """A planner of ``method`` (``mpc``, ``mpc-constrained``, ``preview``) believing in ``model``.

    ``model`` is ``full`` (the Uzmp), ``damping-only`` or ``terrestrial``; the linearization speed
    is ``[mpc] linearization_speed``. The slip limit of the constrained MPC (Eq 24) is the real
    body's, whatever the model. Raises :class:`ParameterError` for an unknown name or an MPC whose
    closed loop would be unstable.
    """
    check_method(method)
    pendulum = planner_pendulum(params, model)
    jm = JerkModel.build(pendulum, params.mpc.linearization_speed, method_dt(params, method))
    try:
        if method == "mpc":
            return MpcPlanner(jm, params.mpc)
        if method == "mpc-constrained":
            slip = UnderwaterPendulum.from_params(params).slip_velocity_limit()
            return ConstrainedMpcPlanner(jm, params.mpc, slip)
        return PreviewPlanner(jm, params.preview)
    except ParameterError as err:
        raise _name_what_changed(params, err) from None


#: The keys of the planner's model of the robot (Eq 8-12): a planner unstable for a body names them.
MODEL_KEYS: tuple[str, ...] = (
    "body.mass",
    "body.added_mass",
    "body.com_height",
    "body.buoyancy_factor",
    "body.linear_damping",
    "body.quadratic_damping",
    "fluid.gravity",
    "mpc.linearization_speed",
)


def _name_what_changed(params: Params, err: ParameterError) -> ParameterError:
    """An MPC found unstable names the body's changed key when the body, not ``[mpc]``, changed."""
    if err.name != "mpc":
        return err
    changed = changed_fields(params, MODEL_KEYS)
    if not changed:
        return err
    name = changed[0]
    others = f" (with {', '.join(changed[1:])} changed too)" if len(changed) > 1 else ""
    return ParameterError(
        name,
        params.value(name),
        f"the MPC ([mpc] {err.value}) is unstable for this robot{others}: {err.valid}; "
        "or change the [body] keys back",
    )
