"""The demo's "strategies" section: the paper's two pushes answered by each balance strategy."""

from __future__ import annotations

from ..experiments.strategies import cop_figure, run_strategy_comparison, second_push_window
from .demo_context import DemoContext
from .progress import simulated_time_bar

#: length of each recovery run, s (the paper's second push is recovered at 7 s)
STRATEGY_RUN_S = 12.0


def strategies_step(ctx: DemoContext) -> None:
    out = ctx.out_dir / "strategies"
    out.mkdir(parents=True, exist_ok=True)
    with simulated_time_bar(5 * STRATEGY_RUN_S, "demo: strategies") as progress:
        rows, results = run_strategy_comparison(ctx.params, duration_s=STRATEGY_RUN_S, progress=progress)
    s = ctx.report.section("Balance strategies beyond the paper")
    s.paragraph(
        "The paper's two pushes, answered five ways (docs/planner.md): paper (Eq 13-14, the reaction "
        "step; the baseline), flow-mpc (the fluid term in the MPC's Uzmp, the sensed flow held), "
        "footstep-mpc (flow-mpc choosing its next two footholds), upstream (footstep-mpc fed by an upstream "
        "flow sensor 1 m ahead) and oracle (footstep-mpc told the true future flow: an upper bound). "
        "During the pushes means the samples where the current is stronger than 0.01 m/s. The strongest "
        "push each strategy survives, per push duration, comes from a sweep "
        "(examples/sweep_strategies.toml; the table in docs/control.md)."
    )
    s.add_table(
        "The paper's pushes per strategy",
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
        [
            [
                r.strategy,
                r.fell,
                ", ".join("-" if x is None else f"{x:.2f}" for x in r.recovery_times_s),
                r.max_foot_slip_m,
                r.steps,
                r.uzmp_in_soles_during_pushes,
                r.cop_in_soles_during_pushes,
                r.max_uzmp_outside_m,
            ]
            for r in rows
        ],
    )
    by = {r.strategy: r for r in rows}
    paper = by.get("paper")
    best = max(rows, key=lambda r: r.uzmp_in_soles_during_pushes)
    s.outcome(
        f"The Uzmp stayed inside the soles during the pushes {100 * best.uzmp_in_soles_during_pushes:.0f} % "
        f"of the time with {best.strategy}"
        + (
            f", against {100 * paper.uzmp_in_soles_during_pushes:.0f} % with the paper's reaction. "
            if paper is not None and best is not paper
            else ". "
        )
        + "On the boom mount the measured CoP is the contact-force-weighted point of the loaded heels and "
        "toes, inside the soles by construction, and the boom carries the moment a Uzmp outside them asks "
        "for: the Uzmp columns are the ones that tell the strategies apart here."
    )
    fig = cop_figure(results, second_push_window(ctx.params))
    s.figure(
        fig,
        "strategies/strategies_cop",
        "The second push (-0.2 m/s from 5 s): the measured Uzmp (Eq 8), the measured CoP and the CoM "
        "against the soles on the floor (grey), one panel per strategy.",
        look_for="how far and how long the Uzmp leaves the grey band; where the band widens, a step.",
    )
    ctx.summary["strategies"] = [r.to_json_dict() for r in rows]
