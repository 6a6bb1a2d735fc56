"""The paper's balance claims put to the test on both mounts (docs/control.md, "The paper's claims on
the free mount"; the demo's "boom vs free" section).

- :func:`run_speed_table`: walks at several speeds with each planner model (the gait's timing
  scaled, its step length kept: :func:`timed_gait`);
- :func:`run_push_table`: the paper's two pushes (Fig 24) with the reaction step on and off, per
  planner model and mount;
- :func:`cop_figure`: the measured centre of pressure against the loaded soles' extent.

Every row is what the run showed; nothing is tuned to make a claim true.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import ControllerConfig
from ..errors import ParameterError
from ..figures import legend_outside, new_figure, support_band
from ..params import Params
from ..planning.planner import PLANNER_MODELS
from .metrics import cop_inside_support_fraction, min_cop_margin_m, uzmp_rms_error
from .recover import RecoverResult, run_recover
from .runner import LoopRun, RunLog
from .speed import stepping_speed_mps
from .walk import run_walk

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: walking speeds of the claims' table, m/s (the paper walks at about 0.02 m/s)
CLAIM_SPEEDS_MPS: tuple[float, ...] = (0.02, 0.05, 0.1)
#: length of each walk of the speed table, s
SPEED_WALK_S = 20.0
#: length of each recovery of the push table, s (the paper's second push is recovered at 7 s)
PUSH_RUN_S = 12.0


def timed_gait(params: Params, speed_mps: float) -> Params:
    """``params`` with ``[gait]``'s swing and double support scaled so that the stepping speed
    ``step_length / (single + double support)`` is ``speed_mps`` (m/s); the step length and the
    swing/double-support split are kept (the defaults: 2.5 / 1.0 s at 0.02 m/s, 1.0 / 0.4 s at
    0.05 m/s, 0.5 / 0.2 s at 0.1 m/s)."""
    now = stepping_speed_mps(params)
    if not (math.isfinite(speed_mps) and speed_mps > 0 and now > 0):
        raise ParameterError("speed_mps", speed_mps, "must be > 0 m/s (with a gait that steps)")
    k = now / speed_mps
    g = params.gait
    return params.with_overrides(
        gait={"single_support_s": g.single_support_s * k, "double_support_s": g.double_support_s * k}
    )


def on_mount(params: Params, mount: str) -> Params:
    """``params`` with ``[robot] mount = mount``."""
    return params if params.robot.mount == mount else params.with_overrides(robot={"mount": mount})


@dataclasses.dataclass(frozen=True)
class ClaimRow:
    """One run of the claims' tables (SI units)."""

    experiment: str  # "walk" or "recover"
    mount: str
    planner_model: str
    reaction: bool
    #: the gait's stepping speed (walks), m/s; None for recoveries
    speed_mps: float | None
    fell: bool
    fall_reason: str | None
    #: simulated time at the end of the run (the fall's time when it fell), s
    end_s: float
    distance_m: float
    max_foot_slip_m: float
    uzmp_rms_error_m: float
    cop_inside_support_fraction: float
    min_cop_margin_m: float
    max_abs_pitch_rad: float
    max_abs_lean_rad: float
    #: per push: the step the reaction made (m) and when the robot was recovered (s, None: never)
    step_back_m: tuple[float, ...] = ()
    recovery_times_s: tuple[float | None, ...] = ()
    interrupted: bool = False

    def to_json_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["step_back_m"] = list(self.step_back_m)
        d["recovery_times_s"] = list(self.recovery_times_s)
        return d

    def outcome(self) -> str:
        """``walks``/``recovered``/``survived`` or the fall and its time, in words."""
        if self.fell:
            return f"{self.fall_reason} at {self.end_s:.2f} s"
        if self.experiment == "walk":
            return "walks"
        if self.recovery_times_s and all(r is not None for r in self.recovery_times_s):
            return "recovered"
        return "survived, not recovered"


def _abs_max(log: RunLog, name: str) -> float:
    v = log[name]
    v = v[np.isfinite(v)]
    return float(np.abs(v).max()) if v.size else math.nan


def _row(
    experiment: str,
    run: LoopRun,
    model: str,
    reaction: bool,
    speed: float | None,
    rec: RecoverResult | None = None,
) -> ClaimRow:
    log = run.log
    x = log["x"]
    return ClaimRow(
        experiment=experiment,
        mount=run.mount,
        planner_model=model,
        reaction=reaction,
        speed_mps=speed,
        fell=run.fell,
        fall_reason=run.fall_reason,
        end_s=run.duration_s,
        distance_m=float(x[-1] - x[0]) if x.size else 0.0,
        max_foot_slip_m=run.max_foot_slip_m,
        uzmp_rms_error_m=uzmp_rms_error(log),
        cop_inside_support_fraction=cop_inside_support_fraction(log),
        min_cop_margin_m=min_cop_margin_m(log),
        max_abs_pitch_rad=_abs_max(log, "pitch"),
        max_abs_lean_rad=_abs_max(log, "lean"),
        step_back_m=() if rec is None else tuple(d.step_back_m for d in rec.disturbances),
        recovery_times_s=() if rec is None else tuple(d.recovered_at_s for d in rec.disturbances),
        interrupted=run.interrupted,
    )


def _ticker(progress: Callable[[float], None] | None, base: float) -> Callable[[float], None] | None:
    return None if progress is None else (lambda t: progress(base + t))


def run_speed_table(
    params: Params,
    *,
    speeds_mps: Sequence[float] = CLAIM_SPEEDS_MPS,
    models: Sequence[str] = PLANNER_MODELS,
    duration_s: float = SPEED_WALK_S,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> list[ClaimRow]:
    """Walk ``duration_s`` at each speed (:func:`timed_gait`) with each planner model, on the
    mount of ``params``. A run stopped by a signal ends the table (its row has ``interrupted``)."""
    rows: list[ClaimRow] = []
    for v in speeds_mps:
        p = timed_gait(params, v)
        for model in models:
            w = run_walk(
                p,
                duration_s=duration_s,
                config=ControllerConfig(planner_model=model),
                seed=seed,
                progress=_ticker(progress, len(rows) * duration_s),
            )
            rows.append(_row("walk", w.run, model, True, v))
            if w.run.interrupted:
                return rows
    return rows


def run_push_table(
    params: Params,
    *,
    mounts: Sequence[str] = ("free",),
    models: Sequence[str] = PLANNER_MODELS,
    reactions: Sequence[bool] = (True, False),
    duration_s: float = PUSH_RUN_S,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> tuple[list[ClaimRow], dict[tuple[str, str, bool], RecoverResult]]:
    """The paper's two pushes (or ``[current]``'s) per mount, planner model and reaction setting:
    the rows and the results (by ``(mount, model, reaction)``). A run stopped by a signal ends it."""
    rows: list[ClaimRow] = []
    results: dict[tuple[str, str, bool], RecoverResult] = {}
    for mount in mounts:
        p = on_mount(params, mount)
        for model in models:
            for reaction in reactions:
                r = run_recover(
                    p,
                    duration_s=duration_s,
                    config=ControllerConfig(planner_model=model, reaction=reaction),
                    seed=seed,
                    progress=_ticker(progress, len(rows) * duration_s),
                )
                results[(mount, model, reaction)] = r
                rows.append(_row("recover", r.run, model, reaction, None, r))
                if r.run.interrupted:
                    return rows, results
    return rows, results


def cop_figure(panels: Sequence[tuple[str, LoopRun]], title: str) -> Figure:
    """The measured centre of pressure (``cop_x``, the heel and toe load cells) and the CoM against
    the extent of the loaded soles (``support_true_lower``/``upper``), one panel per run; where a
    run fell, a red line at the fall."""
    fig = new_figure(11, 2.2 * len(panels) + 0.8)
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, (name, run) in zip(axes, panels, strict=True):
        log = run.log
        t = log["t"]
        support_band(
            ax, t, log["support_true_lower"], log["support_true_upper"], "loaded soles (heel to toe)"
        )
        ax.plot(t, log["cop_x"], color="C3", lw=0.8, label="CoP, measured (load cells)")
        ax.plot(t, log["x"], color="k", lw=1, ls="--", label="CoM x (measured)")
        if run.fell:
            ax.axvline(run.duration_s, color="red", lw=1.2, label="fall")
            ax.text(
                run.duration_s,
                0.95,
                f" {run.fall_reason}",
                color="red",
                transform=ax.get_xaxis_transform(),
                va="top",
            )
        ax.set_ylabel(f"{name}\nx (m)")
        ax.grid(True, alpha=0.3)
        if t.size:
            ax.set_xlim(float(t[0]), float(t[-1]))
    legend_outside(axes[0])
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    return fig


__all__ = [
    "CLAIM_SPEEDS_MPS",
    "ClaimRow",
    "cop_figure",
    "on_mount",
    "run_push_table",
    "run_speed_table",
    "timed_gait",
]
