"""The demo's closed-loop sections: walking (Figs 19-22), recovery (Figs 23-27) and the ablation."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..experiments.ablation import run_ablation
from ..experiments.mcap_log import mcap_run_options, write_mcap
from ..experiments.plots import recover_figures, walk_figures
from ..experiments.recover import RecoverResult, run_recover, with_default_pushes
from ..experiments.video import VideoError, render_video
from ..experiments.walk import WalkResult, run_walk
from .demo_context import DemoContext
from .progress import simulated_time_bar

if TYPE_CHECKING:
    from pathlib import Path

    from ..experiments.runner import RunLog
    from ..report import Section

#: The paper's own numbers, for the tables (Sections 3.1-3.2, Figs 24-25).
PAPER_WALK_SPEED_MPS = 0.02
PAPER_RECOVERY_S = (4.0, 7.0)
PAPER_PEAKS_MPS = (-0.15, -0.2)
PAPER_UZMP_AUX_M = (-0.05, -0.1)
#: the walking video plays this many times faster than real time
WALK_VIDEO_SPEED = 6.0


def walk_step(ctx: DemoContext) -> None:
    """Experiment 1: the walk of 54 s, its log (CSV, MCAP), its report section and summary."""
    out = ctx.out_dir / "walk"
    out.mkdir(parents=True, exist_ok=True)
    res = _run_walk(ctx, out)
    log = res.run.log
    m = res.to_json_dict()
    s = ctx.report.section("Experiment 1: walking 54 s (Section 3.1)")
    _walk_table(s, m)
    _walk_outcome(s, m)
    _walk_figures(s, log)
    s.link(out / "log.csv", "the run's log, one row per 4 ms (columns in docs/logs.md)")
    s.link(out / "log.mcap", "the same log as MCAP, with the robot in 3D: open it in Foxglove")
    if ctx.video:
        m["video"] = _add_video(
            ctx,
            s,
            lambda: render_video(ctx.params, log, out / "walk.mp4", fps=20, speed=WALK_VIDEO_SPEED),
            f"The walk at {WALK_VIDEO_SPEED:g} times real time, rendered offscreen by MuJoCo from the "
            "log: a fixed side camera, the time, the current and the steps in the corner.",
        )
    _walk_summary(ctx, s, m)
    ctx.summary["walk"] = m


def _run_walk(ctx: DemoContext, out: Path) -> WalkResult:
    """The closed-loop walk of 54 s (kept in ``ctx.runs`` for later steps), its log written to
    ``out`` as CSV and MCAP."""
    with simulated_time_bar(54.0, "demo: walk") as progress:
        res = run_walk(ctx.params, duration_s=54.0, progress=progress)
    ctx.runs["walk"] = res
    log = res.run.log
    log.to_csv(out / "log.csv")
    meta = ctx.summary.get("provenance")
    write_mcap(log, out / "log.mcap", ctx.params, metadata=meta, **mcap_run_options(res.run))
    return res


def _add_video(ctx: DemoContext, s: Section, render: Callable[[], Path], caption: str) -> str | None:
    """The video ``render()`` makes, added to ``s``; its path relative to the report, or None (and a
    line saying why) when it could not be rendered."""
    try:
        video = render()
        s.video(video, caption)
        return ctx.report.rel(video)
    except VideoError as err:
        s.paragraph(f"No video: {err}")
        return None


def _walk_table(s: Section, m: dict[str, Any]) -> None:
    """What the walk shows and its table of measured numbers beside the paper's (``m``: the walk's
    JSON summary)."""
    s.paragraph(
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


def _walk_outcome(s: Section, m: dict[str, Any]) -> None:
    """The walk's outcome in words: fall, steps, distance (m), speed (m/s), Uzmp (%, mm), slip (mm)."""
    fell = m["fell"]
    s.outcome(
        (
            f"The twin fell ({m['fall_reason']}) after {m['duration_s']:.1f} s. "
            if fell
            else "The twin did not fall. "
        )
        + f"It took {m['steps_taken']} steps and covered {m['distance_m']:.2f} m in "
        f"{m['duration_s']:.0f} s, {m['mean_speed_mps']:.3f} m/s over the whole run with its standing "
        "phases (the paper: about 0.02 m/s). The measured Uzmp was inside the feet's support "
        f"{100 * m['uzmp_inside_support_fraction']:.0f} % of the time, "
        f"{1000 * m['uzmp_rms_error_m']:.0f} mm RMS from its reference; the stance feet slid at most "
        f"{1000 * m['max_foot_slip_m']:.1f} mm."
    )


def _walk_figures(s: Section, log: RunLog) -> None:
    """The walk's figures (the content of Figs 20-22) with their captions."""
    figs = walk_figures(log)
    captions = {
        "fig20_com_uzmp_feet": (
            "Top: the measured CoM, the MPC's CoM plan, the Uzmp reference, the measured Uzmp (Eq 8 of "
            "the trunk's motion) and the ankles along x, over the support region of the feet on the floor "
            "(grey). Bottom: ankle heights with their references (content of Fig 20).",
            "the CoM follows its plan closely; the measured Uzmp scatters around the dotted reference and "
            "mostly stays inside the grey band; each foot lifts about 5 cm and lands where planned.",
        ),
        "fig21_actuators": (
            "Reference and measured position of the four hydraulic actuators: hip angles Q1, Q2 and leg "
            "lengths L1, L2 (content of Fig 21).",
            "the measured curves lie on the references; the leg lengths shorten at each swing.",
        ),
        "fig22_fluid_velocity": (
            "The flow sensed by the Fig 11 sensor, relative to the trunk, along x and z, beside the true "
            "relative flow (content of Fig 22; the y channel is left out: the planar twin has no flow across "
            "its plane, so the sensor reads only noise there).",
            "in still water the sensed x velocity mirrors the robot's own motion (the trunk moving at "
            "about 0.02 m/s reads as water flowing back at that speed); along z the flow stays within a "
            "few mm/s, and the sensed trace follows the averaged truth.",
        ),
    }
    for name, fig in figs.items():
        caption, look = captions[name]
        s.figure(fig, f"walk/{name}", caption, look_for=look)


def _walk_summary(ctx: DemoContext, s: Section, m: dict[str, Any]) -> None:
    """The walk's rows of the report's summary: the fall, the mean speed (m/s), the Uzmp error (m)."""
    ctx.report.add_summary(
        "walk of 54 s: fell",
        m["fell"],
        False,
        "",
        f"{m['steps_taken']} steps, {m['distance_m']:.2f} m",
        section=s,
    )
    ctx.report.add_summary(
        "walk of 54 s: mean speed",
        m["mean_speed_mps"],
        PAPER_WALK_SPEED_MPS,
        "m/s",
        "standing included",
        section=s,
    )
    ctx.report.add_summary(
        "walk: Uzmp RMS error",
        m["uzmp_rms_error_m"],
        None,
        "m",
        "planner believing the full model",
        section=s,
    )


def recover_step(ctx: DemoContext) -> None:
    """Experiment 2: the recovery from the paper's two pushes, its log (CSV, MCAP), its report
    section and summary."""
    out = ctx.out_dir / "recover"
    out.mkdir(parents=True, exist_ok=True)
    res = _run_recover(ctx, out)
    log = res.run.log
    m = res.to_json_dict()
    s = ctx.report.section("Experiment 2: recovery from two pushes of water (Section 3.2)")
    _recover_table(s, m)
    _recover_outcome(ctx, s, m, log)
    true_params = with_default_pushes(ctx.params)
    _recover_figures(ctx, s, log, true_params.current.pulse_start)
    s.link(out / "log.csv", "the run's log, one row per 4 ms (columns in docs/logs.md)")
    s.link(out / "log.mcap", "the same log as MCAP, with the robot in 3D: open it in Foxglove")
    _recover_summary(ctx, s, m)
    if ctx.video:
        m["video"] = _add_video(
            ctx,
            s,
            lambda: render_video(true_params, log, out / "recover.mp4"),
            "The recovery, rendered offscreen by MuJoCo from the log: a fixed camera, the time, the flow "
            "velocity and the step in the corner.",
        )
    ctx.summary["recover"] = m


def _run_recover(ctx: DemoContext, out: Path) -> RecoverResult:
    """The closed-loop recovery from the paper's two pushes (kept in ``ctx.runs`` for later steps),
    its log written to ``out`` as CSV and MCAP."""
    with simulated_time_bar(12.0, "demo: recover") as progress:
        res = run_recover(ctx.params, progress=progress)
    ctx.runs["recover"] = res
    log = res.run.log
    log.to_csv(out / "log.csv")
    meta = ctx.summary.get("provenance")
    write_mcap(
        log, out / "log.mcap", with_default_pushes(ctx.params), metadata=meta, **mcap_run_options(res.run)
    )
    return res


def _recover_table(s: Section, m: dict[str, Any]) -> None:
    """What the recovery shows and its table of the disturbances beside the paper's (m/s, m, s)."""
    s.paragraph(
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
    s.paragraph(
        "Eq 14 with Table 2's constants gives -0.148 m at -0.15 m/s, not Fig 25's -0.05 m: the equation is "
        "implemented, the difference is reported (docs/physics.md)."
    )


def _recover_outcome(ctx: DemoContext, s: Section, m: dict[str, Any], log: RunLog) -> None:
    """The recovery's outcome in words: the fall, each push's step (m) and recovery (s), and why the
    Uzmp may leave the feet on the mount in use."""
    dist = m["disturbances"]
    steps = ", ".join(
        f"push {k + 1}: a step of {d['step_back_m']:+.2f} m, "
        + ("never recovered" if d["recovered_at_s"] is None else f"recovered at {d['recovered_at_s']:.1f} s")
        for k, d in enumerate(dist)
    )
    if ctx.params.robot.mount == "boom":
        why = (
            "During each push the measured Uzmp leaves the feet's support (it reaches "
            f"{_min_uzmp(log):.2f} m in Fig 26)"
            + ("" if m["fell"] else " without the robot falling")
            + ": on the boom mount of the paper's experiments the trunk's pitch is held by the boom, so a "
            "Uzmp outside the feet cannot tip the robot over; it only loads the heels or the toes and lets "
            "the feet slide. The step back moves the support under the shifted Uzmp, which is what keeps "
            "the feet from sliding."
        )
    else:
        why = (
            f"The measured Uzmp reaches {_min_uzmp(log):.2f} m (Fig 26). On the free mount nothing holds "
            "the pitch: a centre of pressure the soles cannot carry tips the robot (the section 'Boom vs "
            "free: can the twin fall?' compares the mounts)."
        )
    s.outcome(
        ("The twin fell (" + str(m["fall_reason"]) + "). " if m["fell"] else "The twin did not fall. ")
        + (f"{steps}. " if steps else "No push was detected. ")
        + why
    )


def _recover_figures(ctx: DemoContext, s: Section, log: RunLog, push_starts: Any) -> None:
    """The recovery's figures (the content of Figs 24-27) with their captions; ``push_starts``: the
    pushes' start times (s)."""
    figs = recover_figures(log, ctx.params, "full", push_starts)
    captions = {
        "fig24_fluid_velocity": (
            "The two pushes of water as the Fig 11 sensor reads them, relative to the trunk, beside the true "
            "relative flow and the current itself (content of Fig 24).",
            "two dips along x, to about -0.15 and -0.2 m/s; the sensed peaks read about 10 % high.",
        ),
        "fig25_uzmp_aux": (
            "The auxiliary Uzmp of Eq 14 evaluated on the sensed flow, the offset the reaction adds to "
            "the Uzmp reference (the extreme over the first 0.5 s of each push), and the paper's values of "
            "Fig 25 (red dashes, -0.05 m and -0.1 m) drawn from each push's start.",
            "the held offset is about three times the paper's -0.05 m for the first push: Eq 14 with the "
            "paper's Table 2 gives that, Fig 25 does not.",
        ),
        "fig26_com_reaction": (
            "The CoM, its plan, the Uzmp reference, the measured Uzmp and the ankles along x over the "
            "support region of the feet on the floor (grey); bottom, ankle heights (content of Fig 26).",
            "at each push the reference jumps back, one foot steps back and the grey band widens under it; "
            "the measured Uzmp leaves the band during the push"
            + (" while the robot stays up (boom mount)." if ctx.params.robot.mount == "boom" else "."),
        ),
        "fig27_actuators": (
            "Reference and measured position of the four actuators during the reaction (content of Fig 27).",
            "a swing of one leg (shorter L, then a new hip angle) at each step back.",
        ),
    }
    for name, fig in figs.items():
        caption, look = captions[name]
        s.figure(fig, f"recover/{name}", caption, look_for=look)


def _recover_summary(ctx: DemoContext, s: Section, m: dict[str, Any]) -> None:
    """The recovery's rows of the report's summary: per paper push the Uzmp_aux reference (m), the
    step back (m) and the recovery time (s), then the fall."""
    for k, d in enumerate(m["disturbances"][:2]):
        ctx.report.add_summary(
            f"push {k + 1} ({PAPER_PEAKS_MPS[k]:g} m/s): Uzmp_aux reference",
            d["uzmp_aux_ref_m"],
            PAPER_UZMP_AUX_M[k],
            "m",
            "Eq 14 (docs/physics.md)",
            section=s,
        )
        ctx.report.add_summary(
            f"push {k + 1}: step back", d["step_back_m"], None, "m", "the paper steps back", section=s
        )
        ctx.report.add_summary(
            f"push {k + 1}: recovered at",
            d["recovered_at_s"],
            PAPER_RECOVERY_S[k],
            "s",
            "run clock",
            section=s,
        )
    ctx.report.add_summary("recovery: fell", m["fell"], False, "", "", section=s)


def _min_uzmp(log: RunLog) -> float:
    u = log["uzmp_true"]
    u = u[np.isfinite(u)]
    return float(u.min()) if u.size else float("nan")


def ablation_step(ctx: DemoContext) -> None:
    with simulated_time_bar(3 * 20.0 + 5 * 12.0, "demo: ablation") as progress:
        rows = run_ablation(ctx.params, walk_duration_s=20.0, recover_duration_s=12.0, progress=progress)
    s = ctx.report.section("Ablation: which model must the planner believe?")
    s.paragraph(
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
            "Uzmp RMS error (mm)",
            "max Uzmp error (mm)",
            "Uzmp in support (%)",
            "max slip (mm)",
            "recovered at (s)",
        ],
        [
            [
                r.experiment,
                r.planner_model,
                r.reaction,
                r.fell,
                1000 * r.uzmp_rms_error_m,
                1000 * r.max_uzmp_error_m,
                100 * r.uzmp_inside_support_fraction,
                1000 * r.max_foot_slip_m,
                ", ".join("never" if x is None else f"{x:.2f}" for x in r.recovery_times_s) or "—",
            ]
            for r in rows
        ],
    )
    walks = {r.planner_model: r for r in rows if r.experiment == "walk"}
    if walks:
        rms = " / ".join(f"{1000 * walks[k].uzmp_rms_error_m:.0f}" for k in walks)
        s.outcome(
            f"Walking Uzmp RMS error with the planner believing {' / '.join(walks)}: {rms} mm. "
            + "Falls: "
            + (", ".join(f"{r.experiment} with {r.planner_model}" for r in rows if r.fell) or "none")
            + "."
        )
        ctx.report.add_summary(
            f"walking Uzmp RMS error, planner believing {' / '.join(walks)}",
            rms,
            None,
            "mm",
            "20 s walks",
            section=s,
        )
    ctx.summary["ablation"] = [r.to_json_dict() for r in rows]


__all__ = ["ablation_step", "recover_step", "walk_step"]
