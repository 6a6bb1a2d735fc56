"""``aquawalk demo``: run the main jobs with the built-in defaults and write a report.

Each part of the demo is a step ``(DemoContext) -> None`` in :data:`DEMO_STEPS`; a step adds
a section to the report and its numbers to the summary. The report is rewritten after every
step, so an interrupted demo keeps what it had finished.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..analysis import PAPER_VALUES, analyze, plot_analysis
from ..planning.pipeline import plan_reaction, plan_walk
from ..planning.plot import plot_plan
from ..report import Report
from ..sim.current import CurrentField, paper_pushes
from .common import add_mount_argument, add_params_argument, ensure_out_dir, params_from_args, write_json
from .demo_context import DemoContext
from .demo_experiments import ablation_step, recover_step, walk_step


def analysis_step(ctx: DemoContext) -> None:
    a = analyze(ctx.params, -0.15)
    a2 = analyze(ctx.params, -0.2)
    fig = plot_analysis(ctx.params, ctx.out_dir / "analysis.png")
    s = ctx.report.section("Analysis of the underwater pendulum")
    s.paragraphs.append(
        "Closed-form numbers from the model (Eq 3, 9, 14, 24) with the parameters in use. "
        "Where the paper reports a number, it stands beside ours; the differences are arithmetic, "
        "explained in docs/physics.md."
    )
    s.add_table(
        "Analysis",
        ["quantity", "ours", "paper", "unit", "source of the paper's number"],
        [
            [
                "slip velocity limit (Eq 24)",
                a.slip_velocity_limit_mps,
                PAPER_VALUES["slip_velocity_limit_mps"][0],
                "m/s",
                PAPER_VALUES["slip_velocity_limit_mps"][1],
            ],
            [
                "Uzmp_aux at v = -0.15 m/s (Eq 14)",
                a.uzmp_aux_m,
                PAPER_VALUES["uzmp_aux_m_at_-0.15"][0],
                "m",
                PAPER_VALUES["uzmp_aux_m_at_-0.15"][1],
            ],
            [
                "Uzmp_aux at v = -0.2 m/s (Eq 14)",
                a2.uzmp_aux_m,
                PAPER_VALUES["uzmp_aux_m_at_-0.2"][0],
                "m",
                PAPER_VALUES["uzmp_aux_m_at_-0.2"][1],
            ],
            ["Uzmp velocity gain (Eq 9)", a.uzmp_velocity_gain_s, None, "s", "paper's sign is the opposite"],
            ["Uzmp acceleration gain (Eq 9)", a.uzmp_acceleration_gain_s2, None, "s^2", ""],
            ["effective gravity", a.effective_gravity_mps2, None, "m/s^2", ""],
            ["pendulum rate", a.pendulum_rate_per_s, None, "1/s", ""],
            [
                "walk limit, underwater Froude 0.5",
                a.froude_walk_limit_mps,
                None,
                "m/s",
                "proposed in Section 4",
            ],
        ],
    )
    s.figures.append((ctx.report.rel(fig), "Eq 14 against Fig 25's values; Eq 24's slip limit."))
    ctx.summary["analysis"] = a.to_json_dict() | {"uzmp_aux_m_at_-0.2": a2.uzmp_aux_m}


def planning_step(ctx: DemoContext) -> None:
    """A planned walk (Fig 20) with each method, and a planned reaction to two pushes (Fig 24-26)."""
    s = ctx.report.section("Walking pattern and reaction step (planner)")
    s.paragraphs.append(
        "The default gait of [gait] planned by the MPC (Np 90, Nc 20, dt and weights from [mpc], "
        "see docs/planner.md), the constrained MPC and Kajita's preview control; then the reaction "
        "of a standing robot to two pushes of water shaped after Fig 24 (-0.15 m/s peak at t = 0 s, "
        "about -0.2 m/s from t = 5 s): Uzmp_aux by Eq 14 of the extreme over the first 0.5 s, "
        "added to the reference, and a step back."
    )
    rows = []
    summary: dict[str, Any] = {}
    for method in ("mpc", "mpc-constrained", "preview"):
        plan = plan_walk(ctx.params, method)
        m = plan.summary()
        summary[method] = m
        rows.append(
            [
                method,
                m["dt_s"],
                m["uzmp_rms_error_m"],
                m["max_abs_uzmp_error_m"],
                m["mean_com_speed_mps"],
                m["step_latency_us_median"],
            ]
        )
        if method == "mpc":
            fig = plot_plan(
                plan, ctx.out_dir / "plan_walk.png", "Planned walk (MPC): CoM, Uzmp, feet (Fig 20)"
            )
            s.figures.append((ctx.report.rel(fig), "Planned walk with the MPC (content of Fig 20)."))
    s.add_table(
        "Planned walk",
        [
            "method",
            "dt (s)",
            "Uzmp RMS error (m)",
            "max |error| (m)",
            "mean CoM speed (m/s)",
            "median update (µs)",
        ],
        rows,
    )
    # the same two pushes as the closed-loop experiment (aquawalk.sim.current.paper_pushes)
    field = CurrentField(paper_pushes(ctx.params.current))
    t = np.arange(0.0, 12.0 + 1e-9, 0.01)
    v = np.array([field.at(float(tk))[0] for tk in t])
    plan, reaction = plan_reaction(ctx.params, t, v, "mpc")
    fig = plot_plan(plan, ctx.out_dir / "plan_reaction.png", "Planned reaction (MPC): Fig 24-26")
    s.figures.append(
        (ctx.report.rel(fig), "Reaction to two pushes: fluid velocity, Uzmp_aux, CoM, step back.")
    )
    s.add_table(
        "Disturbances (Eq 14 beside Fig 25)",
        ["t start (s)", "peak v (m/s)", "Uzmp_aux ref, ours (m)", "paper, Fig 25 (m)"],
        [
            [d.t_start_s, d.peak_fluid_velocity_mps, d.uzmp_aux_ref_m, paper]
            for d, paper in zip(reaction.disturbances, (-0.05, -0.1), strict=False)
        ],
    )
    summary["reaction"] = {
        "disturbances": [d.to_json_dict() for d in reaction.disturbances],
        "final_com_x_m": float(plan.x[-1]),
    }
    ctx.summary["planning"] = summary


def identification_step(ctx: DemoContext) -> None:
    """Table 1 and the identification round trip on the MuJoCo rigs (section 2.5, Figs 14-18)."""
    from ..identify import (
        added_mass_table,
        plot_added_mass,
        plot_damping,
        read_decay_csv,
        read_force_velocity_csv,
        run_rig,
    )

    out = ctx.out_dir / "identification"
    rt = run_rig(out, trials=10, seed=0, params=ctx.params)
    records = [read_decay_csv(f) for f in rt.trial_files]
    fig_am = plot_added_mass(rt.added_mass, records, out / "added_mass.png")
    fig_d = plot_damping(rt.damping, read_force_velocity_csv(rt.towing_file), out / "damping.png")
    summary = rt.to_json_dict()
    table = added_mass_table(ctx.params)
    s = ctx.report.section("Hydrodynamic identification")
    s.paragraphs.append(
        "The free-decay rig of Fig 14 (scale model and weight on a 120 N/m spring, in water) and a towing "
        "sweep of the hip are simulated in MuJoCo with known added mass and damping, with sensor noise; the "
        "trials are written as CSV files and identified back by the same code as `aquawalk identify "
        "added-mass` and `aquawalk identify damping` (Eq 19-23, Fig 18). The rig's constants reproduce "
        "Fig 15 (zeta = 0.0339, w_d = 4.36 rad/s); docs/identification.md gives the arithmetic."
    )
    s.add_table(
        "Round trip: simulated with the truth, identified from the files",
        ["quantity", "truth", "identified", "paper", "unit"],
        [
            [
                "added mass m' of the rig",
                summary["true_added_mass_kg"],
                summary["mean_added_mass_kg"],
                None,
                "kg",
            ],
            [
                "C_m (Eq 19)",
                summary["true_added_mass_coefficient"],
                summary["mean_added_mass_coefficient"],
                1.89,
                "",
            ],
            ["damping ratio zeta", summary["true_damping_ratio"], summary["mean_damping_ratio"], 0.0339, ""],
            [
                "damped frequency w_d",
                summary["true_damped_frequency_rad_s"],
                summary["mean_damped_frequency_rad_s"],
                4.36,
                "rad/s",
            ],
            ["X_u", summary["true_linear_damping"], summary["linear_damping"], 18.6, "N s/m"],
            ["X_u|u|", summary["true_quadratic_damping"], summary["quadratic_damping"], 134.4, "N s^2/m^2"],
        ],
    )
    s.add_table(
        "Table 1: added mass of each body, with geometric checks of C_m",
        ["body", "m (kg)", "m' (kg)", "m + m' (kg)", "C_m", "geometric C_m"],
        [
            [b.name, b.mass_kg, b.added_mass_kg, b.total_kg, b.added_mass_coefficient, b.geometric_estimate]
            for b in table.bodies
        ]
        + [["sum", None, None, table.total_kg, None, None]],
    )
    s.figures.append(
        (
            ctx.report.rel(fig_am),
            "A simulated free-decay trial with its fit (Fig 15); C_m per trial (Fig 16).",
        )
    )
    s.figures.append((ctx.report.rel(fig_d), "Towing force against speed with the fitted damping (Fig 18)."))
    ctx.summary["identification"] = summary | {"table1_total_kg": table.total_kg}


def simulation_step(ctx: DemoContext) -> None:
    from ..sim.checks import run_checks
    from ..sim.model import write_model
    from ..sim.plots import plot_push_response, push_response

    robot, scene = write_model(ctx.params, ctx.out_dir / "model")
    chk = run_checks(ctx.params)
    log = push_response(ctx.params)
    log.to_csv(ctx.out_dir / "push_response.csv")
    fig = plot_push_response(log, ctx.out_dir / "push_response.png")
    s = ctx.report.section("The MuJoCo twin")
    s.paragraphs.append(
        "The planar biped on its boom, generated from the parameters (model/robot.xml, model/scene.xml): "
        "added mass in the inertia, buoyancy by gravcomp, damping on the velocity relative to the current, "
        "hydraulic cylinders at 20 bar, the prototype's sensors. Physics checks of aquawalk sim-check:"
    )
    s.add_table(
        "sim-check",
        ["quantity", "simulated", "expected", "unit"],
        [
            ["net weight on the floor", chk.net_weight_n, chk.expected_net_weight_n, "N"],
            ["tow drag at 0.1 m/s", chk.tow_drag_n, chk.expected_tow_drag_n, "N"],
            ["apparent mass along x", chk.apparent_mass_x_kg, chk.expected_apparent_mass_x_kg, "kg"],
            ["max energy gain, 5 s passive", chk.max_energy_gain_j, 0.0, "J"],
            ["MuJoCo warnings", len(chk.warnings), 0, ""],
        ],
    )
    s.figures.append(
        (
            ctx.report.rel(fig),
            "The robot with its valves frozen at the holding command (no feedback) under the two pushes "
            "of Section 3.2: it is carried off as an inverted pendulum. The fluid sensor reads the flow "
            "relative to the trunk; its Morison observer keeps the flow's inertia force on the sphere "
            "from being read as drag (about 10 % high at the peaks, docs/simulation.md).",
        )
    )
    ctx.summary["sim_check"] = chk.to_json_dict()
    ctx.summary["model_files"] = [str(robot.relative_to(ctx.out_dir)), str(scene.relative_to(ctx.out_dir))]


#: The demo's steps, in order. Later parts of the toolkit append theirs here.
DEMO_STEPS: list[tuple[str, Callable[[DemoContext], None]]] = [
    ("analysis", analysis_step),
    ("planning", planning_step),
    ("identification", identification_step),
    ("simulation", simulation_step),
    ("walk", walk_step),
    ("recover", recover_step),
    ("ablation", ablation_step),
]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="run the main jobs with the defaults and write an HTML report")
    add_params_argument(p)
    add_mount_argument(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (index.html, summary.json)")
    p.add_argument("--no-video", action="store_true", help="skip rendering videos")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out = ensure_out_dir(args.out)
    params = params_from_args(args)
    report = Report(out, "aquawalk: dynamic walking under water")
    ctx = DemoContext(out, params, report, {}, video=not args.no_video)
    timings: dict[str, float] = {}
    for name, step in DEMO_STEPS:
        t0 = time.perf_counter()
        step(ctx)
        timings[name] = time.perf_counter() - t0
        ctx.summary["wall_time_s"] = timings
        report.write()
        write_json(out / "summary.json", ctx.summary)
    print(f"report: {out / 'index.html'}")
    return 0
