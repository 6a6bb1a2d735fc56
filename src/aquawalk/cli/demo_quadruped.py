"""The demo's "quadruped" section (beyond the paper): the built-in quadruped walks in 3-D.

The runs of :data:`RUNS` (a crawl in still water, a trot turning, a crawl in a cross-current from
90 deg), each :data:`RUN_S` of ``walk --robot quadruped`` at the demo's parameters with
``[robot] model = "quadruped"``: their outcomes against the targets (no fall, heading error under
:data:`HEADING_TARGET_RAD`, lateral drift under :data:`DRIFT_TARGET_M`), the top views, the logs.
The controller and the columns: docs/quadruped.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..files import write_columns_csv
from ..params import Params
from ..quadruped.plots import top_view_figure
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
        + ". Its operating envelope against the current's heading is a sweep of 72 runs, not run here "
        "(examples/sweep_quadruped_envelope.toml; docs/quadruped.md). Not built yet: the quadruped under "
        "pushes (recover), and a compiled controller (the loop runs at about 0.05 of a bare mj_step)."
    )
    ctx.summary["quadruped"] = {
        "run_s": RUN_S,
        "runs": {key: {k: run.summary.get(k) for k in KEYS} for key, (_, run) in runs.items()},
    }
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
