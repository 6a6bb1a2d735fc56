"""The demo's steps and their runner (``aquawalk demo``, whose command line is :mod:`.demo`).

Each part of the demo is a step ``(DemoContext) -> None`` in :data:`DEMO_STEPS`; a step adds
a section to the report and its numbers to the summary. The report is rewritten after every
step, so an interrupted demo keeps what it had finished.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import PAPER_VALUES, analyze, plot_analysis
from ..params import Params
from ..planning.pipeline import plan_reaction, plan_walk
from ..planning.plan import Plan
from ..planning.plot import plot_plan, uzmp_outside_support
from ..report import Report
from ..sim.current import CurrentField, paper_pushes
from . import signals
from .demo_context import DemoContext
from .demo_experiments import ablation_step, recover_step, walk_step
from .demo_mounts import mounts_step
from .demo_quadruped import quadruped_step
from .demo_strategies import strategies_step
from .demo_thrust import thrust_step
from .outputs import keep_summary_on_signal, write_summary
from .progress import progress_bar


def analysis_step(ctx: DemoContext) -> None:
    a = analyze(ctx.params, -0.15)
    a2 = analyze(ctx.params, -0.2)
    s = ctx.report.section("Analysis of the underwater pendulum")
    s.paragraph(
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
    s.outcome(
        f"Eq 14 with Table 2's constants gives Uzmp_aux = {a.uzmp_aux_m:.3f} m at -0.15 m/s, about three "
        "times Fig 25's -0.05 m: the paper's figure and its equation disagree, and the equation is what "
        f"runs here. The slip limit of Eq 24, {a.slip_velocity_limit_mps:.3f} m/s, rounds to the paper's "
        "0.3 m/s."
    )
    s.figure(
        plot_analysis(ctx.params),
        "analysis",
        "Left: the auxiliary Uzmp of Eq 14 over the fluid velocity, with the paper's two values of Fig 25 "
        "(red dots) and Eq 14 at the same velocities (open squares). Right: the damping force on the "
        "walking robot against its speed, and the friction it can hold (Eq 24).",
        look_for="the red dots (the paper) lie well above the curve: Fig 25's offsets are a third to a "
        "half of Eq 14's; the slip limit is where the damping crosses the friction line.",
    )
    paper_slip = PAPER_VALUES["slip_velocity_limit_mps"][0]
    # the paper gives one significant figure: the twin's value agrees when it rounds to it
    rounded = float(f"{a.slip_velocity_limit_mps:.1g}")
    verdict = "reproduced" if rounded == paper_slip else "differs"
    why = f"{a.slip_velocity_limit_mps:.3g} m/s rounds to {rounded:g} m/s, the paper's one figure"
    ctx.report.add_summary(
        "slip limit (Eq 24)",
        a.slip_velocity_limit_mps,
        paper_slip,
        "m/s",
        why,
        section=s,
        verdict=verdict,
        doc="docs/physics.md",
        doc_section="Numbers that differ from the paper's",
    )
    ctx.summary["analysis"] = a.to_json_dict() | {"uzmp_aux_m_at_-0.2": a2.uzmp_aux_m}


def planning_step(ctx: DemoContext) -> None:
    """A planned walk (Fig 20) with each method, and a planned reaction to two pushes (Fig 24-26)."""
    s = ctx.report.section("Walking pattern and reaction step (planner)")
    s.paragraph(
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
            s.figure(
                plot_plan(plan, "Planned walk (MPC): CoM, Uzmp, feet (content of Fig 20)"),
                "plan_walk",
                "The walk as the MPC plans it, before any simulation: top, the CoM and the planned Uzmp "
                "over the support region of the planned feet; middle and bottom, the feet along x and their "
                "height.",
                look_for="the planned Uzmp stays inside the grey support band and follows the dashed "
                "reference from foot to foot; the CoM moves smoothly ahead of each step.",
            )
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
    s.figure(
        plot_plan(plan, "Planned reaction (MPC): content of Figs 24-26"),
        "plan_reaction",
        "The planner alone, given the two pushes: the CoM and Uzmp over the support (top), the feet "
        "(middle), the fluid velocity at the trunk and the Uzmp_aux of Eq 14 with the reference held. "
        + _reaction_jump_text(ctx.params, plan),
        look_for="at each push the reference jumps by Uzmp_aux, leaves the feet, and a foot steps back so "
        "that the support band covers it again.",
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


def _reaction_jump_text(params: Params, plan: Plan) -> str:
    """Why the planned Uzmp of the reaction leaves the feet where it does, in words from the plan."""
    worst = uzmp_outside_support(plan)
    if worst is None:
        return "The planned Uzmp stays over the planned feet."
    t_out, u_out, d_out = worst
    horizon = params.mpc.prediction_horizon * params.mpc.dt
    text = (
        f"The planned Uzmp leaves the feet farthest at t = {t_out:.3g} s: {u_out:+.3g} m, {d_out:.3g} m "
        "outside them (labelled)."
    )
    if t_out < 1.0:
        text += (
            " The first push begins at the plan's first sample with the CoM at rest, so the planner has "
            "no time to lean back beforehand: to throw the CoM back to the shifted reference at once it "
            "first moves the Uzmp ahead of the CoM (an inverted pendulum accelerates away from its Uzmp, "
            f"Eq 9). The second push is within the MPC's horizon ({horizon:.3g} s) before it begins, so "
            "the offline plan moves the CoM back early and shows no such overshoot; online the push is "
            "known only once sensed."
        )
    return text


def _scatter_text(result: Any) -> str:
    """The trials' scatter of C_m (or m') as a share of the mean, in words (%)."""
    if result.added_mass_coefficients is not None:
        mean, std = result.mean_added_mass_coefficient, result.std_added_mass_coefficient
    else:
        mean, std = result.mean_added_mass_kg, result.std_added_mass_kg
    if mean is None or std is None or not np.isfinite(std) or mean == 0:
        return "an unknown share"
    return f"{100 * std / abs(mean):.2g} %"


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
    summary = rt.to_json_dict()
    table = added_mass_table(ctx.params)
    s = ctx.report.section("Hydrodynamic identification")
    s.paragraph(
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
    s.outcome(
        f"The files give back the added mass within {100 * abs(summary['added_mass_relative_error']):.2g} % "
        "and the damping coefficients that made them: the identification code recovers a known truth from "
        "noisy records, as the paper's procedure would on the real rig."
    )
    s.figure(
        plot_added_mass(rt.added_mass, records),
        "identification/added_mass",
        "Left: one simulated free-decay trial (displacement about equilibrium) with the fit of Eq 20 and its "
        "envelope (content of Fig 15). Right: the added-mass coefficient C_m of each trial with the mean, "
        "one standard deviation and the paper's mean 1.89 (Fig 16).",
        look_for="the fit lies on the samples; the trials scatter around their mean by "
        + _scatter_text(rt.added_mass)
        + " (one standard deviation; the axis spans at least ±5 % of the mean).",
    )
    s.figure(
        plot_damping(rt.damping, read_force_velocity_csv(rt.towing_file)),
        "identification/damping",
        "Towing force against flow speed with the fitted linear and quadratic damping and the paper's "
        "Table 2 curve (content of Fig 18); below, the residuals.",
        look_for="the fit and the paper's curve coincide; the residuals show no trend with speed.",
    )
    s.link(rt.trial_files[0], "a free-decay trial (t, y)")
    s.link(rt.towing_file, "the towing sweep (v, force)")
    ctx.summary["identification"] = summary | {"table1_total_kg": table.total_kg}


def simulation_step(ctx: DemoContext) -> None:
    from ..sim.checks import run_checks
    from ..sim.model import write_model
    from ..sim.plots import plot_push_response, push_response

    robot, scene = write_model(ctx.params, ctx.out_dir / "model")
    chk = run_checks(ctx.params)
    log = push_response(ctx.params)
    log.to_csv(ctx.out_dir / "push_response.csv")
    s = ctx.report.section("The MuJoCo twin")
    s.paragraph(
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
    s.figure(
        plot_push_response(log),
        "push_response",
        (
            "The robot with its valves frozen at the holding command (no feedback) under the two pushes "
            "of Section 3.2: it is carried off as an inverted pendulum. The fluid sensor reads the flow "
            "relative to the trunk; its Morison observer keeps the flow's inertia force on the sphere "
            "from being read as drag (about 10 % high at the peaks, docs/simulation.md)."
        ),
        look_for="the sensed velocity (orange) follows the true relative one (green), reading a little high "
        "at the first peak; without feedback the trunk is carried downstream by "
        f"{1000 * abs(float(log['x'][-1] - log['x'][0])):.0f} mm and sinks by "
        f"{1000 * abs(float(log['z'][-1] - log['z'][0])):.0f} mm: this is what the controller has to "
        "prevent.",
    )
    s.link(robot, "the robot (MJCF)")
    s.link(scene, "the scene: robot, floor, water, camera (open it in MuJoCo's viewer)")
    s.link(ctx.out_dir / "push_response.csv", "the log of this figure")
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
    ("mounts", mounts_step),
    ("strategies", strategies_step),
    ("thrust", thrust_step),
    ("quadruped", quadruped_step),
]


REPORT_INTRO = (
    "What the toolkit computes and simulates with the parameters below, after Cely et al., Dynamic "
    "Walking of a Legged Robot in Underwater Environments (Sensors 19, 3588, 2019): the underwater "
    "pendulum's closed-form numbers, the planner, the identification of added mass and damping, and the "
    "MuJoCo twin walking and recovering from pushes of water in closed loop. Every number on this page "
    "was measured in this run; the paper's own numbers stand beside them."
)


def run_demo(
    out: Path,
    params: Params,
    *,
    params_file: str | None = None,
    video: bool = True,
    figure_format: str = "png",
    steps: Sequence[tuple[str, Callable[[DemoContext], None]]] | None = None,
) -> DemoContext:
    """Run the demo's ``steps`` (default :data:`DEMO_STEPS`) into ``out``; the report and
    ``summary.json`` are rewritten after each step. Returns the context (its report included)."""
    from ..provenance import provenance

    report = Report(
        out, "aquawalk: dynamic walking under water", figure_format=figure_format, intro=REPORT_INTRO
    )
    prov = provenance(params, params_file, seed=0)
    report.provenance.update(prov)
    report.add_file(out / "summary.json", "every number of this page, as JSON")
    ctx = DemoContext(out, params, report, {"provenance": prov}, video=video)
    timings: dict[str, float] = {}
    todo = DEMO_STEPS if steps is None else steps
    with (
        keep_summary_on_signal(out / "summary.json", ctx.summary),
        progress_bar(len(todo), "demo", unit="stage") as bar,
    ):
        for name, step in todo:
            bar.set_postfix_str(name)
            t0 = time.perf_counter()
            step(ctx)
            timings[name] = time.perf_counter() - t0
            bar.update(1)
            ctx.summary["wall_time_s"] = timings
            report.stage_times = dict(timings)
            if signals.received() is not None:  # a run inside the step was stopped: stop here
                ctx.summary["interrupted"] = True
            write_summary(out / "summary.json", ctx.summary)
            with signals.deferred():
                report.write()
            if ctx.summary.get("interrupted"):
                bar.close()
                break
    return ctx
