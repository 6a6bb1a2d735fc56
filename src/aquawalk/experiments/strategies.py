"""The comparison of the balance strategies (beyond the paper): the paper's two pushes, and a sweep.

``run_strategy_comparison`` runs the recovery experiment (the paper's two pushes by default) once
per strategy and reports, besides the recovery times and the slip, how well the balance held
*during* the pushes (the samples where ``|current| > PUSH_THRESHOLD_MPS``):

- ``uzmp_in_soles_during_pushes``: share of those samples where the true Uzmp (Eq 8 of the
  measured motion and the true current) lies between the rearmost heel and the foremost toe of
  the loaded soles (``support_true_lower``/``upper``);
- ``cop_in_soles_during_pushes``: the same for the measured centre of pressure (``cop_x``);
- ``max_uzmp_outside_m``: how far the Uzmp went past the soles' edge at worst.

On the boom mount the measured CoP is the contact-force-weighted mean of the heel and toe points
of the loaded feet, so it is inside the soles by construction; the boom carries whatever moment
the Uzmp asks for. The Uzmp columns are the meaningful ones there.

The sweep side (``examples/sweep_strategies.toml``) gives ``max_recoverable_push_mps`` per
strategy and push duration in its ``summary.json``; :func:`recoverable_push_figure` draws it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import ControllerConfig
from ..control.strategies import STRATEGIES
from ..figures import legend_outside, mark_fall, new_figure, support_band
from ..params import Params
from .recover import RecoverResult, run_recover, with_default_pushes
from .runner import RunLog

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: a sample belongs to a push while the true current is stronger than this, m/s
PUSH_THRESHOLD_MPS = 0.01


@dataclasses.dataclass(frozen=True)
class StrategyRow:
    """One strategy on the recovery experiment (SI units)."""

    strategy: str
    fell: bool
    fall_reason: str | None
    #: when the run stopped on the fall (s), None when it did not fall
    fell_at_s: float | None
    recovery_times_s: tuple[float | None, ...]
    max_foot_slip_m: float
    steps: int
    uzmp_in_soles_during_pushes: float
    cop_in_soles_during_pushes: float
    max_uzmp_outside_m: float

    def to_json_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["recovery_times_s"] = list(self.recovery_times_s)
        return d


def push_mask(log: RunLog) -> np.ndarray:
    """Samples during a push (``|current_x| > PUSH_THRESHOLD_MPS``)."""
    return np.asarray(np.abs(log["current_x"]) > PUSH_THRESHOLD_MPS)


def _inside(value: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.asarray(np.isfinite(value) & np.isfinite(lo) & (value >= lo) & (value <= hi))


def strategy_row(strategy: str, res: RecoverResult) -> StrategyRow:
    log = res.run.log
    push = push_mask(log)
    lo, hi = log["support_true_lower"], log["support_true_upper"]
    uz, cop = log["uzmp_true"], log["cop_x"]
    n = max(int(push.sum()), 1)
    outside = np.maximum(lo - uz, uz - hi)
    outside = outside[push & np.isfinite(outside)]
    return StrategyRow(
        strategy=strategy,
        fell=res.run.fell,
        fall_reason=res.run.fall_reason,
        fell_at_s=float(res.run.duration_s) if res.run.fell else None,
        recovery_times_s=tuple(d.recovered_at_s for d in res.disturbances),
        max_foot_slip_m=res.run.max_foot_slip_m,
        steps=len(res.run.controller.reaction_steps_taken),
        uzmp_in_soles_during_pushes=float(np.sum(_inside(uz, lo, hi) & push) / n),
        cop_in_soles_during_pushes=float(np.sum(_inside(cop, lo, hi) & push) / n),
        max_uzmp_outside_m=float(max(0.0, float(np.max(outside)))) if outside.size else math.nan,
    )


def run_strategy_comparison(
    params: Params,
    *,
    strategies: Sequence[str] = STRATEGIES,
    duration_s: float = 12.0,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> tuple[list[StrategyRow], dict[str, RecoverResult]]:
    """The recovery experiment (the paper's pushes unless ``[current]`` has pulses) per strategy.

    ``progress``, if given, is called with the simulated time (s) summed over the runs so far."""
    rows: list[StrategyRow] = []
    results: dict[str, RecoverResult] = {}
    for k, s in enumerate(strategies):
        base = k * duration_s
        tick = None if progress is None else (lambda t, b=base: progress(b + t))
        cfg = ControllerConfig(strategy=s)
        res = run_recover(params, duration_s=duration_s, config=cfg, seed=seed, progress=tick)
        results[s] = res
        rows.append(strategy_row(s, res))
        if res.run.interrupted:
            break
    return rows, results


def second_push_window(params: Params) -> tuple[float, float]:
    """From the start of the last push to 1.5 s after its end (s), for the CoP figure."""
    c = with_default_pushes(params).current
    k = int(np.argmax(c.pulse_start))
    return c.pulse_start[k] - 0.2, c.pulse_start[k] + c.pulse_duration[k] + 1.5


def cop_window(params: Params) -> tuple[tuple[float, float], str]:
    """The CoP figure's time window and title: the paper's second push on the boom mount; on the
    free mount, where a strategy may fall in the first push, both pushes (each panel to its fall)."""
    second = second_push_window(params)
    if params.robot.mount == "free":
        return (
            -0.2,
            second[1],
        ), "The paper's pushes: Uzmp and measured CoP against the soles, per strategy (free)"
    return second, "The second push: Uzmp and measured CoP against the soles, per strategy (boom)"


def cop_figure(
    results: dict[str, RecoverResult],
    window: tuple[float, float],
    title: str = "The second push: Uzmp and measured CoP against the soles, per strategy",
) -> Figure:
    """Uzmp and measured CoP against the soles during a push: one panel per strategy.

    A panel whose run fell marks the fall with a red line (its log ends there)."""
    names = list(results)
    # every run stopped before the window's end (falls): up to the last one
    end = min(window[1], max(float(results[n].run.log["t"][-1]) for n in names) + 0.5) if names else window[1]
    fig = new_figure(11, 2.0 * len(names) + 0.8)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names, strict=True):
        log = results[name].run.log
        t = log["t"]
        m = (t >= window[0]) & (t <= window[1])
        support_band(
            ax,
            t[m],
            log["support_true_lower"][m],
            log["support_true_upper"][m],
            "soles on the floor (heel to toe)",
        )
        if not m.any():
            res = results[name].run
            why = f"fell ({res.fall_reason}) at {res.duration_s:.2f} s" if res.fell else "the run ended"
            ax.text(0.5, 0.5, f"{why}, before this window", transform=ax.transAxes, ha="center")
        ax.plot(t[m], log["uzmp_true"][m], color="C4", lw=1, label="Uzmp (Eq 8, measured)")
        ax.plot(t[m], log["cop_x"][m], color="C3", lw=1, label="CoP (measured)")
        ax.plot(t[m], log["x"][m], color="k", lw=1, ls="--", label="CoM x (measured)")
        run = results[name].run
        if run.fell and m.any():
            mark_fall(ax, run.duration_s, run.fall_reason, label="fell")
        push = np.asarray(np.abs(log["current_x"][m]) > PUSH_THRESHOLD_MPS)
        if push.any():
            tm = t[m]
            edges = np.flatnonzero(np.diff(np.r_[0, push.astype(int), 0]))
            for a, b in zip(edges[::2], edges[1::2], strict=True):
                ax.axvspan(
                    tm[a], tm[b - 1], color="C0", alpha=0.08, lw=0, label="push (|current| > 0.01 m/s)"
                )
        ax.set_xlim(window[0], end)
        ax.set_ylabel(f"{name}\nx (m)")
        ax.grid(True, alpha=0.3)
    legend_outside(axes[0])
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    return fig


def recoverable_push_figure(summary: dict[str, Any] | Sequence[dict[str, Any]], title: str = "") -> Figure:
    """``max_recoverable_push_mps`` (magnitude) against push duration, one line per strategy and
    one panel per mount: the grid's points only, no line between durations never run.

    ``summary``: one or several sweeps' ``summary.json`` with ``strategy`` among their axes. A
    duration where even the weakest push of the grid was not recovered is drawn at 0 with an x.
    """
    summaries = [summary] if isinstance(summary, dict) else list(summary)
    entries = [e for s in summaries for e in (s.get("max_recoverable_push_by_model") or [])]
    by: dict[str, dict[str, list[tuple[float, float]]]] = {}
    for e in entries:
        v = e.get("max_recoverable_push_mps")
        mount = str(e.get("mount", "boom"))
        by.setdefault(mount, {}).setdefault(str(e.get("strategy", "paper")), []).append(
            (float(e["duration_s"]), 0.0 if v is None else abs(float(v)))
        )
    mounts = [m for m in ("boom", "free") if m in by] + [m for m in by if m not in ("boom", "free")]
    fig = new_figure(8, 0.6 + 3.4 * max(len(mounts), 1))
    axes = fig.subplots(max(len(mounts), 1), 1, squeeze=False)[:, 0]
    for ax, mount in zip(axes, mounts, strict=False):
        for k, name in enumerate(STRATEGIES):
            if name not in by[mount]:
                continue
            pts = sorted(by[mount][name])
            d = [p[0] for p in pts]
            v = [p[1] for p in pts]
            # nested markers, largest first, so that strategies on the same point stay visible
            ax.plot(
                d,
                v,
                marker="osD^v"[k % 5],
                ms=13 - 2 * k,
                mfc="none",
                mew=1.8,
                color=f"C{k}",
                label=name,
                ls="none",  # points only: no line through durations the grid never ran
            )
            none = [(x, y) for x, y in zip(d, v, strict=True) if y == 0.0]
            if none:
                ax.plot([x for x, _ in none], [0.0] * len(none), "x", color=f"C{k}", ms=9, mew=2)
        ax.set_ylabel("largest recovered push |v| (m/s)")
        ax.set_xticks(sorted({x for pts in by[mount].values() for x, _ in pts}))
        ax.set_title(f"{mount} mount", fontsize=10)
        ax.set_ylim(bottom=-0.01)
        ax.grid(True, alpha=0.3)
        legend_outside(ax)
    axes[-1].set_xlabel("push duration (s)")
    fig.suptitle(title or "Recoverable push against duration, per strategy (x: none of the grid recovered)")
    return fig
