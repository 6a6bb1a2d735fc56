"""The sweep scenario ``quadruped-current``: the built-in quadruped in a steady current from a heading.

A case is one run of :func:`~aquawalk.quadruped.walk.run_quadruped_walk` on the sweep's parameters
with ``[robot] model = "quadruped"``: a steady, uniform current of speed ``|peak_velocity_mps|``
flowing toward ``current_heading_deg`` (0: +x, the walking direction; 90: +y, to the robot's
left), ``[current] velocity = |v| (cos h, sin h, 0)`` from the first instant, for
``duration_after_s`` seconds of simulated time. The robot walks the gait of ``[quadruped.gait]``
(the crawl by default) at ``walk_speed_mps``; at 0 it stands: its first step is put at
``start_s`` = 60 s (the parameter's largest), after the run (at most 59 s standing). The
``duration_s`` axis has no meaning here: the sweep must give it one value, stored in the rows.

A case's seed is the quadruped's sensors' noise (:mod:`aquawalk.quadruped.sensing`; with
``[quadruped.sensor] ideal = true`` the seeds give identical runs).

Outcome columns (:data:`~aquawalk.sweep.scenarios.OUTCOME_COLUMNS`):

* ``fell``: the run's fall (the trunk rolled or pitched beyond 0.6 rad, the hull below half its
  standing height, anything but a foot on the floor); ``fall_reason``: ``"tilt"``, ``"low"`` or
  ``"touch"`` for those three, None. A foot's slide is not a fall here (the biped's
  ``[outcome] slip_m`` is not applied): the foot is a sphere on the shank, and its centre, which
  the log follows, rolls about 12 mm over a stance of the crawl at 0.1 m/s in still water. A robot
  that slides but stays up survives: read ``max_slip_m``;
* ``recovered_at_s``: None (a steady current has no end to recover from); ``step_back_m``: 0;
* ``max_uzmp_error_m``: the largest distance of the Eq 8 Uzmp of the true motion
  (``uzmp_x_true``, ``uzmp_y_true``) from the gait's reference (``uzmp_x_ref``, ``uzmp_y_ref``);
* ``max_slip_m``: the largest horizontal distance of a foot, while it is in contact with the
  floor, from where it touched down;
* ``wall_time_s``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import AquawalkError, ParameterError
from ..params import Params
from .design import LEGS

FloatArray = NDArray[np.float64]

SCENARIO = "quadruped-current"
#: ``[quadruped.gait] start_s`` of a standing case: the parameter's largest value (s)
STANDING_START_S = 60.0
#: the axes of the biped's controller and rig, and the value the scenario needs (their default)
BIPED_AXES: dict[str, tuple[Any, ...]] = {
    "added_mass_scale": (1.0,),
    "damping_scale": (1.0,),
    "buoyancy_scale": (1.0,),
    "reaction": (True,),
    "strategy": ("paper",),
    "mount": ("boom",),
    "planner_model": ("full",),
    "thrust": (False,),
}
_REASONS = (("trunk tilted", "tilt"), ("trunk down", "low"), ("touched the floor", "touch"))


def current_velocity(speed_mps: float, heading_deg: float) -> tuple[float, float, float]:
    """``[current] velocity`` of a current of ``|speed_mps|`` toward ``heading_deg`` (from +x)."""
    h = math.radians(heading_deg)
    v = abs(speed_mps)
    return (v * math.cos(h), v * math.sin(h), 0.0)


def case_params(case: Any, params: Params) -> Params:
    """The parameters of a case's run: ``params`` as the quadruped, its current and gait speed."""
    speed = float(case.walk_speed_mps)
    gait: dict[str, Any] = {"speed": speed}
    if speed == 0.0:
        gait["start_s"] = STANDING_START_S
    return params.with_overrides(
        robot={"model": "quadruped"},
        quadruped={"gait": gait},
        current={"velocity": list(current_velocity(case.peak_velocity_mps, case.current_heading_deg))},
    )


def check_quadruped_current_sweep(config: Any) -> None:
    """Refuse, naming the key, what the scenario cannot run (module docstring): a biped axis with a
    value other than its default, more than one ``duration_s``, two speeds of the same size, a
    standing run of 60 s or more, a walk speed the gait refuses; then build the model once."""
    for axis, default in BIPED_AXES.items():
        values = tuple(getattr(config, axis))
        if values != default:
            raise ParameterError(
                f"sweep.{axis}",
                list(values),
                f"must be {_toml(default)} for scenario '{SCENARIO}' (an axis of the biped)",
            )
    if config.push_start_s != 1.0:
        raise ParameterError(
            "sweep.push_start_s",
            config.push_start_s,
            f"must be 1.0 (unset) for scenario '{SCENARIO}' (the current is steady from the start)",
        )
    if len(config.duration_s) != 1:
        raise ParameterError(
            "sweep.duration_s",
            list(config.duration_s),
            f"must be one value for scenario '{SCENARIO}' (the current is steady; the run lasts "
            "duration_after_s)",
        )
    sizes = [abs(v) for v in config.peak_velocity_mps]
    if len(set(sizes)) != len(sizes):
        raise ParameterError(
            "sweep.peak_velocity_mps",
            list(config.peak_velocity_mps),
            f"must be distinct in size for scenario '{SCENARIO}' (the current's speed is |v|)",
        )
    if 0.0 in config.walk_speed_mps and config.duration_after_s >= STANDING_START_S:
        raise ParameterError(
            "sweep.duration_after_s",
            config.duration_after_s,
            f"must be < {STANDING_START_S:g} s with walk_speed_mps 0 (a standing run never steps: "
            f"its first step is at {STANDING_START_S:g} s)",
        )
    from ..sweep.case import Case

    probe = Case(SCENARIO, 0.0, 1.0, 1.0, 1.0, 1.0, True, 0, 0.0, "")
    params = config.params
    for i, speed in enumerate(config.walk_speed_mps):
        try:
            params = case_params(dataclasses.replace(probe, walk_speed_mps=speed), config.params)
        except ParameterError as err:
            raise ParameterError(f"sweep.walk_speed_mps[{i}]", speed, f"the gait refuses it: {err}") from err
    from .model import compile_model

    try:
        compile_model(params)
    except AquawalkError as err:
        raise AquawalkError(f"sweep: every case of scenario '{SCENARIO}' would fail: {err}") from err


def _toml(values: tuple[Any, ...]) -> str:
    return "[" + ", ".join(str(v).lower() if isinstance(v, bool) else repr(v) for v in values) + "]"


def fall_word(reason: str | None) -> str | None:
    """The short word of a run's ``fall_reason`` (module docstring)."""
    if reason is None:
        return None
    for prefix, word in _REASONS:
        if prefix in reason:
            return word
    return "fall"


def max_contact_slip(log: dict[str, FloatArray]) -> float:
    """The largest horizontal distance of a foot in contact from where it touched down (m)."""
    best = 0.0
    for leg in LEGS:
        on = log[f"{leg}_contact"] > 0.0
        if not np.any(on):
            continue
        x, y = log[f"{leg}_foot_x"], log[f"{leg}_foot_y"]
        rows = np.arange(on.size)
        touch = on & ~np.concatenate([[False], on[:-1]])
        first = np.maximum.accumulate(np.where(touch, rows, 0))  # the touchdown of each row's contact
        slide = np.hypot(x - x[first], y - y[first])[on]
        best = max(best, float(np.max(slide)))
    return best


def max_uzmp_error(log: dict[str, FloatArray]) -> float:
    """The largest distance of the Eq 8 Uzmp (true motion) from the gait's reference (m)."""
    err = np.hypot(log["uzmp_x_true"] - log["uzmp_x_ref"], log["uzmp_y_true"] - log["uzmp_y_ref"])
    err = err[np.isfinite(err)]
    if err.size == 0:
        raise AquawalkError("the run is too short for the Uzmp of Eq 8 (fewer than 3 log rows)")
    return float(np.max(err))


def run_quadruped_current_case(case: Any, params: Params) -> dict[str, Any]:
    """Sweep scenario ``quadruped-current``: one run of ``case`` (module docstring)."""
    from .walk import run_quadruped_walk

    start = time.perf_counter()
    p = case_params(case, params)
    run = run_quadruped_walk(p, float(case.duration_after_s), seed=int(case.seed))
    if run.summary.get("interrupted"):
        raise AquawalkError("the run was interrupted")
    return {
        "fell": bool(run.summary["fell"]),
        "fall_reason": fall_word(run.summary.get("fall_reason")),
        "recovered_at_s": None,
        "step_back_m": 0.0,
        "max_uzmp_error_m": max_uzmp_error(run.log),
        "max_slip_m": max_contact_slip(run.log),
        "wall_time_s": time.perf_counter() - start,
    }


__all__ = [
    "BIPED_AXES",
    "SCENARIO",
    "STANDING_START_S",
    "case_params",
    "check_quadruped_current_sweep",
    "current_velocity",
    "fall_word",
    "max_contact_slip",
    "max_uzmp_error",
    "run_quadruped_current_case",
]
