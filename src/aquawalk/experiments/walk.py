"""Experiment 1, walking (Section 3.1, Figs 19-22): a long walk at the paper's ~0.02 m/s."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..control.controller import ControllerConfig
from ..errors import ParameterError
from ..params import GaitParams, Params
from ..planning.gait import Gait
from .energy import energy_summary
from .metrics import (
    balance_metrics,
    joint_rms_error,
    run_summary,
    touchdowns,
    uzmp_inside_support_fraction,
    uzmp_rms_error,
)
from .runner import LoopRun, RunLog, run_closed_loop
from .speed import stepping_speed_mps


def gait_start_x(params: Params) -> float:
    """Sole centre of a foot standing under its hip (the ankle is under the hip), m."""
    leg = params.robot.leg
    return 0.5 * (leg.toe - leg.heel)


def steps_for_duration(gait: GaitParams, duration_s: float) -> int:
    """The most swings of ``[gait]`` that fit in ``duration_s`` with its settling times (>= 1)."""
    cycle = gait.single_support_s + gait.double_support_s
    return max(1, math.floor((duration_s - 2.0 * gait.settle_s + gait.double_support_s) / cycle + 1e-9))


def walking_gait(params: Params, duration_s: float, n_steps: int | None = None) -> Gait:
    """``[gait]`` with as many swings as fit in ``duration_s`` (or ``n_steps``), from the standing pose."""
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ParameterError("duration_s", duration_s, "must be > 0 s")
    n = steps_for_duration(params.gait, duration_s) if n_steps is None else n_steps
    if n < 1:
        raise ParameterError("n_steps", n, "must be >= 1")
    g = dataclasses.replace(params.gait, n_steps=n)
    return Gait.from_params(g, start_x=gait_start_x(params))


def mean_stepping_speed(log: RunLog, gait: Gait, *, steady: bool = False) -> float | None:
    """The trunk's mean speed (m/s) from the first lift-off to the last landing (or the run's end).

    ``steady``: from the second lift-off to the last-but-one landing instead, leaving out the
    first and the last swing (half steps, from and to standing).
    """
    steps = gait.steps[1:-1] if steady else gait.steps
    if not steps or log.data.shape[0] < 2:
        return None
    t, x = log["t"], log["x"]
    t0, t1 = steps[0].t_lift_s, min(steps[-1].t_land_s, float(t[-1]))
    if t1 <= t0:
        return None
    return float((np.interp(t1, t, x) - np.interp(t0, t, x)) / (t1 - t0))


@dataclasses.dataclass(frozen=True)
class WalkResult:
    """The walk's run, its gait and the numbers ``aquawalk walk --json`` prints."""

    run: LoopRun
    gait: Gait
    config: ControllerConfig
    #: the parameters of the run (for the thrust and energy numbers)
    params: Params | None = None

    def to_json_dict(self) -> dict[str, Any]:
        log = self.run.log
        distance = float(log["x"][-1] - log["x"][0])
        duration = self.run.duration_s
        extra: dict[str, Any] = {}
        if self.params is not None:
            extra = {
                "thrust": self.params.thrust.enabled,
                "walk_speed_mps": stepping_speed_mps(self.params),
                "mean_stepping_speed_mps": mean_stepping_speed(log, self.gait),
                "steady_stepping_speed_mps": mean_stepping_speed(log, self.gait, steady=True),
                **energy_summary(self.run, self.params),
            }
        return {
            "fell": self.run.fell,
            "fall_reason": self.run.fall_reason,
            "duration_s": duration,
            "distance_m": distance,
            "mean_speed_mps": distance / duration if duration > 0 else 0.0,
            "steps_taken": touchdowns(log),
            "max_foot_slip_m": self.run.max_foot_slip_m,
            "joint_rms_error": joint_rms_error(log),
            "uzmp_inside_support_fraction": uzmp_inside_support_fraction(log),
            "real_time_factor": self.run.real_time_factor,
            "uzmp_rms_error_m": uzmp_rms_error(log),
            "steps_planned": len(self.gait.steps),
            "planner_method": self.config.method,
            "planner_model": self.config.planner_model,
            "fall_message": self.run.fall_message,
            "interrupted": self.run.interrupted,
            **extra,
            **balance_metrics(log, self.run.mount),
        }


def run_walk(
    params: Params,
    *,
    believed: Params | None = None,
    duration_s: float = 54.0,
    n_steps: int | None = None,
    config: ControllerConfig | None = None,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> WalkResult:
    """Walk the twin for ``duration_s`` (s) with the controller built on ``believed`` (default: the truth).

    ``progress`` is called with the simulated time, s (see :func:`~.runner.run_closed_loop`)."""
    cfg = (config if config is not None else ControllerConfig()).for_params(params)
    gait = walking_gait(params, duration_s, n_steps)
    run = run_closed_loop(params, believed or params, gait, duration_s, cfg, seed=seed, progress=progress)
    return WalkResult(run=run, gait=gait, config=cfg, params=params)


__all__ = ["WalkResult", "run_summary", "run_walk", "steps_for_duration", "walking_gait"]
