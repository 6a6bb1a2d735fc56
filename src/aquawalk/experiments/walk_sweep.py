"""The sweep scenario ``walk``: one walk of the ``walk --speed V`` gait per case, thrust on or off.

A case walks the gait of :func:`~aquawalk.experiments.speed.speed_gait` at its ``walk_speed_mps``
(m/s) with ``[thrust] enabled = thrust``, on its mount and with the controller's believed model
scaled as in the ``recover`` scenario, for ``push_start_s + duration_s + duration_after_s``
seconds of simulated time (steps as many as fit). A case with a non-zero ``peak_velocity_mps``
is pushed while it walks, as the ``recover`` scenario pushes a standing robot (from
``push_start_s``, default 1 s, the case's signed peak and duration); with ``peak_velocity_mps = 0`` the
water stays still and ``duration_s`` only sets the length of the walk.

Outcome columns (:data:`~aquawalk.sweep.scenarios.OUTCOME_COLUMNS`): ``fell`` and
``fall_reason`` as for every closed-loop run (``"slip"``: a foot slid more than
``[outcome] slip_m``; ``"workspace"``: a leg could not reach); ``recovered_at_s`` is null (a walk
does not come back to rest); ``step_back_m`` 0; ``max_uzmp_error_m`` and ``max_slip_m`` as in
``recover``; and ``trunk_speed_mps``, the trunk's mean speed over the full steps (the
``steady_stepping_speed_mps`` of ``walk --json``; null when the walk stopped before one).

A walk *succeeds* when it ran to its end without a fall; the summary's
``fastest_walk_without_slide_mps`` gives, per thrust setting, the fastest speed of the grid such
that it and every slower one succeeded in every other setting swept.
"""

from __future__ import annotations

import time
from typing import Any

from ..errors import ParameterError
from ..params import Params
from .recover import (
    SWEEP_PUSH_START_S,
    believed_params,
    case_controller_config,
    check_believed_models,
    max_uzmp_error,
    sweep_case_params,
)
from .speed import speed_gait
from .walk import mean_stepping_speed, run_walk


def check_walk_sweep(config: Any) -> None:
    """The ``walk`` scenario's checks of a sweep: every ``walk_speed_mps`` > 0 and a gait for it,
    then the ``recover`` scenario's model checks (the twin and each believed model's controller)."""
    for i, v in enumerate(config.walk_speed_mps):
        if not v > 0.0:
            raise ParameterError(
                f"sweep.walk_speed_mps[{i}]", v, "must be > 0 m/s for scenario 'walk' (0 is standing)"
            )
        speed_gait(config.params, v)
    check_believed_models(config)


def run_walk_case(case: Any, params: Params) -> dict[str, Any]:
    """Sweep scenario ``walk``: one walk of ``case`` on the closed loop (module docstring)."""
    start = time.perf_counter()
    t_push = float(getattr(case, "push_start_s", SWEEP_PUSH_START_S))
    true = speed_gait(sweep_case_params(case, params), float(case.walk_speed_mps))
    belief = believed_params(true, case.added_mass_scale, case.damping_scale, case.buoyancy_scale)
    res = run_walk(
        true,
        believed=belief,
        duration_s=t_push + case.duration_s + case.duration_after_s,
        config=case_controller_config(case),
        seed=int(case.seed),
    )
    return {
        "fell": res.run.fell,
        "fall_reason": res.run.fall_reason,
        "recovered_at_s": None,
        "step_back_m": 0.0,
        "max_uzmp_error_m": max_uzmp_error(res.run.log),
        "max_slip_m": res.run.max_foot_slip_m,
        "wall_time_s": time.perf_counter() - start,
        "trunk_speed_mps": mean_stepping_speed(res.run.log, res.gait, steady=True),
    }


__all__ = ["check_walk_sweep", "run_walk_case"]
