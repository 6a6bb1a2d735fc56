"""Experiment 2, balance recovery (Section 3.2, Figs 23-27): pushes of water and the reaction step.

The robot stands (feet together, ``[gait]`` settings) while the current of ``[current]`` flows.
With no pulse in ``[current]`` the default is the paper's two pushes along -x
(:func:`aquawalk.sim.current.paper_pushes`: -0.15 m/s peaking at t = 0 s, -0.2 m/s from t = 5 s,
0.3 s rise, 1.5 s long; the paper gives only the peaks and the times). The controller senses the
flow with the Fig 11 sensor, detects each push (Eq 13-14, ``[reaction]``), moves its Uzmp
reference by Uzmp_aux and, when that leaves the feet's support, steps back (Fig 26).

Per disturbance the run reports its start, the signed peak of the sensed flow over the first
``[reaction] window_s``, the Uzmp_aux reference (Eq 14), the step actually made (``step_back_m``:
the stepping foot's measured displacement along x, negative backwards; 0 without a step) and
``recovered_at_s``: the first time (run clock, s) after the window closes, and before the next
disturbance, from which the CoM speed stays under ``[outcome] recovered_speed_mps`` and
``|Uzmp - reference|`` under ``[outcome] recovered_uzmp_error_m`` (both averaged over
:data:`RECOVERY_SMOOTHING_S`) for ``[outcome] recovered_hold_s``; null if never.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..control.controller import ControllerConfig, WalkingController
from ..errors import AquawalkError, ParameterError
from ..params import Params
from ..planning.gait import Gait
from ..planning.planner import planner_pendulum
from ..planning.reaction import Disturbance, detect
from ..sim.current import paper_pushes, push_rise_s
from .energy import thrust_summary
from .metrics import balance_metrics, smoothed, uzmp_rms_error
from .runner import RunLog, RunResult, run_closed_loop
from .walk import gait_start_x

#: default length of the recovery run, s (the paper's second push is recovered at 7 s)
DEFAULT_RECOVER_DURATION_S = 12.0


def with_default_pushes(params: Params) -> Params:
    """``params`` with the paper's two pushes when ``[current]`` defines no pulse."""
    if params.current.n_pulses:
        return params
    return dataclasses.replace(params, current=paper_pushes(params.current))


@dataclasses.dataclass(frozen=True)
class DisturbanceOutcome:
    """One push as the run saw it (SI units, run clock)."""

    t_start_s: float
    peak_fluid_velocity_mps: float
    uzmp_aux_ref_m: float
    step_back_m: float
    recovered_at_s: float | None

    def to_json_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class RecoverResult:
    run: RunResult
    config: ControllerConfig
    disturbances: tuple[DisturbanceOutcome, ...]
    #: the true parameters of the run (for the thrust and energy numbers)
    params: Params | None = None

    def to_json_dict(self) -> dict[str, Any]:
        log = self.run.log
        extra = {} if self.params is None else thrust_summary(self.run, self.params)
        return {
            "fell": self.run.fell,
            "fall_reason": self.run.fall_reason,
            "disturbances": [d.to_json_dict() for d in self.disturbances],
            "duration_s": self.run.duration_s,
            "reaction": self.config.reaction,
            "planner_model": self.config.planner_model,
            "planner_method": self.config.method,
            "strategy": self.config.strategy,
            "max_foot_slip_m": self.run.max_foot_slip_m,
            "max_uzmp_error_m": max_uzmp_error(log),
            "uzmp_rms_error_m": uzmp_rms_error(log),
            "final_com_x_m": float(log["x"][-1]),
            "real_time_factor": self.run.real_time_factor,
            "fall_message": self.run.fall_message,
            "interrupted": self.run.interrupted,
            **extra,
            **balance_metrics(log, self.run.mount),
        }


def max_uzmp_error(log: RunLog) -> float:
    e = np.abs(log["uzmp_true"] - log["uzmp_ref"])
    e = e[np.isfinite(e)]
    return float(e.max()) if e.size else math.nan


#: speed and Uzmp error are judged on moving averages over this window (s): the true Uzmp
#: carries the sensor noise and the contact chatter of the trunk acceleration
RECOVERY_SMOOTHING_S = 0.25


def recovered_time(log: RunLog, params: Params, t_from: float, t_to: float) -> float | None:
    """First time ``t`` in ``[t_from, t_to)`` such that the recovery conditions hold over all of
    ``[t, t + recovered_hold_s]`` (inside ``[t_from, t_to)``); None if there is none."""
    out = params.outcome
    t = log["t"]
    window = max(1, round(RECOVERY_SMOOTHING_S / params.control.period_s))
    speed = np.abs(smoothed(log["xd"], window))
    err = np.abs(smoothed(log["uzmp_true"] - log["uzmp_ref"], window))
    ok = (speed < out.recovered_speed_mps) & (err < out.recovered_uzmp_error_m)
    return first_held(t, ok, t_from, t_to, out.recovered_hold_s)


def first_held(t: np.ndarray, ok: np.ndarray, t_from: float, t_to: float, hold_s: float) -> float | None:
    """The first time of ``t`` in ``[t_from, t_to)`` from which ``ok`` holds at every sample for
    ``hold_s`` s, within ``[t_from, t_to)``; None if there is none."""
    run_start: int | None = None
    for k in np.flatnonzero((t >= t_from) & (t < t_to)):
        if not ok[k]:
            run_start = None
            continue
        if run_start is None:
            run_start = int(k)
        if t[k] - t[run_start] >= hold_s - 1e-9:
            return float(t[run_start])
    return None


def _step_back(
    log: RunLog, steps: list[tuple[float, int, float, float]], t0: float, t1: float, swing_s: float
) -> float:
    """Measured displacement (m) of the feet that made reaction steps lifting in ``[t0, t1)``."""
    t = log["t"]
    total = 0.0
    for t_lift, foot, _from, _to in steps:
        if not t0 <= t_lift < t1:
            continue
        x = log[f"foot_{foot + 1}_x"]
        k0 = int(np.searchsorted(t, t_lift))
        k1 = min(int(np.searchsorted(t, t_lift + swing_s + 0.2)), t.size - 1)
        if k0 < t.size:
            total += float(x[k1] - x[k0])
    return total


def run_recover(
    params: Params,
    *,
    believed: Params | None = None,
    duration_s: float = DEFAULT_RECOVER_DURATION_S,
    config: ControllerConfig | None = None,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> RecoverResult:
    """Stand in the current of ``params`` (the paper's pushes by default) for ``duration_s`` s.

    ``progress`` is called with the simulated time, s (see :func:`~.runner.run_closed_loop`)."""
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ParameterError("duration_s", duration_s, "must be > 0 s")
    cfg = (config if config is not None else ControllerConfig()).for_params(params)
    true = with_default_pushes(params)
    belief = believed if believed is not None else true
    gait = Gait.standing(belief.gait, duration_s, x=gait_start_x(belief))
    run = run_closed_loop(true, belief, gait, duration_s, cfg, seed=seed, progress=progress)
    ctrl = run.controller
    if cfg.reaction:
        dist: tuple[Disturbance, ...] = tuple(ctrl.detector.disturbances)
    else:  # what the detector would have seen: reported, not acted on
        log = run.log
        pend = planner_pendulum(belief, cfg.planner_model)
        dist = detect(log["t"], log["fluid_world_est_x"], pend, belief.reaction).disturbances
    outcomes = []
    t_end = run.duration_s
    for k, d in enumerate(dist):
        t_next = dist[k + 1].t_start_s if k + 1 < len(dist) else t_end + 1e-9
        outcomes.append(
            DisturbanceOutcome(
                t_start_s=d.t_start_s,
                peak_fluid_velocity_mps=d.peak_fluid_velocity_mps,
                uzmp_aux_ref_m=d.uzmp_aux_ref_m,
                step_back_m=_step_back(
                    run.log, ctrl.reaction_steps_taken, d.t_start_s, t_next, belief.reaction.swing_s
                ),
                recovered_at_s=None if run.fell else recovered_time(run.log, true, d.t_decided_s, t_next),
            )
        )
    return RecoverResult(run=run, config=cfg, disturbances=tuple(outcomes), params=true)


#: when a sweep case's push starts, s (the robot settles first)
SWEEP_PUSH_START_S = 1.0


def believed_params(
    true: Params, added_mass_scale: float, damping_scale: float, buoyancy_scale: float
) -> Params:
    """The controller's parameters: every added mass, damping and buoyancy factor scaled.

    A believed buoyancy factor above 1 is impossible and raises :class:`ParameterError`.
    """
    b, r = true.body, true.robot
    for name, lam_true in (
        ("body", b.buoyancy_factor),
        ("robot.leg", r.leg.buoyancy_factor),
        ("robot.boom", r.boom.buoyancy_factor),
    ):
        if lam_true * buoyancy_scale > 1.0:
            raise ParameterError(
                "buoyancy_scale",
                buoyancy_scale,
                f"gives {name} a believed buoyancy factor {lam_true * buoyancy_scale:.4g} > 1; "
                f"must be <= {1.0 / lam_true:.4g}",
            )
    lam = b.buoyancy_factor * buoyancy_scale
    return true.with_overrides(
        body={
            "added_mass": b.added_mass * added_mass_scale,
            "linear_damping": b.linear_damping * damping_scale,
            "quadratic_damping": b.quadratic_damping * damping_scale,
            "buoyancy_factor": lam,
        },
        robot={
            "leg": {
                "added_mass": r.leg.added_mass * added_mass_scale,
                "drag_coefficient": r.leg.drag_coefficient * damping_scale,
                "buoyancy_factor": r.leg.buoyancy_factor * buoyancy_scale,
            },
            "boom": {
                "added_mass": r.boom.added_mass * added_mass_scale,
                "drag_coefficient": r.boom.drag_coefficient * damping_scale,
                "buoyancy_factor": r.boom.buoyancy_factor * buoyancy_scale,
            },
        },
    )


def check_recover_sweep(config: Any) -> None:
    """Raise now, naming the setting, what every case of some model setting of a sweep would raise.

    Builds what :func:`run_recover_case` builds before its first step: the twin on the sweep's
    parameters and, for every added-mass, damping and buoyancy scale swept, the believed
    parameters and the controller on them (its planner, inverse-dynamics model and legs).
    """
    if any(v != 0.0 for v in getattr(config, "walk_speed_mps", (0.0,))):
        raise ParameterError(
            "sweep.walk_speed_mps",
            list(config.walk_speed_mps),
            "must be [0.0] for scenario 'recover' (the robot stands); walks are scenario 'walk'",
        )
    check_believed_models(config)


def check_believed_models(config: Any) -> None:
    """Build the twin on the sweep's parameters and the controller on every believed model swept."""
    from ..sim.simulator import Simulator

    params: Params = config.params
    Simulator(params, n_steps=1, log_every=0)
    for ms in config.added_mass_scale:
        for ds in config.damping_scale:
            for bs in config.buoyancy_scale:
                try:
                    belief = believed_params(params, ms, ds, bs)
                    gait = Gait.standing(belief.gait, 1.0, x=gait_start_x(belief))
                    WalkingController(belief, gait, ControllerConfig())
                except AquawalkError as err:
                    setting = f"added_mass_scale = {ms:g}, damping_scale = {ds:g}, buoyancy_scale = {bs:g}"
                    raise AquawalkError(f"sweep ({setting}): every case would fail: {err}") from err


def sweep_case_params(case: Any, params: Params) -> Params:
    """The twin's parameters of a sweep case: ``params`` with the case's push (from
    ``case.push_start_s``, default :data:`SWEEP_PUSH_START_S`, along x, its signed peak and
    duration, rise ``min(0.3 s, duration/2)``), its mount and its ``[thrust] enabled``."""
    t_push = float(getattr(case, "push_start_s", SWEEP_PUSH_START_S))
    rise = push_rise_s(case.duration_s)
    current = dataclasses.replace(
        params.current,
        pulse_start=(t_push,),
        pulse_rise=(rise,),
        pulse_duration=(case.duration_s,),
        pulse_peak_x=(case.peak_velocity_mps,),
        pulse_peak_y=(0.0,),
        pulse_peak_z=(0.0,),
    )
    true = dataclasses.replace(params, current=current)
    mount = str(getattr(case, "mount", params.robot.mount))
    if mount != true.robot.mount:
        true = true.with_overrides(robot={"mount": mount})
    thrust = bool(getattr(case, "thrust", params.thrust.enabled))
    if thrust != true.thrust.enabled:
        true = true.with_overrides(thrust={"enabled": thrust})
    return true


def case_controller_config(case: Any) -> ControllerConfig:
    """The controller a sweep case asks for: its reaction, strategy and planner model."""
    return ControllerConfig(
        reaction=bool(case.reaction),
        strategy=str(case.strategy),
        planner_model=str(getattr(case, "planner_model", "full")),
    )


def max_com_plan_error(log: Any) -> float | None:
    """The largest distance of the trunk's real CoM (log column ``x``) from the plan's CoM
    reference (``com_ref_x``) over a run, m; None for a run without a logged period."""
    x = log["x"]
    return float(np.max(np.abs(x - log["com_ref_x"]))) if x.size else None


def run_recover_case(case: Any, params: Params) -> dict[str, Any]:
    """Sweep scenario ``recover``: one push of ``case`` on the closed loop (see :mod:`aquawalk.sweep`).

    The push starts at ``case.push_start_s`` (default :data:`SWEEP_PUSH_START_S`) along x with the
    case's signed peak and duration (rise ``min(0.3 s, duration/2)``); ``recovered_at_s`` is
    counted from the push start.
    """
    start = time.perf_counter()
    t_push = float(getattr(case, "push_start_s", SWEEP_PUSH_START_S))
    true = sweep_case_params(case, params)
    belief = believed_params(true, case.added_mass_scale, case.damping_scale, case.buoyancy_scale)
    res = run_recover(
        true,
        believed=belief,
        duration_s=t_push + case.duration_s + case.duration_after_s,
        config=case_controller_config(case),
        seed=int(case.seed),
    )
    rec = [d.recovered_at_s for d in res.disturbances]
    recovered = None
    if not res.run.fell and rec and all(r is not None for r in rec):
        recovered = max(r for r in rec if r is not None) - t_push
    elif not res.run.fell and not rec:
        # the push stayed under the detection threshold: recovered if the end state is calm
        recovered_abs = recovered_time(res.run.log, true, t_push, res.run.duration_s + 1e-9)
        recovered = None if recovered_abs is None else recovered_abs - t_push
    log = res.run.log
    return {
        "fell": res.run.fell,
        "fall_reason": res.run.fall_reason,
        "recovered_at_s": recovered,
        "step_back_m": float(sum(d.step_back_m for d in res.disturbances)),
        "max_uzmp_error_m": max_uzmp_error(log),
        "max_slip_m": res.run.max_foot_slip_m,
        "max_com_plan_error_m": max_com_plan_error(log),
        "wall_time_s": time.perf_counter() - start,
    }
