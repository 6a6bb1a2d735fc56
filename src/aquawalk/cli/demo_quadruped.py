"""The demo's "quadruped" section (beyond the paper): the built-in quadruped walks in 3-D.

The runs of :data:`RUNS` (a crawl in still water, a trot turning, a crawl in a cross-current from
90 deg), each :data:`RUN_S` of ``walk --robot quadruped`` at the demo's parameters with
``[robot] model = "quadruped"``: their outcomes against the targets (no fall, heading error under
:data:`HEADING_TARGET_RAD`, lateral drift under :data:`DRIFT_TARGET_M`), the top views, the logs.
The controller and the columns: docs/quadruped.md.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from ..files import write_columns_csv
from ..params import Params
from ..quadruped.plots import recover_figure, top_view_figure
from ..quadruped.recover import run_quadruped_recover
from ..quadruped.walk import COLUMNS, QuadrupedRun, run_quadruped_walk
from ..report.html import Section
from . import signals
from .demo_context import DemoContext
from .progress import simulated_time_bar

#: each run's simulated time, s (the issue's target runs are 60 s)
RUN_S = 60.0
#: the cross-current: speed (m/s) toward +y, 90 deg from the heading
CROSS_CURRENT_MPS = 0.15
#: the runs: (key, what, gait overrides, current velocity (x, y, z) in m/s)
RUNS: tuple[tuple[str, str, dict[str, Any], tuple[float, float, float]], ...] = (
    ("crawl", "crawl, straight, still water", {"gait": "crawl"}, (0.0, 0.0, 0.0)),
    (
        "trot_turn",
        "trot, turning at 0.1 rad/s, still water",
        {"gait": "trot", "yaw_rate": 0.1},
        (0.0, 0.0, 0.0),
    ),
    (
        "crawl_cross",
        f"crawl, straight, cross-current {CROSS_CURRENT_MPS:g} m/s from 90 deg",
        {"gait": "crawl"},
        (0.0, CROSS_CURRENT_MPS, 0.0),
    ),
)
HEADING_TARGET_RAD = 0.1
DRIFT_TARGET_M = 0.1
#: the demo's operating envelope (a coarser slice of examples/sweep_quadruped_envelope.toml):
#: the crawl at 0.1 m/s for ENVELOPE_RUN_S in a steady current of each speed toward each heading
ENVELOPE_HEADINGS_DEG: tuple[float, ...] = tuple(float(h) for h in range(0, 360, 30))
ENVELOPE_SPEEDS_MPS: tuple[float, ...] = (0.2, 0.3, 0.4, 0.5)
ENVELOPE_RUN_S = 10.0
#: the standing recovery: simulated time (s) and the heading its pushes flow toward (deg, the
#: paper's two pushes turned to come from the robot's right, its narrower side)
RECOVER_S = 12.0
PUSH_HEADING_DEG = 90.0

#: the summary keys each run reports in the demo's summary.json (the run's own summary has more)
KEYS = (
    "gait",
    "yaw_rate_command_radps",
    "current_mps",
    "simulated_s",
    "fell",
    "fall_time_s",
    "fall_reason",
    "distance_m",
    "mean_speed_mps",
    "heading_error_rad",
    "lateral_drift_m",
    "max_abs_roll_rad",
    "com_plan_max_error_m",
    "uzmp_inside_support_fraction",
    "wall_time_s",
)


def _params(params: Params, gait: dict[str, Any], current: tuple[float, float, float]) -> Params:
    return params.with_overrides(
        robot={"model": "quadruped"}, quadruped={"gait": gait}, current={"velocity": list(current)}
    )


def _fate(s: dict[str, Any]) -> str:
    if s["fell"]:
        return f"fell at {s['fall_time_s']:.2f} s ({s['fall_reason']})"
    if s.get("interrupted"):
        return f"interrupted at {s['simulated_s']:.1f} s"
    return f"walked {s['simulated_s']:.0f} s"


def _run_outputs(s: Section, folder: Path, key: str, what: str, run: QuadrupedRun) -> list[Any]:
    """One run's log and top view into section ``s``; its row of the section's table."""
    m = run.summary
    log = run.log
    path = write_columns_csv(folder / f"{key}_log.csv", COLUMNS, [log[c] for c in COLUMNS])
    s.link(path, f"the {what} run's log (columns in docs/quadruped.md)")
    s.figure(
        top_view_figure(log, run.plan),
        f"quadruped/{key}_top_view",
        f"Top view of the {what} run: support polygons of the feet in contact (every 1 s), "
        "planned footholds, the CoM and its plan, the Uzmp reference and the Uzmp of Eq 8 from "
        "the true motion, the current as arrows.",
        "the CoM on its plan; in the cross-current the CoM held upstream (toward -y) of the feet's middle",
    )
    return [
        what,
        _fate(m),
        m["distance_m"],
        m["mean_speed_mps"],
        m["heading_error_rad"],
        m["lateral_drift_m"],
        m["max_abs_roll_rad"],
        m["com_plan_max_error_m"],
        m["uzmp_inside_support_fraction"],
    ]


def quadruped_step(ctx: DemoContext) -> None:
    """The "quadruped" section: the runs of :data:`RUNS`, their table, top views, logs, outcome."""
    runs: dict[str, tuple[str, QuadrupedRun]] = {}
    folder = ctx.out_dir / "quadruped"
    folder.mkdir(parents=True, exist_ok=True)
    for key, what, gait, current in RUNS:
        params = _params(ctx.params, gait, current)
        with simulated_time_bar(RUN_S, f"demo: quadruped {key}") as progress:
            runs[key] = (what, run_quadruped_walk(params, RUN_S, progress=progress))
        if signals.received() is not None:
            break
    s = ctx.report.section("Beyond the paper: a quadruped walking in 3-D")
    s.paragraph(
        "The built-in quadruped twin (docs/quadruped.md: a trunk with floats, 42.2 N net weight, "
        "three motors a leg) walks free on the floor, nothing holding it up: the paper's MPC of the "
        "Uzmp runs in x and in y on the whole robot's underwater pendulum, the feet's forces are "
        "shared by a QP with friction cones, and a current from the side is met by planning the CoM "
        "upstream by Uzmp_aux (Eq 14 in x and y). Each run is "
        f"{RUN_S:.0f} s at 0.1 m/s after 1 s standing (`aquawalk walk --robot quadruped`); it may "
        "fall (trunk tilted past 0.6 rad, the hull on the floor)."
    )
    rows = [_run_outputs(s, folder, key, what, run) for key, (what, run) in runs.items()]
    s.add_table(
        "The quadruped's runs (heading error: the largest after the first step; lateral drift: the "
        "trunk's mean offset across the path over the last gait cycle, the planned lean into a "
        "current included; Uzmp in support: the share of the time the Uzmp of the true motion lies "
        "in the feet's polygon, a line for the trot's two feet)",
        [
            "run",
            "outcome",
            "distance (m)",
            "mean speed (m/s)",
            "heading error (rad)",
            "lateral drift (m)",
            "max |roll| (rad)",
            "CoM from plan, max (m)",
            "Uzmp in support",
        ],
        rows,
    )
    met = [
        key
        for key, (_, run) in runs.items()
        if not run.summary["fell"]
        and run.summary["heading_error_rad"] < HEADING_TARGET_RAD
        and run.summary["lateral_drift_m"] < DRIFT_TARGET_M
        and not run.summary["interrupted"]
    ]
    s.outcome(
        f"{len(met)} of {len(RUNS)} runs walked {RUN_S:.0f} s without a fall, with heading error under "
        f"{HEADING_TARGET_RAD} rad and lateral drift under {DRIFT_TARGET_M} m"
        + (f" (not: {', '.join(k for k in runs if k not in met)})" if len(met) < len(runs) else "")
        + ". Not built yet: a compiled controller (the loop runs at about 0.03 of a bare mj_step)."
    )
    ctx.summary["quadruped"] = {
        "run_s": RUN_S,
        "runs": {key: {k: run.summary.get(k) for k in KEYS} for key, (_, run) in runs.items()},
    }
    if signals.received() is None:
        ctx.summary["quadruped"]["envelope"] = _envelope_part(ctx, s, folder)
    if signals.received() is None:
        ctx.summary["quadruped"]["recover"] = _recover_part(ctx, s, folder)
    for what, run in runs.values():
        m = run.summary
        ctx.report.add_summary(
            f"quadruped {what}: fell",
            _fate(m),
            None,
            "",
            f"heading error {m['heading_error_rad']:.3f} rad, lateral drift {m['lateral_drift_m']:.3f} m, "
            f"{m['mean_speed_mps']:.3f} m/s (free on the floor: it can fall)",
            section=s,
            verdict="beyond the paper",
            doc="docs/quadruped.md",
            doc_section="The run's outputs",
        )


def _recover_part(ctx: DemoContext, s: Section, folder: Path) -> dict[str, Any]:
    """The standing recovery from the paper's two pushes turned to :data:`PUSH_HEADING_DEG`
    (``recover --robot quadruped --push-heading-deg``): its log, figure, table, outcome."""
    params = ctx.params.with_overrides(robot={"model": "quadruped"})
    with simulated_time_bar(RECOVER_S, "demo: quadruped recover") as progress:
        run, summary = run_quadruped_recover(
            params, RECOVER_S, push_heading_deg=PUSH_HEADING_DEG, progress=progress
        )
    path = write_columns_csv(folder / "recover_log.csv", COLUMNS, [run.log[c] for c in COLUMNS])
    s.paragraph(
        "Standing in pushes (`aquawalk recover --robot quadruped --push-heading-deg "
        f"{PUSH_HEADING_DEG:g}`): the paper's two pushes (0.15 and 0.2 m/s peaks, 1.5 s each) turned to "
        "flow across the robot, from its right toward +y. It stands on its four feet the whole run; "
        "its answer is the walking controller's re-planning from the sensed flow (Eq 14 in x and y)."
    )
    s.link(path, "the recovery's log (the walk's columns)")
    s.figure(
        recover_figure(run.log, summary["disturbances"]),
        "quadruped/recover",
        "The quadruped standing in two pushes from its right: the flow at the trunk, the CoM from "
        "where it stood, the Uzmp of the true motion from its reference, in x and y; the pushes "
        "shaded, each recovery marked.",
        "the CoM leans upstream (-y) as each push builds and comes back after it; the Uzmp's error "
        "returns to zero",
    )
    rows = [
        [
            f"{d['t_start_s']:.1f}",
            d["peak_speed_mps"],
            d["fraction_of_steady_ceiling"],
            d["max_com_excursion_m"],
            d["max_tilt_rad"],
            "not recovered" if d["recovery_s"] is None else d["recovery_s"],
        ]
        for d in summary["disturbances"]
    ]
    if ctx.video:
        from ..quadruped.video import render_quadruped_video
        from .demo_experiments import add_video

        fall = (str(summary["fall_reason"]), float(summary["fall_time_s"])) if summary["fell"] else None
        summary["video"] = add_video(
            ctx,
            s,
            lambda: render_quadruped_video(run, folder / "recover.mp4", fall=fall),
            "The quadruped standing in the two pushes from its right, seen from its front left "
            "(the camera follows the trunk; the arrow: the current's direction in the frame).",
        )
    s.add_table(
        "The pushes (steady ceiling: the standing robot's slip and tip limit in a steady current from "
        "the same side, analyze --robot quadruped --push-ceiling; recovery: from the push's end until "
        "the CoM is at rest and the Uzmp on its reference for 0.5 s)",
        [
            "push at (s)",
            "peak (m/s)",
            "of the steady ceiling",
            "CoM moved, max (m)",
            "tilt, max (rad)",
            "recovery (s)",
        ],
        rows,
    )
    fate = (
        f"fell at {summary['fall_time_s']:.2f} s ({summary['fall_reason']})" if summary["fell"] else "stood"
    )
    n_ok = sum(d["recovered_at_s"] is not None for d in summary["disturbances"])
    s.outcome(
        f"Pushed from its right, the quadruped {fate}; it recovered from {n_ok} of "
        f"{len(summary['disturbances'])} pushes."
    )
    ctx.report.add_summary(
        "quadruped standing, two pushes from its right: recovered",
        f"{n_ok} of {len(summary['disturbances'])}",
        None,
        "",
        f"{fate} (free on the floor: it can fall)",
        section=s,
        verdict="beyond the paper",
        doc="docs/quadruped.md",
        doc_section="Pushes",
    )
    return summary


def _envelope_part(ctx: DemoContext, s: Section, folder: Path) -> list[dict[str, Any]]:
    """The operating envelope on the demo's grid (scenario ``quadruped-current``, a sweep on two
    workers): its polar figure, its table against the standing ceilings, its outcome."""
    from ..api import sweep

    grid = {
        "scenario": "quadruped-current",
        "peak_velocity_mps": list(ENVELOPE_SPEEDS_MPS),
        "current_heading_deg": list(ENVELOPE_HEADINGS_DEG),
        "walk_speed_mps": [0.1],
        "duration_s": [1.0],
        "duration_after_s": ENVELOPE_RUN_S,
        "seeds": 1,
    }
    out = folder / "envelope"
    if out.exists():  # the demo's own sweep of an earlier run: run afresh
        shutil.rmtree(out)
    done = sweep(grid, out=out, params=ctx.params, workers=2)
    entries: list[dict[str, Any]] = done.summary.get("envelope", [])
    s.paragraph(
        "Its operating envelope (`aquawalk sweep`, scenario `quadruped-current`): the crawl at 0.1 m/s "
        f"for {ENVELOPE_RUN_S:g} s in a steady current of "
        f"{', '.join(f'{v:g}' for v in ENVELOPE_SPEEDS_MPS)} m/s toward each of "
        f"{len(ENVELOPE_HEADINGS_DEG)} headings, one seed; the full one (20 s, 0.1 to 0.6 m/s, three seeds) "
        "is examples/sweep_quadruped_envelope.toml, measured in docs/quadruped.md."
    )
    s.figure(
        done.figures()["envelope"],
        "quadruped/envelope",
        "The strongest steady current the walking crawl survived against the heading it flows "
        "toward (every weaker speed of the grid survived too), the weakest that felled it, and the "
        "standing robot's ceilings (analyze --robot quadruped --push-ceiling).",
        "the survived line inside both ceilings; the robot is mirror-symmetric about x, its crawl's "
        "leg order is not",
    )
    rows = [
        [
            f"{e['current_heading_deg']:g}",
            "none" if e["strongest_survived_mps"] is None else e["strongest_survived_mps"],
            "none" if e["weakest_fallen_mps"] is None else e["weakest_fallen_mps"],
            min(e["ceiling_slip_mps"], e["ceiling_tip_mps"]),
            "" if e["fraction_of_ceiling"] is None else e["fraction_of_ceiling"],
        ]
        for e in entries
    ]
    s.add_table(
        "The envelope per heading (m/s; the ceiling: the lower of slip and tip standing on four feet)",
        ["heading (deg)", "strongest survived", "weakest fallen", "standing ceiling", "of the ceiling"],
        rows,
    )
    held = [e["strongest_survived_mps"] for e in entries if e["strongest_survived_mps"] is not None]
    fractions = [e["fraction_of_ceiling"] for e in entries if e["fraction_of_ceiling"] is not None]
    s.outcome(
        f"Walking, it survived {min(held):g} to {max(held):g} m/s across the headings, "
        f"{min(fractions):.2f} to {max(fractions):.2f} of the standing ceiling"
        if held and fractions
        else "Walking, it survived no current of the grid from some heading."
    )
    return entries
