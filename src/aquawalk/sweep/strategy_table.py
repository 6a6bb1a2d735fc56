"""A strategy table from sweep rows and a small strategy grid run in process (the demo's).

The sweep layer's view of the balance strategies (:mod:`aquawalk.control.strategies`): the
strongest push each strategy survives and recovers from, per push duration and mount, from a
sweep's rows (``aquawalk ablation --strategies --sweep DIR``), and the demo's small push x duration x
strategy grid run case by case.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..control.strategies import STRATEGIES
from ..params import Params


@dataclasses.dataclass(frozen=True)
class SweepStrategyRow:
    """One strategy on one mount over a sweep's push size x duration grid (SI units).

    ``max_recoverable_push_mps`` per duration (key: the duration in s): the strongest push such
    that it and every weaker push of the grid were recovered in every seed (the sweep summary's
    definition; None when even the weakest was not). ``max_survived_push_mps``: the same with
    "did not fall" instead of "recovered". ``recovery_time_median_s``: median over the recovered
    cases, counted from the push's start. ``max_slip_m``: the largest stance-foot slip of the
    cases that did not fall. ``falls``: fall reason -> number of cases.
    """

    mount: str
    strategy: str
    cases: int
    max_recoverable_push_mps: dict[float, float | None]
    max_survived_push_mps: dict[float, float | None]
    recovery_time_median_s: float | None
    max_slip_m: float | None
    not_recovered_not_fallen: int
    falls: dict[str, int]
    #: ``backward`` (pushes from ahead, negative peaks) or ``forward`` (from behind, positive)
    direction: str = "backward"

    def to_json_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["max_recoverable_push_mps"] = {repr(k): v for k, v in self.max_recoverable_push_mps.items()}
        d["max_survived_push_mps"] = {repr(k): v for k, v in self.max_survived_push_mps.items()}
        return d


def _strongest(cells: Any, ok: Any, pushes: Sequence[float]) -> float | None:
    best: float | None = None
    for push in sorted(pushes, key=abs):
        at = ok[cells["peak_velocity_mps"] == push]
        if at.empty or not bool(at.all()):
            break
        best = float(push)
    return best


def sweep_strategy_table(rows: Any) -> list[SweepStrategyRow]:
    """The strategy table of a sweep's rows (a DataFrame of ``RowStore.read_rows``; several sweeps'
    rows may be concatenated), one row per (mount, strategy) in the order of :data:`STRATEGIES`."""
    from .summary import success_mask

    out: list[SweepStrategyRow] = []
    if rows is None or len(rows) == 0:
        return out
    ran = rows[rows["error"].isna()]
    mounts = sorted(set(ran["mount"]), key=lambda m: (m != "boom", m))
    durations = sorted(set(float(v) for v in ran["duration_s"]))
    for mount in mounts:
        on = ran[ran["mount"] == mount]
        for strategy, direction in (
            (s, d) for s in STRATEGIES if s in set(on["strategy"]) for d in ("backward", "forward")
        ):
            g = on[on["strategy"] == strategy]
            g = g[(g["peak_velocity_mps"] < 0) if direction == "backward" else (g["peak_velocity_mps"] > 0)]
            if g.empty:
                continue
            # its own grid of pushes (the sweeps of two mounts need not share one)
            pushes = sorted(set(float(v) for v in g["peak_velocity_mps"]), key=abs)
            ok = success_mask(g)
            alive = g["fell"] == False  # noqa: E712
            rec: dict[float, float | None] = {}
            surv: dict[float, float | None] = {}
            for d in durations:
                at = g["duration_s"] == d
                if not bool(at.any()):
                    continue
                rec[d] = _strongest(g[at], ok[at], pushes)
                surv[d] = _strongest(g[at], alive[at], pushes)
            times = g.loc[ok, "recovered_at_s"]
            slips = g.loc[alive, "max_slip_m"]
            falls: dict[str, int] = {}
            for reason in g.loc[~alive, "fall_reason"]:
                falls[str(reason)] = falls.get(str(reason), 0) + 1
            out.append(
                SweepStrategyRow(
                    mount=str(mount),
                    strategy=strategy,
                    cases=len(g),
                    max_recoverable_push_mps=rec,
                    max_survived_push_mps=surv,
                    recovery_time_median_s=float(np.median(times)) if len(times) else None,
                    max_slip_m=float(np.max(slips)) if len(slips) else None,
                    not_recovered_not_fallen=int((alive & ~ok).sum()),
                    falls=falls,
                    direction=direction,
                )
            )
    return out


def sweep_table_markdown(table: Sequence[SweepStrategyRow], ceiling: dict[str, Any] | None = None) -> str:
    """The strategy table as Markdown (for the docs): per mount, strategy and push direction, the
    strongest push recovered / survived per duration, the recovery time, the slip and the falls;
    with ``ceiling`` (:func:`aquawalk.balance.ceiling.push_ceiling`), the free robot's ceiling
    rows after it and each survived push as a fraction of the one-step ceiling."""
    durations = sorted({d for r in table for d in r.max_recoverable_push_mps})

    def push(v: float | None) -> str:
        return "none" if v is None else f"{v:g}"

    def limit(direction: str, d: float) -> float | None:
        if ceiling is None:
            return None
        key = "push_ceiling" if direction == "backward" else "push_ceiling_forward"
        for row in ceiling[key]:
            if row["duration_s"] is not None and abs(row["duration_s"] - d) < 1e-9:
                return float(row["one_step_mps"])
        return None

    def survived(r: SweepStrategyRow, d: float) -> str:
        v = r.max_survived_push_mps.get(d)
        text = f"{push(r.max_recoverable_push_mps.get(d))} / {push(v)}"
        top = limit(r.direction, d) if r.mount == "free" else None
        if v is not None and top:
            text += f" ({abs(v) / top:.0%})"
        return text

    head = ["mount", "strategy", "push from"]
    head += [f"{d:g} s: recovered / survived (m/s)" for d in durations]
    head += ["recovery time, median (s)", "largest slip, not fallen (mm)", "not recovered in time", "fell"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table:
        cells = [r.mount, r.strategy, "ahead" if r.direction == "backward" else "behind"]
        for d in durations:
            cells.append(survived(r, d))
        cells.append("–" if r.recovery_time_median_s is None else f"{r.recovery_time_median_s:.2f}")
        cells.append("–" if r.max_slip_m is None else f"{1000 * r.max_slip_m:.1f}")
        cells.append(str(r.not_recovered_not_fallen))
        n_fell = sum(r.falls.values())
        why = ", ".join(f"{n} {k}" for k, n in sorted(r.falls.items(), key=lambda kv: -kv[1]))
        cells.append(f"{n_fell} of {r.cases}" + (f" ({why})" if why else ""))
        lines.append("| " + " | ".join(cells) + " |")
    if ceiling is not None:
        lines += ["", _ceiling_markdown(ceiling, durations)]
    return "\n".join(lines)


def _ceiling_markdown(ceiling: dict[str, Any], durations: Sequence[float]) -> str:
    """The push ceiling's rows (m/s) for ``durations``: what the free robot's physics allows
    (``aquawalk analyze --push-ceiling``); the percentages above are of its one-step row."""
    head = ["ceiling (free mount)", "push from"] + [f"{d:g} s (m/s)" for d in durations]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, side in (("push_ceiling", "ahead"), ("push_ceiling_forward", "behind")):
        rows = {r["duration_s"]: r for r in ceiling[key] if r["duration_s"] is not None}
        for label, field in (
            ("ankle only", "ankle_only_mps"),
            ("one step, today's limits", "one_step_mps"),
            ("one step, the hardware's limits", "one_step_hardware_mps"),
            ("slip (robot held still)", "slip_mps"),
        ):
            cells = [label, side] + [f"{rows[d][field]:.3f}" if d in rows else "–" for d in durations]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_strategy_grid(
    params: Params,
    *,
    mounts: Sequence[str],
    pushes_mps: Sequence[float],
    durations_s: Sequence[float],
    strategies: Sequence[str] = STRATEGIES,
    seeds: int = 1,
    push_start_s: float = 2.5,
    duration_after_s: float = 4.0,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """A small push size x duration x strategy x mount grid, run in this process (the sweep's
    ``recover`` scenario, case by case): its rows (a DataFrame of the sweep's row columns) and its
    summary (:func:`aquawalk.sweep.summary.summarize`). ``progress(n)``: cases done so far;
    ``stop()`` true: no further case is started (the rows so far are kept).

    The big grid is a sweep (``examples/sweep_strategies*.toml``); this is for the demo.
    """
    import pandas as pd

    from ..experiments.recover import run_recover_case
    from .cases import build_cases
    from .config import SweepConfig
    from .summary import summarize

    config = SweepConfig(
        scenario="recover",
        peak_velocity_mps=tuple(pushes_mps),
        duration_s=tuple(durations_s),
        strategy=tuple(strategies),
        mount=tuple(mounts),
        seeds=seeds,
        duration_after_s=duration_after_s,
        push_start_s=push_start_s,
        params=params,
    )
    cases = build_cases(config)
    records: list[dict[str, Any]] = []
    for k, case in enumerate(cases):
        out = run_recover_case(case, params)
        records.append({"case_id": case.case_id, **case.inputs(), **out, "error": None})
        if progress is not None:
            progress(k + 1)
        if stop is not None and stop():
            break
    rows = pd.DataFrame.from_records(records)
    return rows, summarize(rows, config, cases)
