"""The demo's closed-loop sections: walking (Figs 19-22), recovery (Figs 23-27) and the ablation."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..experiments.ablation import run_ablation
from ..experiments.mcap_log import mcap_run_options, write_mcap
from ..experiments.metrics import uzmp_inside_support_fraction
from ..experiments.mounts import on_soles_fraction
from ..experiments.plots import recover_figures, walk_figures
from ..experiments.recover import RecoverResult, run_recover, with_default_pushes
from ..experiments.video import VideoError, render_video
from ..experiments.walk import WalkResult, run_walk
from ..report import numeric_verdict
from .demo_context import DemoContext
from .progress import simulated_time_bar

if TYPE_CHECKING:
    from pathlib import Path

    from ..experiments.runner import RunLog
    from ..params import Params
    from ..report import Section

#: The paper's own numbers, for the tables (Sections 3.1-3.2, Figs 24-25).
PAPER_WALK_SPEED_MPS = 0.02
PAPER_RECOVERY_S = (4.0, 7.0)
PAPER_PEAKS_MPS = (-0.15, -0.2)
PAPER_UZMP_AUX_M = (-0.05, -0.1)
#: a measured number reproduces the paper's when within this fraction of it (and differs beyond)
REPRODUCED_WITHIN = 0.1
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
    _walk_figures(s, log, ctx.params, m)
    s.link(out / "log.csv", "the run's log, one row per 4 ms (columns in docs/logs.md)")
    s.link(out / "log.mcap", "the same log as MCAP, with the robot in 3D: open it in Foxglove")
    if ctx.video:
        m["video"] = add_video(
            ctx,
            s,
            lambda: render_video(
                ctx.params, log, out / "walk.mp4", fps=20, speed=WALK_VIDEO_SPEED, fall=_fall_of(res.run)
            ),
            f"The walk at {WALK_VIDEO_SPEED:g} times real time, rendered offscreen by MuJoCo from the "
            "log: a fixed camera turned off the side so that the boom (grey rod) shows, the water as blue "
            "particles carried by the current, the mount, the time, the current (with an arrow) and the "
            "steps in the corner; a fall is labelled with its reason and time.",
        )
    _walk_summary(ctx, s, m)
    ctx.summary["walk"] = m


def _fall_of(run: Any) -> tuple[str, float] | None:
    """A run's fall as a video labels it, ``(fall_reason, time in s)``; None when it did not fall."""
    return (str(run.fall_reason), float(run.duration_s)) if run.fell else None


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


def add_video(ctx: DemoContext, s: Section, render: Callable[[], Path], caption: str) -> str | None:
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
            ["fell", _fell_cell(m), False, ""],
            ["duration", m["duration_s"], 54.0, "s"],
            ["distance", m["distance_m"], None, "m"],
            [
                "stepping speed (steady steps)",
                m.get("steady_stepping_speed_mps"),
                PAPER_WALK_SPEED_MPS,
                "m/s",
            ],
            ["mean speed (whole run, standing included)", m["mean_speed_mps"], None, "m/s"],
            ["steps taken", m["steps_taken"], None, ""],
            ["largest stance-foot slip", m["max_foot_slip_m"], None, "m"],
            ["Uzmp inside the support", 100 * m["uzmp_inside_support_fraction"], None, "%"],
            ["measured CoP inside the soles", 100 * m["cop_inside_support_fraction"], None, "%"],
            *(
                [["largest boom moment", m["boom_pitch_moment_max_nm"], None, "N m"]]
                if m.get("boom_pitch_moment_max_nm") is not None
                else []
            ),
            ["Uzmp RMS error", m["uzmp_rms_error_m"], None, "m"],
            *[
                [f"RMS error {k}", v, None, "rad" if k[0] == "Q" else "m"]
                for k, v in m["joint_rms_error"].items()
            ],
            ["real-time factor", m["real_time_factor"], None, "x"],
        ],
    )


def _boom_moment(m: dict[str, Any]) -> float | None:
    """The largest pitch moment the boom supplied in a run (``m``: its JSON summary), N m; None
    off the boom mount."""
    v = m.get("boom_pitch_moment_max_nm")
    return None if v is None or v != v else float(v)


def _fall_row(ctx: Any, s: Any, m: dict[str, Any], run: str, survived: str, *, uzmp: bool) -> None:
    """The summary row of a run's fall (``m``: its JSON summary): on the boom mount, unless it fell,
    held by the boom with the largest moment it supplied and the shares inside the soles (the
    Uzmp's too with ``uzmp``); elsewhere the fall against the paper's none (``survived``: the why
    of a run that did not fall)."""
    boom = _boom_moment(m)
    if boom is not None and not m["fell"]:
        inside = "measured CoP inside the soles"
        if uzmp:
            inside = f"Uzmp inside the support {100 * m['uzmp_inside_support_fraction']:.0f} %, " + inside
        ctx.report.add_summary(
            f"{run} (boom mount): fell",
            f"no: held by the boom (up to {boom:.3g} N m)",
            "no",
            "",
            f"the boom supplied up to {boom:.3g} N m; {inside} "
            f"{100 * m['cop_inside_support_fraction']:.0f} % of the time: balance is judged on the free "
            "mount",
            section=s,
            verdict="held by the boom",
            doc="docs/control.md",
            doc_section="The paper's claims on the free mount (measured)",
        )
        return
    ctx.report.add_summary(
        f"{run} ({ctx.params.robot.mount} mount): fell",
        m["fell"],
        False,
        "",
        f"{m['fall_reason']} at {m['duration_s']:.3g} s" if m["fell"] else survived,
        section=s,
        verdict="differs" if m["fell"] else "reproduced",
        doc="docs/control.md",
        doc_section="What failing means (experiments/runner.py)",
    )


def _fell_cell(m: dict[str, Any]) -> Any:
    """The run's fall as the walk's table shows it: on the boom mount not a fall avoided by
    balance but the boom's holding, with its largest moment."""
    boom = _boom_moment(m)
    if boom is None or m["fell"]:
        return m["fell"]
    return f"no: held by the boom (up to {boom:.3g} N m)"


def _walk_outcome(s: Section, m: dict[str, Any]) -> None:
    """The walk's outcome in words: fall (or the boom's holding), steps, distance (m), speed (m/s),
    Uzmp and CoP (%), Uzmp error and slip (m)."""
    fell = m["fell"]
    boom = _boom_moment(m)
    if fell:
        head = f"The twin fell ({m['fall_reason']}) after {m['duration_s']:.3g} s. "
    elif boom is not None:
        head = (
            f"The twin did not fall, but on the boom mount the boom held its pitch, supplying up to "
            f"{boom:.3g} N m: the Uzmp was inside the support "
            f"{100 * m['uzmp_inside_support_fraction']:.0f} % "
            f"and the measured CoP inside the soles {100 * m['cop_inside_support_fraction']:.0f} % of the "
            "time, so this walk does not show balance (the free mount does: section 'Boom vs free'). "
        )
    else:
        head = "The twin did not fall. "
    steady = m.get("steady_stepping_speed_mps")
    speed = (
        f"stepping at {steady:.3g} m/s (the paper: 0.02 m/s; {m['mean_speed_mps']:.3g} m/s over the whole "
        "run with its standing phases)"
        if steady is not None
        else f"{m['mean_speed_mps']:.3g} m/s over the whole run with its standing phases"
    )
    s.outcome(
        head + f"It took {m['steps_taken']} steps and covered {m['distance_m']:.3g} m in "
        f"{m['duration_s']:.3g} s, {speed}. The measured Uzmp was "
        f"{m['uzmp_rms_error_m']:.3g} m RMS from its reference; the stance feet slid at most "
        f"{m['max_foot_slip_m']:.3g} m."
    )


def soles_caption(log: RunLog, params: Params) -> str:
    """How often the measured Uzmp and CoP lie on a loaded sole (the bands of Figs 20 and 26), and
    the summary's share over the span of the loaded heel and toe points, in words (%)."""
    uzmp = on_soles_fraction(log, params, "uzmp_true")
    cop = on_soles_fraction(log, params, "cop_x")
    return (
        f"The measured Uzmp lies on a loaded sole {100 * uzmp:.0f} % of the time, the measured CoP "
        f"{100 * cop:.0f} %; over the span of the loaded heel and toe points (between the feet too in "
        f"double support: the tables' 'Uzmp inside the support') the Uzmp is inside "
        f"{100 * uzmp_inside_support_fraction(log):.0f} % of the time."
    )


def _walk_figures(s: Section, log: RunLog, params: Params, m: dict[str, Any]) -> None:
    """The walk's figures (the content of Figs 20-22) with their captions (``m``: the walk's
    summary; the captions' numbers come from the log)."""
    figs = walk_figures(log, params)
    boom = _boom_moment(m)
    held = f" On the boom mount the boom carries the rest of the moment (up to {boom:.3g} N m)."
    if boom is None:
        held = ""
    captions = {
        "fig20_com_uzmp_feet": (
            "Top: the measured CoM, the MPC's CoM plan, the Uzmp reference, the measured Uzmp (Eq 8 of "
            "the trunk's motion) and the ankles along x, over each sole in contact, heel to toe (a band "
            "per foot: blue foot 1, orange foot 2). Bottom: ankle heights with their references (content "
            "of Fig 20). " + soles_caption(log, params) + held,
            "the CoM follows its plan closely; the measured Uzmp scatters around the dotted reference and "
            "leaves the soles' bands often; each foot lifts about 5 cm and lands where planned.",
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
    """The walk's rows of the report's summary: the fall (on the boom: the boom's holding), the
    stepping speed (m/s), the Uzmp error (m)."""
    _fall_row(ctx, s, m, "walk of 54 s", f"{m['steps_taken']} steps", uzmp=True)
    steady = m.get("steady_stepping_speed_mps")
    verdict, why = numeric_verdict(steady, PAPER_WALK_SPEED_MPS, REPRODUCED_WITHIN, "m/s")
    ctx.report.add_summary(
        "walk: stepping speed (steady steps)",
        steady,
        PAPER_WALK_SPEED_MPS,
        "m/s",
        why,
        section=s,
        verdict=verdict,
        doc="docs/control.md",
        doc_section="Results with the defaults",
    )
    ctx.report.add_summary(
        "walk: Uzmp RMS error",
        m["uzmp_rms_error_m"],
        None,
        "m",
        "the paper gives no number; the planner believes the full model",
        section=s,
        verdict="beyond the paper",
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
    _recover_figures(ctx, s, log, true_params.current.pulse_start, m)
    s.link(out / "log.csv", "the run's log, one row per 4 ms (columns in docs/logs.md)")
    s.link(out / "log.mcap", "the same log as MCAP, with the robot in 3D: open it in Foxglove")
    _recover_summary(ctx, s, m)
    if ctx.video:
        m["video"] = add_video(
            ctx,
            s,
            lambda: render_video(true_params, log, out / "recover.mp4", fall=_fall_of(res.run)),
            "The recovery, rendered offscreen by MuJoCo from the log: a fixed camera turned off the side "
            "so that the boom (grey rod) shows, the water as blue particles carried by the current, a blue "
            "PUSH banner while a push lasts, the mount, the time, the flow velocity (with an arrow) and "
            "the steps in the corner; a fall is labelled with its reason and time.",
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
        "Disturbances ("
        + (
            f"fell: no, held by the boom up to {_boom_moment(m):.3g} N m"
            if _boom_moment(m) is not None and not m["fell"]
            else f"fell: {'yes' if m['fell'] else 'no'}"
        )
        + ")",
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
            + ": on the boom mount of the paper's experiments the trunk's pitch is held by the boom (up to "
            f"{_boom_moment(m) or 0.0:.3g} N m here), so a "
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


def _recover_figures(ctx: DemoContext, s: Section, log: RunLog, push_starts: Any, m: dict[str, Any]) -> None:
    """The recovery's figures (the content of Figs 24-27) with their captions; ``push_starts``: the
    pushes' start times (s); ``m``: the recovery's summary."""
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
            "The CoM, its plan, the Uzmp reference, the measured Uzmp and the ankles along x over each "
            "sole in contact, heel to toe (a band per foot); bottom, ankle heights (content of Fig 26). "
            + soles_caption(log, ctx.params),
            "at each push the reference jumps back, one foot steps back and its sole's band moves under "
            "it; "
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
    step back (m) and the recovery time (s), then the fall (on the boom: the boom's holding)."""
    for k, d in enumerate(m["disturbances"][:2]):
        verdict, why = numeric_verdict(d["uzmp_aux_ref_m"], PAPER_UZMP_AUX_M[k], REPRODUCED_WITHIN, "m")
        ctx.report.add_summary(
            f"push {k + 1} ({PAPER_PEAKS_MPS[k]:g} m/s): Uzmp_aux reference",
            d["uzmp_aux_ref_m"],
            PAPER_UZMP_AUX_M[k],
            "m",
            f"{why}: Eq 14 with Table 2's constants, not Fig 25",
            section=s,
            verdict=verdict,
            doc="docs/physics.md",
            doc_section="Numbers that differ from the paper's",
        )
        step = d["step_back_m"]
        stepped = step is not None and step < 0.0
        ctx.report.add_summary(
            f"push {k + 1}: step back",
            step,
            None,
            "m",
            "a step back, as in the paper (it gives no length)" if stepped else "no step; the paper steps",
            section=s,
            verdict="reproduced" if stepped else "differs",
            doc="docs/planner.md",
            doc_section="Reaction step ([reaction])",
        )
        verdict, why = numeric_verdict(d["recovered_at_s"], PAPER_RECOVERY_S[k], REPRODUCED_WITHIN, "s")
        ctx.report.add_summary(
            f"push {k + 1}: recovered at",
            d["recovered_at_s"],
            PAPER_RECOVERY_S[k],
            "s",
            f"{why}, run clock",
            section=s,
            verdict=verdict,
            doc="docs/planner.md",
            doc_section="Reaction step ([reaction])",
        )
    _fall_row(ctx, s, m, "recovery", "both pushes survived", uzmp=False)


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
            " / ".join(f"{walks[k].uzmp_rms_error_m:.3g}" for k in walks),
            None,
            "m",
            "20 s walks; the paper compares no planner models",
            section=s,
            verdict="beyond the paper",
        )
    ctx.summary["ablation"] = [r.to_json_dict() for r in rows]


__all__ = ["ablation_step", "recover_step", "walk_step"]
