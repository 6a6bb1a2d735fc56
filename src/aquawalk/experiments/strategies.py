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
from ..figures import legend_outside, new_figure, support_band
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


def cop_figure(results: dict[str, RecoverResult], window: tuple[float, float]) -> Figure:
    """Uzmp and measured CoP against the soles during a push: one panel per strategy."""
    names = list(results)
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
        ax.plot(t[m], log["uzmp_true"][m], color="C4", lw=1, label="Uzmp (Eq 8, measured)")
        ax.plot(t[m], log["cop_x"][m], color="C3", lw=1, label="CoP (measured)")
        ax.plot(t[m], log["x"][m], color="k", lw=1, ls="--", label="CoM x (measured)")
        ax.set_ylabel(f"{name}\nx (m)")
        ax.grid(True, alpha=0.3)
    legend_outside(axes[0])
    axes[0].set_title("The second push: Uzmp and measured CoP against the soles, per strategy")
    axes[-1].set_xlabel("time (s)")
    return fig


def recoverable_push_figure(summary: dict[str, Any], title: str = "") -> Figure:
    """``max_recoverable_push_mps`` (magnitude) against push duration, one line per strategy.

    ``summary`` is a sweep's ``summary.json`` with ``strategy`` among its axes.
    """
    entries = summary.get("max_recoverable_push_by_model") or []
    by: dict[str, list[tuple[float, float]]] = {}
    for e in entries:
        v = e.get("max_recoverable_push_mps")
        by.setdefault(str(e.get("strategy", "paper")), []).append(
            (float(e["duration_s"]), math.nan if v is None else abs(float(v)))
        )
    fig = new_figure(8, 4.5)
    ax = fig.subplots()
    for k, name in enumerate(s for s in STRATEGIES if s in by):
        pts = sorted(by[name])
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", color=f"C{k}", label=name)
    ax.set_xlabel("push duration (s)")
    ax.set_ylabel("largest recovered push |v| (m/s)")
    ax.set_title(title or "Recoverable push against duration, per strategy")
    ax.grid(True, alpha=0.3)
    legend_outside(ax)
    return fig
