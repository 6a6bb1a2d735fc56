"""The demo's "strategies" section: the paper's two pushes answered by each balance strategy on both
mounts, and a small push size x duration grid per strategy and mount (the big one is a sweep)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..experiments.strategies import (
    StrategyRow,
    cop_figure,
    cop_window,
    recoverable_push_figure,
    run_strategy_comparison,
)
from ..params import Params
from ..sweep.strategy_table import SweepStrategyRow, run_strategy_grid, sweep_strategy_table
from . import signals
from .demo_context import DemoContext
from .progress import progress_bar, simulated_time_bar

if TYPE_CHECKING:
    from ..report import Section

#: length of each recovery run, s (the paper's second push is recovered at 7 s)
STRATEGY_RUN_S = 12.0
MOUNTS = ("boom", "free")
#: the demo's small grid per mount (the free robot falls at about -0.1 m/s for 1.5 s): pushes, m/s
GRID_PUSHES_MPS = {"boom": (-0.3,), "free": (-0.05, -0.1)}
GRID_DURATIONS_S = (0.5, 1.5)
#: the grid's push reaches the robot after the upstream sensor's lead (1 m / 0.5 m/s); time after, s
GRID_PUSH_START_S = 2.5
GRID_AFTER_S = 6.0


def _fmt_push(v: float | None) -> str:
    return "none" if v is None else f"{v:g}"


def _push_rows(rows: list[StrategyRow]) -> list[list[Any]]:
    return [
        [
            r.strategy,
            r.fell if not r.fell else f"{r.fall_reason} at {r.fell_at_s:.2f} s",
            ", ".join("-" if x is None else f"{x:.2f}" for x in r.recovery_times_s),
            r.max_foot_slip_m,
            r.steps,
            r.uzmp_in_soles_during_pushes,
            r.cop_in_soles_during_pushes,
            r.max_uzmp_outside_m,
        ]
        for r in rows
    ]


def _tick(bar: Any) -> None:
    bar.update(1)


def strategies_step(ctx: DemoContext) -> None:
    """The "strategies" section: the paper's pushes per strategy on each mount, then the small grid
    per strategy and mount (table, figure, outcome), and their numbers in the summary."""
    out = ctx.out_dir / "strategies"
    out.mkdir(parents=True, exist_ok=True)
    s = ctx.report.section("Balance strategies beyond the paper")
    s.paragraph(
        "The paper's two pushes, answered five ways (docs/planner.md): paper (Eq 13-14, the reaction "
        "step; the baseline), flow-mpc (the fluid term in the MPC's Uzmp, the sensed flow held), "
        "footstep-mpc (flow-mpc choosing its next two footholds), upstream (footstep-mpc fed by an upstream "
        "flow sensor 1 m ahead) and oracle (footstep-mpc told the true future flow: an upper bound), on "
        "the boom mount (the rig holds the pitch) and on the free mount (the robot can fall). During the "
        "pushes means the samples where the current is stronger than 0.01 m/s. Then a small grid of "
        "pushes per strategy and mount; the full sweep (several seeds, more pushes and durations) is in "
        "docs/control.md with its command."
    )
    summary: dict[str, Any] = {}
    for mount in MOUNTS:
        summary[mount] = _compare_on_mount(ctx, s, mount)
        if signals.received() is not None:
            ctx.summary["strategies"] = summary
            return
    grids, table = _run_grid(ctx)
    _grid_table(s, table)
    _grid_figure(s, grids)
    _grid_outcome(s, table)
    summary["grid"] = [r.to_json_dict() for r in table]
    ctx.summary["strategies"] = summary


def _compare_on_mount(ctx: DemoContext, s: Section, mount: str) -> list[dict[str, Any]]:
    """The paper's pushes answered by each strategy on ``mount`` (:data:`STRATEGY_RUN_S` each): their
    table and CoP figure added to ``s``; returns the rows as JSON."""
    params: Params = ctx.params.with_overrides(robot={"mount": mount})
    with simulated_time_bar(5 * STRATEGY_RUN_S, f"demo: strategies ({mount})") as progress:
        rows, results = run_strategy_comparison(params, duration_s=STRATEGY_RUN_S, progress=progress)
    s.add_table(
        f"The paper's pushes per strategy, {mount} mount",
        [
            "strategy",
            "fell",
            "recovered at (s)",
            "largest slip (m)",
            "steps",
            "Uzmp in the soles during the pushes",
            "measured CoP in the soles during the pushes",
            "Uzmp past the soles at worst (m)",
        ],
        _push_rows(rows),
    )
    window, title = cop_window(params)
    if mount == "boom":
        look = "how far and how long the Uzmp leaves the grey band; where the band widens, a step."
    else:
        look = (
            "the measured CoP (red) pinned at an edge of the band while the CoM (dashed) moves on: the "
            "soles saturate; the red line marks a fall."
        )
    fig = cop_figure(results, window, title=title)
    s.figure(
        fig,
        f"strategies/strategies_cop_{mount}",
        f"{mount} mount, the paper's pushes (-0.15 m/s from 0 s, -0.2 m/s from 5 s): the measured Uzmp "
        "(Eq 8), the measured CoP and the CoM against the soles on the floor (grey: the heel and toe "
        "points that carry load, a line where a sole rests on its heel or toe only), the pushes "
        "(blue), one panel per strategy.",
        look_for=look,
    )
    return [r.to_json_dict() for r in rows]


def _run_grid(ctx: DemoContext) -> tuple[list[dict[str, Any]], list[SweepStrategyRow]]:
    """The small grid per mount (:data:`GRID_PUSHES_MPS` x :data:`GRID_DURATIONS_S`, every strategy,
    one seed): each mount's grid summary, and the rows of the table per strategy and mount."""
    n_cases = sum(len(GRID_PUSHES_MPS[m]) for m in MOUNTS) * len(GRID_DURATIONS_S) * 5
    grids = []
    table = []
    with progress_bar(n_cases, "demo: strategy grid", unit="case") as bar:
        for mount in MOUNTS:
            rows_df, grid_summary = run_strategy_grid(
                ctx.params,
                mounts=(mount,),
                pushes_mps=GRID_PUSHES_MPS[mount],
                durations_s=GRID_DURATIONS_S,
                push_start_s=GRID_PUSH_START_S,
                duration_after_s=GRID_AFTER_S,
                progress=lambda _n: _tick(bar),
                stop=lambda: signals.received() is not None,
            )
            grids.append(grid_summary)
            table += sweep_strategy_table(rows_df)
    return grids, table


def _grid_table(s: Section, table: list[SweepStrategyRow]) -> None:
    """The grid's table: per mount and strategy, the strongest push recovered / survived per push
    duration (m/s), the median recovery time (s), the largest slip (m) and the falls."""
    durations = GRID_DURATIONS_S
    s.add_table(
        "A small grid per strategy and mount (one seed; pushes from 2.5 s, 6 s after): the strongest "
        "push recovered / survived with every weaker one of the grid",
        ["mount", "strategy"]
        + [f"{d:g} s push: recovered / survived (m/s)" for d in durations]
        + ["recovery time, median (s)", "largest slip, not fallen (m)", "fell"],
        [
            [r.mount, r.strategy]
            + [
                _fmt_push(r.max_recoverable_push_mps.get(d))
                + " / "
                + _fmt_push(r.max_survived_push_mps.get(d))
                for d in durations
            ]
            + [
                r.recovery_time_median_s,
                r.max_slip_m,
                ", ".join(f"{n} {k}" for k, n in r.falls.items()) or "0",
            ]
            for r in table
        ],
    )


def _grid_figure(s: Section, grids: list[dict[str, Any]]) -> None:
    """The figure of the strongest push recovered against its duration, per strategy and mount."""
    pushes = ", ".join(f"{m}: {', '.join(f'{v:g}' for v in GRID_PUSHES_MPS[m])} m/s" for m in MOUNTS)
    s.figure(
        recoverable_push_figure(grids, title="The demo's small grid: recoverable push against duration"),
        "strategies/recoverable_push",
        f"The strongest push of the demo's grid ({pushes}) recovered, with every weaker one, per push "
        "duration: one line per strategy, one panel per mount. A coarse grid (the full sweep is in "
        "docs/control.md): a line at the grid's strongest push may recover more.",
        look_for="which strategy's line lies highest on the free mount; an x at 0: not even the weakest "
        "push of the grid was recovered.",
    )


def _grid_outcome(s: Section, table: list[SweepStrategyRow]) -> None:
    """Which strategies recovered the strongest pushes of the grid on the free mount, in words."""
    durations = GRID_DURATIONS_S
    free = [r for r in table if r.mount == "free"]
    if free:

        def reach(r: SweepStrategyRow) -> float:
            return sum(abs(v or 0.0) for v in r.max_recoverable_push_mps.values())

        top = max(reach(r) for r in free)
        best = [r.strategy for r in free if reach(r) == top]
        lead = next(r for r in free if reach(r) == top)
        s.outcome(
            "On the free mount the strongest pushes of this grid were recovered (with every weaker one) by "
            + ", ".join(best)
            + ": "
            + ", ".join(
                f"{_fmt_push(lead.max_recoverable_push_mps.get(d))} m/s for {d:g} s" for d in durations
            )
            + ". The boom holds the pitch, so there a Uzmp outside the soles tips nothing: the free mount is "
            "where the strategies are told apart."
        )
