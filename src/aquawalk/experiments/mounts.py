"""The paper's balance claims put to the test on both mounts (docs/control.md, "The paper's claims on
the free mount"; the demo's "boom vs free" section).

- :func:`run_speed_table`: walks at several speeds with each planner model (the gait's timing
  scaled, its step length kept: :func:`timed_gait`);
- :func:`run_push_table`: the paper's two pushes (Fig 24) with the reaction step on and off, per
  planner model and mount;
- :func:`run_push_grid`: a small sweep of single pushes (size x duration x reaction x planner
  model) run in this process, and :func:`push_limits`, the strongest push survived (no fall, it
  and every weaker one) and recovered (the sweep's ``max_recoverable_push_mps``) per setting;
- :func:`cop_figure`: the measured centre of pressure against the loaded soles' extent.

Every row is what the run showed; nothing is tuned to make a claim true.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import ControllerConfig
from ..errors import ParameterError
from ..figures import SOLE_COLORS, legend_outside, mark_fall, new_figure, support_band, trace
from ..params import Params
from ..planning.planner import PLANNER_MODELS
from .metrics import cop_inside_support_fraction, min_cop_margin_m, uzmp_rms_error
from .recover import RecoverResult, run_recover
from .runner import FloatArray, LoopRun, RunLog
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
    #: the pitch moment the rig supplied at most (boom mount), N m; None on the free mount
    boom_pitch_moment_max_nm: float | None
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


def claim_row(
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
        boom_pitch_moment_max_nm=_abs_max(log, "boom_pitch_moment") if run.mount == "boom" else None,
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
            rows.append(claim_row("walk", w.run, model, True, v))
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
                rows.append(claim_row("recover", r.run, model, reaction, None, r))
                if r.run.interrupted:
                    return rows, results
    return rows, results


@dataclasses.dataclass(frozen=True)
class _GridCase:
    """What :func:`~.recover.run_recover_case` reads of a sweep case."""

    peak_velocity_mps: float
    duration_s: float
    reaction: bool
    planner_model: str
    mount: str
    seed: int
    duration_after_s: float
    added_mass_scale: float = 1.0
    damping_scale: float = 1.0
    buoyancy_scale: float = 1.0
    strategy: str = "paper"


def run_push_grid(
    params: Params,
    *,
    peaks_mps: Sequence[float],
    durations_s: Sequence[float],
    reactions: Sequence[bool] = (True, False),
    models: Sequence[str] = ("full",),
    mount: str = "free",
    duration_after_s: float = 5.0,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> list[dict[str, Any]]:
    """One push per case, as the sweep's ``recover`` scenario runs it (push from 1 s, rise
    ``min(0.3 s, duration / 2)``), serially in this process: one row per case, the case's axes and
    :func:`~.recover.run_recover_case`'s outcome. ``progress`` gets the cases done."""
    from .recover import run_recover_case

    rows: list[dict[str, Any]] = []
    for dur in durations_s:
        for reaction in reactions:
            for model in models:
                for peak in sorted(peaks_mps, key=abs):
                    case = _GridCase(peak, dur, reaction, model, mount, seed, duration_after_s)
                    rows.append(dataclasses.asdict(case) | run_recover_case(case, params))
                    if progress is not None:
                        progress(float(len(rows)))
    return rows


def push_limits(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (duration, reaction, planner model): the strongest push (signed, m/s) survived —
    it and every weaker push of the rows did not fall, in every seed — and recovered (the same, and
    recovered within the run: the sweep's ``max_recoverable_push_mps``); None when even the
    weakest failed. Also the weakest push that fell, and how."""
    groups: dict[tuple[float, bool, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((float(r["duration_s"]), bool(r["reaction"]), str(r["planner_model"])), []).append(
            r
        )
    out = []
    for (dur, reaction, model), group in groups.items():
        peaks = sorted({float(r["peak_velocity_mps"]) for r in group}, key=abs)
        survived: float | None = None
        recovered: float | None = None
        first_fall: dict[str, Any] | None = None
        still_surviving = still_recovering = True
        for peak in peaks:
            at = [r for r in group if float(r["peak_velocity_mps"]) == peak]
            fell = [r for r in at if r["fell"]]
            if fell and first_fall is None:
                first_fall = {"peak_velocity_mps": peak, "fall_reason": fell[0]["fall_reason"]}
            still_surviving = still_surviving and not fell
            still_recovering = (
                still_recovering and not fell and all(r["recovered_at_s"] is not None for r in at)
            )
            if still_surviving:
                survived = peak
            if still_recovering:
                recovered = peak
        out.append(
            {
                "duration_s": dur,
                "reaction": reaction,
                "planner_model": model,
                "max_survived_push_mps": survived,
                "max_recoverable_push_mps": recovered,
                "first_fall": first_fall,
            }
        )
    return out


def sole_spans(log: RunLog, params: Params) -> list[tuple[FloatArray, FloatArray]]:
    """Per foot (1, 2) and per sample: the rear (heel) and front (toe) edge, m, of its sole while it
    is in contact (heel and toe load above ``robot.sensor.contact_threshold``), from its ankle's
    position and ``[robot.leg]`` heel and toe; NaN while the foot carries no load."""
    leg, thr = params.robot.leg, params.robot.sensor.contact_threshold
    spans = []
    for k in (1, 2):
        load = np.nan_to_num(log[f"touch_{k}_heel"]) + np.nan_to_num(log[f"touch_{k}_toe"])
        on = load > thr
        ankle = log[f"foot_{k}_x"]
        spans.append((np.where(on, ankle - leg.heel, np.nan), np.where(on, ankle + leg.toe, np.nan)))
    return spans


def soles_in_contact(log: RunLog, params: Params) -> tuple[FloatArray, FloatArray]:
    """Per sample: the rearmost heel and the foremost toe, m, of the soles in contact
    (:func:`sole_spans`); NaN where no sole is loaded."""
    (lo1, hi1), (lo2, hi2) = sole_spans(log, params)
    with warnings.catch_warnings():  # a sample where neither sole is loaded stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.fmin(lo1, lo2), np.fmax(hi1, hi2)


def on_soles_fraction(log: RunLog, params: Params, column: str) -> float:
    """Share of the samples with a sole in contact where ``column`` (a position along x, m: the
    measured Uzmp ``uzmp_true``, the CoP ``cop_x``) lies on one of the loaded soles, heel to toe
    (:func:`sole_spans`); NaN without such a sample."""
    x = log[column]
    on = np.zeros(x.size, dtype=bool)
    loaded = np.zeros(x.size, dtype=bool)
    for lo, hi in sole_spans(log, params):
        ok = np.isfinite(lo)
        loaded |= ok
        with np.errstate(invalid="ignore"):
            on |= ok & (x >= lo) & (x <= hi)
    counted = loaded & np.isfinite(x)
    return float(on[counted].mean()) if counted.any() else math.nan


def draw_soles(ax: Any, log: RunLog, params: Params) -> None:
    """Each loaded sole of ``log``, heel to toe, as its own band in its foot's colour."""
    for k, (lo, hi) in enumerate(sole_spans(log, params), start=1):
        support_band(ax, log["t"], lo, hi, f"sole of foot {k} in contact (heel to toe)", color=SOLE_COLORS[k])


def cop_figure(
    panels: Sequence[tuple[str, LoopRun]], params: Params, title: str, *, shared_from: int | None = None
) -> Figure:
    """The measured centre of pressure (``cop_x``, the heel and toe load cells) and the CoM against
    each sole in contact (heel to toe, :func:`sole_spans`, a band per foot), one panel per run;
    where a run fell, a red line at the fall.

    Each panel has its own time axis, labelled; from panel ``shared_from`` on (runs of one length:
    the pushes) the panels share one, spanning the longest of them."""
    fig = new_figure(11, 2.3 * len(panels) + 0.8)
    axes: list[Any] = []
    for i in range(len(panels)):
        share = axes[shared_from] if shared_from is not None and i > shared_from else None
        axes.append(fig.add_subplot(len(panels), 1, i + 1, sharex=share))
    for i, (ax, (name, run)) in enumerate(zip(axes, panels, strict=True)):
        log = run.log
        t = log["t"]
        draw_soles(ax, log, params)
        trace(ax, t, log["cop_x"], color="C3", lw=0.9, label="CoP, measured (load cells)")
        trace(ax, t, log["x"], color="k", lw=1, ls="--", label="CoM x (measured)")
        if run.fell:
            mark_fall(ax, run.duration_s, run.fall_reason)
        in_group = shared_from is not None and i >= shared_from
        group = [p[1] for p in panels[shared_from:]] if in_group else [run]
        t0 = min(float(r.log["t"][0]) for r in group if r.log["t"].size) if t.size else 0.0
        end = max(float(r.log["t"][-1]) for r in group if r.log["t"].size) if t.size else 1.0
        ax.set_xlim(t0, end + 0.02 * max(end - t0, 1e-3))
        ax.set_ylabel(f"{name}\nx (m)")
        ax.grid(True, alpha=0.3)
        last_of_group = not in_group or i == len(panels) - 1
        if last_of_group:
            shared = in_group and shared_from is not None and i > shared_from
            ax.set_xlabel(
                "time (s)" + (", shared with the panels above down to the first push panel" if shared else "")
            )
        else:
            ax.tick_params(labelbottom=False)
    legend_outside(axes[0])
    axes[0].set_title(title)
    return fig


__all__ = [
    "CLAIM_SPEEDS_MPS",
    "ClaimRow",
    "claim_row",
    "cop_figure",
    "draw_soles",
    "on_mount",
    "on_soles_fraction",
    "push_limits",
    "run_push_grid",
    "run_push_table",
    "run_speed_table",
    "sole_spans",
    "soles_in_contact",
    "timed_gait",
]
