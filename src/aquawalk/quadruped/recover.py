"""``aquawalk recover --robot quadruped``: the quadruped standing, pushed by water from any heading.

The paper's experiment 2 (Section 3.2) on four legs: the robot stands on its four feet the whole
run (no step is planned) and the pulses of ``[current]`` pass over it (the paper's two pushes,
-0.15 and -0.2 m/s along x, when ``[current]`` defines none; ``push_heading_deg`` turns every
pulse to flow toward one heading, its peak speed kept). Its answer is the walking controller's
(:mod:`aquawalk.quadruped.control`): the flow sensed at every tick re-plans the CoM against the
Uzmp reference less the flow's auxiliary Uzmp (Eq 14 in x and y), so the CoM leans into the
push and comes back after it; the feet's forces stay in their friction cones (the contact QP).

Each push's outcome (:class:`PushOutcome`, SI units, run clock): its peak velocity and heading,
how far the CoM went from where it stood when the push began, the largest tilt, the largest
distance of the Uzmp of the true motion (Eq 8) outside the feet's polygon, and when it recovered:
the first time after the push has passed (its ``pulse_duration`` from its start, the fall
included; a robot holding still in the push is not yet recovered) from which, for ``[outcome]
recovered_hold_s``, the CoM's horizontal speed stays under ``recovered_speed_mps`` and the Uzmp of
the true motion within ``recovered_uzmp_error_m`` of its reference (both smoothed over
:data:`RECOVERY_SMOOTHING_S`, as the biped's recovery).
For the built-in quadruped each push is set against the standing robot's ceiling in a steady
current toward its heading (:func:`aquawalk.quadruped.ceiling.current_ceilings`: the smaller of
slip and tip): a push lasts ``pulse_duration`` s, so it may exceed the steady ceiling and be
survived, the robot's inertia and the water's added mass carrying it through.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..experiments.recover import RECOVERY_SMOOTHING_S, first_held, with_default_pushes
from ..experiments.smoothing import smoothed
from ..params import Params
from .ceiling import current_ceilings
from .walk import LOG_PERIOD_S, QuadrupedRun, run_quadruped_walk, uzmp_outside_support


def pushes_toward(params: Params, heading_deg: Any, name: str = "--push-heading-deg") -> Params:
    """``params`` with the paper's two pushes when ``[current]`` has no pulse, and, with
    ``heading_deg`` (deg from +x, toward which the water flows), every pulse's horizontal peak
    turned to flow toward it, its speed kept (its vertical part as it was). A heading that is
    not a finite number raises :class:`ParameterError` naming ``name``."""
    true = with_default_pushes(params)
    if heading_deg is None:
        return true
    try:
        finite = math.isfinite(heading_deg) and not isinstance(heading_deg, bool)
    except TypeError:
        finite = False
    if not finite:
        raise ParameterError(
            name,
            heading_deg,
            "must be a finite number (deg toward which the push flows, 0 = +x, 90 = +y)",
        )
    c = true.current
    h = math.radians(heading_deg)
    speeds = [math.hypot(x, y) for x, y in zip(c.pulse_peak_x, c.pulse_peak_y, strict=True)]
    # multiples of 90 deg exact (a push toward 90 deg has no x part, not 1e-17 m/s)
    cos_h, sin_h = (0.0 if abs(v) < 1e-15 else v for v in (math.cos(h), math.sin(h)))
    return true.with_overrides(
        current={
            "pulse_peak_x": [s * cos_h for s in speeds],
            "pulse_peak_y": [s * sin_h for s in speeds],
        }
    )


@dataclasses.dataclass(frozen=True)
class PushOutcome:
    """One push as the run saw it (SI units, run clock; headings in deg from +x, toward)."""

    t_start_s: float
    t_end_s: float
    peak_velocity_mps: tuple[float, float]
    peak_speed_mps: float
    heading_deg: float
    max_com_excursion_m: float
    max_tilt_rad: float
    uzmp_outside_support_max_m: float
    recovered_at_s: float | None
    #: from the push's end to its recovery, s
    recovery_s: float | None
    #: the standing robot's ceiling in a steady current toward ``heading_deg`` (the smaller of
    #: slip and tip, m/s) and the push's peak as its fraction; None for a user's robot
    steady_ceiling_mps: float | None
    fraction_of_steady_ceiling: float | None

    def to_json_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["peak_velocity_mps"] = list(self.peak_velocity_mps)
        return out


def recovered_time(log: dict[str, np.ndarray], params: Params, t_from: float, t_to: float) -> float | None:
    """First time in ``[t_from, t_to)`` from which the recovery conditions (see the module) hold
    for ``recovered_hold_s`` inside ``[t_from, t_to)``; None if there is none."""
    out = params.outcome
    t = log["t"]
    window = max(1, round(RECOVERY_SMOOTHING_S / LOG_PERIOD_S))
    speed = np.hypot(smoothed(log["com_xd"], window), smoothed(log["com_yd"], window))
    err = np.hypot(
        smoothed(log["uzmp_x_true"] - log["uzmp_x_ref"], window),
        smoothed(log["uzmp_y_true"] - log["uzmp_y_ref"], window),
    )
    ok = (speed < out.recovered_speed_mps) & (err < out.recovered_uzmp_error_m)
    return first_held(t, ok, t_from, t_to, out.recovered_hold_s)


def _outside_support(log: dict[str, np.ndarray], rows: np.ndarray) -> float:
    """The largest finite distance of :func:`~aquawalk.quadruped.walk.uzmp_outside_support` over ``rows``."""
    return max((d for d in uzmp_outside_support(log, rows) if math.isfinite(d)), default=0.0)


def push_outcomes(run: QuadrupedRun, params: Params, *, builtin: bool) -> list[PushOutcome]:
    """The outcome of each pulse of ``params`` (the run's true parameters) that began within
    ``run``'s log; a push's window runs from its start to the next push's (the run's end for the
    last)."""
    log = run.log
    t = log["t"]
    c = params.current
    ceilings: dict[float, float] = {}
    outcomes = []
    order = sorted(range(c.n_pulses), key=lambda i: c.pulse_start[i])
    t_last = float(t[-1]) if t.size else 0.0
    for n, i in enumerate(order):
        t0 = float(c.pulse_start[i])
        if t0 > t_last:  # after the run's end (or its fall): not seen
            break
        t1 = float(c.pulse_start[order[n + 1]]) if n + 1 < len(order) else t_last + 1e-9
        peak = (float(c.pulse_peak_x[i]), float(c.pulse_peak_y[i]))
        speed = math.hypot(*peak)
        heading = math.degrees(math.atan2(peak[1], peak[0])) % 360.0 if speed > 0.0 else 0.0
        rows = np.flatnonzero((t >= t0) & (t < t1))
        if rows.size:
            k0 = int(rows[0])
            excursion = float(
                np.max(np.hypot(log["com_x"][rows] - log["com_x"][k0], log["com_y"][rows] - log["com_y"][k0]))
            )
            tilt = float(np.max(np.maximum(np.abs(log["roll"][rows]), np.abs(log["pitch"][rows]))))
        else:
            excursion, tilt = math.nan, math.nan
        t_end = t0 + float(c.pulse_duration[i])
        recovered = None if run.summary["fell"] else recovered_time(log, params, min(t_end, t1), t1)
        ceiling: float | None = None
        if builtin and speed > 0.0:
            if heading not in ceilings:
                row = current_ceilings(params, (heading,))["push_ceiling"][0]
                ceilings[heading] = min(row["slip_mps"], row["tip_mps"])
            ceiling = ceilings[heading]
        outcomes.append(
            PushOutcome(
                t_start_s=t0,
                t_end_s=t_end,
                peak_velocity_mps=peak,
                peak_speed_mps=speed,
                heading_deg=heading,
                max_com_excursion_m=excursion,
                max_tilt_rad=tilt,
                uzmp_outside_support_max_m=_outside_support(log, rows) if rows.size else math.nan,
                recovered_at_s=recovered,
                recovery_s=None if recovered is None else recovered - t_end,
                steady_ceiling_mps=ceiling,
                fraction_of_steady_ceiling=None if ceiling is None else speed / ceiling,
            )
        )
    return outcomes


#: the walk's summary keys a recovery keeps
SUMMARY_KEYS = (
    "robot",
    "planner_method",
    "sensors",
    "seed",
    "duration_s",
    "simulated_s",
    "fell",
    "fall_time_s",
    "fall_reason",
    "max_abs_roll_rad",
    "max_abs_pitch_rad",
    "max_lateral_offset_m",
    "uzmp_inside_support_fraction",
    "uzmp_outside_support_max_m",
    "uzmp_outside_support_p95_m",
    "wall_time_s",
    "interrupted",
)


def run_quadruped_recover(
    params: Params,
    duration_s: float,
    *,
    push_heading_deg: float | None = None,
    robot_file: str | None = None,
    progress: Callable[[float], None] | None = None,
    seed: int = 0,
) -> tuple[QuadrupedRun, dict[str, Any]]:
    """Stand the built-in quadruped (or the MJCF ``robot_file``) in the pushes of ``params`` (see
    the module) for ``duration_s`` s; returns the run and its summary (JSON-ready)."""
    true = pushes_toward(params, push_heading_deg)
    if robot_file is not None:
        from .user_walk import run_user_walk

        run = run_user_walk(robot_file, true, duration_s, progress=progress, standing=True, seed=seed)
    else:
        run = run_quadruped_walk(true, duration_s, progress=progress, standing=True, seed=seed)
    pushes = push_outcomes(run, true, builtin=robot_file is None)
    summary: dict[str, Any] = {k: run.summary.get(k) for k in SUMMARY_KEYS}
    summary["push_heading_deg"] = push_heading_deg
    summary["disturbances"] = [p.to_json_dict() for p in pushes]
    summary["recovered_all"] = not run.summary["fell"] and all(p.recovered_at_s is not None for p in pushes)
    return run, summary
