"""One definition of a valid parameter set: what ``walk``, ``recover``, ``plan`` and ``model`` build.

:func:`check_params` builds what those commands build from a parameter set before they simulate,
so that ``aquawalk params --check`` refuses exactly what they refuse, with the same one-line
message naming the key to change:

- the robot's geometry and leg reach and the fluid-velocity sensor's stability
  (:func:`aquawalk.robot.check_robot`, run by the model builder and the simulator), and the
  contact switches (:func:`aquawalk.robot.check_walking`, run by every closed-loop run);
- every planner (``plan --method``) and every planner model (``recover --planner-model``), each
  MPC checked for closed-loop stability (an MPC unstable for a changed ``[body]`` names the body key);
- the walk's gait and the walking controller (its period against the planner's sample time);
- the MuJoCo model, compiled.

They are built in the order ``walk`` builds them (its controller first, then the twin), so that a
file wrong in several ways names the key ``walk`` names. Building them takes about a second at
most (the MPC horizons are bounded, :data:`aquawalk.params.planner.MAX_HORIZON`, for this);
nothing is simulated.
"""

from __future__ import annotations

from .errors import ParameterError
from .params import Params


def check_params(params: Params) -> None:
    """Raise the :class:`~aquawalk.errors.ParameterError` that a command would raise for ``params``."""
    from .control.controller import WalkingController
    from .experiments.walk import walking_gait
    from .planning.factory import make_planner
    from .planning.methods import METHODS
    from .planning.planner import PLANNER_MODELS
    from .robot import check_robot, check_walking
    from .sim.model import compile_model

    # in the order ``walk`` builds them, so that a file wrong in several ways names the key walk
    # names: the controller (its planner), the twin (the simulator's robot checks), the contacts
    WalkingController(params, walking_gait(params, 54.0))
    check_robot(params)
    check_walking(params)
    for method in METHODS:
        make_planner(params, method)
    for model in PLANNER_MODELS:
        make_planner(params, "mpc", model)
    try:
        compile_model(params)
    except ValueError as err:  # MuJoCo's compiler: a model it cannot build from these numbers
        if isinstance(err, ParameterError):
            raise
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ParameterError("robot", first, "MuJoCo cannot compile the twin from these values") from err
