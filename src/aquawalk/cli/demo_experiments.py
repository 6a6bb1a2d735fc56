"""The demo's closed-loop sections: walking (Figs 19-22), recovery (Figs 23-27) and the ablation."""

from __future__ import annotations

from ..experiments.ablation import run_ablation
from ..experiments.plots import plot_actuators, plot_com_feet, plot_fluid_velocity, plot_uzmp_aux
from ..experiments.recover import run_recover, with_default_pushes
from ..experiments.video import VideoError, render_video
from ..experiments.walk import run_walk
from .demo_context import DemoContext

#: The paper's own numbers, for the tables (Sections 3.1-3.2, Figs 24-25).
PAPER_WALK_SPEED_MPS = 0.02
PAPER_RECOVERY_S = (4.0, 7.0)
PAPER_PEAKS_MPS = (-0.15, -0.2)
PAPER_UZMP_AUX_M = (-0.05, -0.1)


def walk_step(ctx: DemoContext) -> None:
    out = ctx.out_dir / "walk"
    out.mkdir(parents=True, exist_ok=True)
    res = run_walk(ctx.params, duration_s=54.0)
    log = res.run.log
    log.to_csv(out / "log.csv")
    m = res.to_json_dict()
    s = ctx.report.section("Experiment 1: walking 54 s (Section 3.1)")
    s.paragraphs.append(
        "The controller (MPC on the Uzmp reference of the footstep plan, inverse kinematics, inverse "
        "dynamics with the measured fluid velocity, contact-force QP, PI + dynamic compensation) walks the "
        "MuJoCo twin; it reads only the simulated sensors. Numbers below are measured on this run."
    )
    s.add_table(
        "Walking",
        ["quantity", "ours", "paper", "unit"],
        [
            ["fell", m["fell"], False, ""],
            ["duration", m["duration_s"], 54.0, "s"],
            ["distance", m["distance_m"], None, "m"],
            ["mean speed (whole run, standing included)", m["mean_speed_mps"], PAPER_WALK_SPEED_MPS, "m/s"],
            ["steps taken", m["steps_taken"], None, ""],
            ["largest stance-foot slip", m["max_foot_slip_m"], None, "m"],
            ["Uzmp inside the support", m["uzmp_inside_support_fraction"], None, "fraction"],
            ["Uzmp RMS error", m["uzmp_rms_error_m"], None, "m"],
            *[
                [f"RMS error {k}", v, None, "rad" if k[0] == "Q" else "m"]
                for k, v in m["joint_rms_error"].items()
            ],
            ["real-time factor", m["real_time_factor"], None, "x"],
        ],
    )
    for path, caption in (
        (plot_com_feet(log, out / "fig20.png", "Walking: CoM, Uzmp and feet (Fig 20)"), "Content of Fig 20."),
        (
            plot_actuators(log, out / "fig21.png", "Walking: actuator positions (Fig 21)"),
            "Content of Fig 21.",
        ),
        (plot_fluid_velocity(log, out / "fig22.png", "Walking: sensed fluid velocity (Fig 22)"), "Fig 22."),
    ):
        s.figures.append((ctx.report.rel(path), caption))
    ctx.summary["walk"] = m


def recover_step(ctx: DemoContext) -> None:
    out = ctx.out_dir / "recover"
    out.mkdir(parents=True, exist_ok=True)
    res = run_recover(ctx.params)
    log = res.run.log
    log.to_csv(out / "log.csv")
    m = res.to_json_dict()
    s = ctx.report.section("Experiment 2: recovery from two pushes of water (Section 3.2)")
    s.paragraphs.append(
        "Two pushes along -x shaped after Fig 24 (the paper gives the peaks and the times; the rise of "
        "0.3 s and the length of 1.5 s are ours). The reaction takes the extreme of the sensed fluid "
        "velocity over the first 0.5 s of each push, adds Eq 14's Uzmp_aux to the reference and steps back "
        "when the new reference leaves the feet. The sensed peaks read about 10 % high: the Fig 11 sensor's "
        "read-back in an accelerating flow (docs/simulation.md)."
    )
    rows = []
    for k, d in enumerate(m["disturbances"]):
        paper = k < 2
        rows.append(
            [
                k + 1,
                d["t_start_s"],
                d["peak_fluid_velocity_mps"],
                PAPER_PEAKS_MPS[k] if paper else None,
                d["uzmp_aux_ref_m"],
                PAPER_UZMP_AUX_M[k] if paper else None,
                d["step_back_m"],
                d["recovered_at_s"],
                PAPER_RECOVERY_S[k] if paper else None,
            ]
        )
    s.add_table(
        f"Disturbances (fell: {str(m['fell']).lower()})",
        [
            "push",
            "detected at (s)",
            "peak sensed v (m/s)",
            "paper",
            "Uzmp_aux ref (m)",
            "paper (Fig 25)",
            "step (m)",
            "recovered at (s)",
            "paper",
        ],
        rows,
    )
    s.paragraphs.append(
        "Eq 14 with Table 2's constants gives -0.148 m at -0.15 m/s, not Fig 25's -0.05 m: the equation is "
        "implemented, the difference is reported (docs/physics.md)."
    )
    for path, caption in (
        (plot_fluid_velocity(log, out / "fig24.png", "Pushes: sensed fluid velocity (Fig 24)"), "Fig 24."),
        (plot_uzmp_aux(log, ctx.params, "full", out / "fig25.png"), "Content of Fig 25."),
        (
            plot_com_feet(log, out / "fig26.png", "Reaction: CoM, Uzmp and feet (Fig 26)"),
            "Content of Fig 26.",
        ),
        (
            plot_actuators(log, out / "fig27.png", "Reaction: actuator positions (Fig 27)"),
            "Content of Fig 27.",
        ),
    ):
        s.figures.append((ctx.report.rel(path), caption))
    if ctx.video:
        try:
            video = render_video(with_default_pushes(ctx.params), log, out / "recover.mp4")
            s.videos.append((ctx.report.rel(video), "The recovery, rendered offscreen by MuJoCo."))
            m["video"] = str(video)
        except VideoError as err:
            s.paragraphs.append(f"No video: {err}")
            m["video"] = None
    ctx.summary["recover"] = m


def ablation_step(ctx: DemoContext) -> None:
    rows = run_ablation(ctx.params, walk_duration_s=20.0, recover_duration_s=12.0)
    s = ctx.report.section("Ablation: which model must the planner believe?")
    s.paragraphs.append(
        "The plant is always the full twin. The planner believes the Uzmp (full), Kojio et al.'s ZMP with "
        "quadratic damping only (damping-only: no added mass, no buoyancy) or the terrestrial ZMP; recovery "
        "also without the reaction step. Uzmp errors are the true Uzmp (Eq 8 of the measured trunk motion "
        "and current) against the reference. Whatever the simulation shows is reported."
    )
    s.add_table(
        "Ablation",
        [
            "experiment",
            "planner model",
            "reaction",
            "fell",
            "Uzmp RMS error (m)",
            "max Uzmp error (m)",
            "Uzmp in support",
            "max slip (m)",
            "recovered at (s)",
        ],
        [
            [
                r.experiment,
                r.planner_model,
                r.reaction,
                r.fell,
                r.uzmp_rms_error_m,
                r.max_uzmp_error_m,
                r.uzmp_inside_support_fraction,
                r.max_foot_slip_m,
                ", ".join("never" if x is None else f"{x:.2f}" for x in r.recovery_times_s) or "-",
            ]
            for r in rows
        ],
    )
    ctx.summary["ablation"] = [r.to_json_dict() for r in rows]


__all__ = ["ablation_step", "recover_step", "walk_step"]
