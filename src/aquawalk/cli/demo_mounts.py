"""The demo's "boom vs free" section: the walk and the paper's pushes on both mounts, the measured
centre of pressure against the soles, a small push sweep on the free mount and a video of the free
robot taking the pushes."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..experiments.mounts import (
    ClaimRow,
    claim_row,
    cop_figure,
    on_mount,
    on_soles_fraction,
    push_limits,
    run_push_grid,
    run_push_table,
)
from ..experiments.recover import RecoverResult, with_default_pushes
from ..experiments.video import VideoError, render_video
from ..experiments.walk import WalkResult, run_walk
from . import signals
from .demo_context import DemoContext
from .progress import progress_bar, simulated_time_bar

if TYPE_CHECKING:
    from pathlib import Path

    from ..params import Params
    from ..report import Section

#: the walk of each mount, s (the paper's 54 s)
WALK_S = 54.0
#: each recovery from the paper's two pushes, s
PUSH_RUN_S = 12.0
#: the free mount's push grid of the section (a slice of examples/sweep_free_mount.toml: the full
#: planner model, one seed), m/s and s
GRID_PEAKS_MPS = (-0.05, -0.1, -0.15, -0.2, -0.25)
GRID_DURATIONS_S = (0.5, 1.5)
GRID_AFTER_S = 5.0


def _offset(progress: Callable[[float], None], base: float) -> Callable[[float], None]:
    return lambda t: progress(base + t)


def _tick(bar: Any) -> None:
    bar.update(1)


def _survived(grid: list[dict[str, Any]], duration_s: float, reaction: bool) -> str:
    """The pushes of ``grid`` at ``duration_s`` survived (not fallen) with ``reaction``, m/s."""
    ok = [
        r["peak_velocity_mps"]
        for r in grid
        if r["duration_s"] == duration_s and r["reaction"] == reaction and not r["fell"]
    ]
    return ", ".join(f"{v:g}" for v in sorted(ok, key=abs)) or "none"


def _fmt_push(v: float | None) -> str:
    return "none" if v is None else f"{v:g} m/s"


def _row_cells(r: ClaimRow) -> list[Any]:
    return [
        f"walk {r.end_s:g} s" if r.experiment == "walk" else "pushes",
        r.mount,
        "on" if r.reaction else "off",
        f"{r.outcome()}, held by the boom" if r.mount == "boom" and not r.fell else r.outcome(),
        (", ".join(f"{s:+.2f}" for s in r.step_back_m) or "—") if r.reaction else "—",
        100 * r.cop_inside_support_fraction,
        f"{r.max_abs_pitch_rad:.2f} / {r.max_abs_lean_rad:.2f}",
        r.boom_pitch_moment_max_nm,
    ]


def mounts_step(ctx: DemoContext) -> None:
    """The "boom vs free" section: the runs on both mounts, the free mount's push grid, the section
    (tables, outcomes, the CoP figure, the video) and the summary."""
    out = ctx.out_dir / "mounts"
    out.mkdir(parents=True, exist_ok=True)
    params = ctx.params
    walks, results = _run_mounts(ctx)
    rows = [
        claim_row("recover", results[(m, "full", r)].run, "full", r, None, results[(m, "full", r)])
        for m in ("boom", "free")
        for r in (True, False)
    ]
    walk_rows = [claim_row("walk", walks[m].run, "full", True, None) for m in ("boom", "free")]
    if signals.received() is not None:  # stopped: the demo ends after this step
        return
    grid = _run_free_grid(params)
    if signals.received() is not None:
        return
    limits = push_limits(grid)

    s = ctx.report.section("Boom vs free: can the twin fall?")
    _outcomes_table(s, walk_rows, rows)
    by = {(r.mount, r.reaction): r for r in rows}
    free_on = by.get(("free", True))
    _outcomes_text(s, walk_rows, by)
    _add_cop_figure(s, params, walks, results)
    _grid_table(s, limits)
    _grid_outcome(s, grid, limits)
    if ctx.video and free_on is not None:
        _add_free_video(s, params, results, out)
    _mounts_summary(ctx, s, free_on, walk_rows, rows, grid, limits)


def _run_mounts(
    ctx: DemoContext,
) -> tuple[dict[str, WalkResult], dict[tuple[str, str, bool], RecoverResult]]:
    """The walk of :data:`WALK_S` on each mount and the paper's pushes (:data:`PUSH_RUN_S` each,
    reaction on and off), planner model full: by mount, and by (mount, model, reaction). The demo's
    own walk and recovery (full model, reaction on) are reused."""
    params = ctx.params
    walks: dict[str, WalkResult] = {}
    results: dict[tuple[str, str, bool], RecoverResult] = {}
    # the walk and the recovery of the demo's own mount (full model, reaction on) are reused
    done_walk, done_recover = ctx.runs.get("walk"), ctx.runs.get("recover")
    if isinstance(done_walk, WalkResult) and (
        done_walk.run.fell or abs(done_walk.run.duration_s - WALK_S) < 0.1
    ):
        walks[done_walk.run.mount] = done_walk
    if isinstance(done_recover, RecoverResult) and done_recover.config.reaction:
        results[(done_recover.run.mount, done_recover.config.planner_model, True)] = done_recover
    todo_walks = [m for m in ("boom", "free") if m not in walks]
    todo_pushes = [(m, r) for m in ("boom", "free") for r in (True, False) if (m, "full", r) not in results]
    total = len(todo_walks) * WALK_S + len(todo_pushes) * PUSH_RUN_S
    with simulated_time_bar(total, "demo: boom vs free") as progress:
        for k, mount in enumerate(todo_walks):
            walks[mount] = run_walk(
                on_mount(params, mount), duration_s=WALK_S, progress=_offset(progress, k * WALK_S)
            )
        base = len(todo_walks) * WALK_S
        for k, (mount, reaction) in enumerate(todo_pushes):
            _rows, more = run_push_table(
                params,
                mounts=(mount,),
                models=("full",),
                reactions=(reaction,),
                duration_s=PUSH_RUN_S,
                progress=_offset(progress, base + k * PUSH_RUN_S),
            )
            results.update(more)
    return walks, results


def _run_free_grid(params: Params) -> list[dict[str, Any]]:
    """The free mount's push grid: :data:`GRID_PEAKS_MPS` x :data:`GRID_DURATIONS_S`, reaction on and
    off, :data:`GRID_AFTER_S` after each push; one row per case."""
    n_grid = len(GRID_PEAKS_MPS) * len(GRID_DURATIONS_S) * 2
    with progress_bar(n_grid, "demo: free-mount pushes", unit="case") as bar:
        grid = run_push_grid(
            on_mount(params, "free"),
            peaks_mps=GRID_PEAKS_MPS,
            durations_s=GRID_DURATIONS_S,
            duration_after_s=GRID_AFTER_S,
            progress=lambda _n: _tick(bar),
        )
    return grid


def _outcomes_table(s: Section, walk_rows: list[ClaimRow], rows: list[ClaimRow]) -> None:
    """What the section compares, and the table of the walks' and the pushes' outcomes."""
    s.paragraph(
        "On the boom mount (the prototype's rig) the boom holds the trunk's pitch; on the free mount the "
        "pitch is free, each leg has an actuated ankle and a flat sole with heel and toe load cells, and "
        "the robot falls when it tips (trunk pitch or lean past [outcome] pitch_limit_rad) or a loaded "
        "sole rolls (docs/control.md). The same controller, the planner believing the full Uzmp, walks "
        f"{WALK_S:g} s and takes the paper's two pushes (Fig 24) with the reaction step on and off, on "
        "both mounts. The measured CoP is the load cells' centre of pressure; 'CoP in soles' is the share "
        "of loaded samples where it lies inside the loaded soles at least 5 mm from their edges."
    )
    s.add_table(
        "Outcomes side by side (planner model full, seed 0)",
        [
            "run",
            "mount",
            "reaction",
            "outcome",
            "steps (m)",
            "CoP in soles (%)",
            "max pitch / lean (rad)",
            "boom max (N m)",
        ],
        [_row_cells(r) for r in walk_rows + rows],
    )


def _fall_answer(free_on: ClaimRow | None, free_off: ClaimRow | None) -> str:
    """Whether the reaction step prevents the free robot's fall under the paper's pushes, in words
    ("" without both runs)."""
    answer = ""
    if free_on is not None and free_off is not None:
        if free_on.fell and free_off.fell:
            answer = (
                "Does the reaction step prevent the fall? Not on the free mount with the paper's pushes: "
                f"with it the robot falls ({free_on.fall_reason} at {free_on.end_s:.2f} s), without it too "
                f"({free_off.fall_reason} at {free_off.end_s:.2f} s). "
            )
        elif free_off.fell and not free_on.fell:
            answer = "Does the reaction step prevent the fall? Yes, here: without it the free robot falls. "
        elif free_on.fell and not free_off.fell:
            answer = (
                "Does the reaction step prevent the fall? No: with it the free robot falls, without it not. "
            )
        else:
            answer = "The free robot survives the paper's pushes with and without the reaction step. "
    return answer


def _outcomes_text(s: Section, walk_rows: list[ClaimRow], by: dict[tuple[str, bool], ClaimRow]) -> None:
    """The walks' and the pushes' outcomes in words (``by``: the push rows by mount and reaction)."""
    free_on, free_off = by.get(("free", True)), by.get(("free", False))
    boom_on, boom_off = by.get(("boom", True)), by.get(("boom", False))
    lines = []
    for mount, w in (("boom", walk_rows[0]), ("free", walk_rows[1])):
        lines.append(f"the {WALK_S:g} s walk on the {mount} mount: {w.outcome()}, {w.distance_m:.2f} m")
    for name, r in (
        ("boom, reaction on", boom_on),
        ("boom, reaction off", boom_off),
        ("free, reaction on", free_on),
        ("free, reaction off", free_off),
    ):
        if r is not None:
            lines.append(f"the paper's pushes, {name}: {r.outcome()}")
    answer = _fall_answer(free_on, free_off)
    s.outcome("; ".join(lines) + ". " + answer)


def _add_cop_figure(
    s: Section,
    params: Params,
    walks: dict[str, WalkResult],
    results: dict[tuple[str, str, bool], RecoverResult],
) -> None:
    """The figure of the measured centre of pressure against the soles: the free walk, the free
    pushes with the reaction on and off, the boom pushes with it on."""
    panels = [(f"free: walk {WALK_S:g} s", walks["free"].run)]
    for mount, reaction in (("free", True), ("free", False), ("boom", True)):
        res = results.get((mount, "full", reaction))
        if res is not None:
            panels.append((f"{mount}: pushes,\nreaction {'on' if reaction else 'off'}", res.run))
    shares = "; ".join(
        f"{name.replace(chr(10), ' ')}: {100 * on_soles_fraction(run.log, params, 'cop_x'):.0f} %"
        for name, run in panels
    )
    s.figure(
        cop_figure(panels, params, "Measured centre of pressure against the soles in contact", shared_from=1),
        "mounts/cop_soles",
        "The centre of pressure measured by the heel and toe load cells (red), the CoM (dashed) and each "
        "sole in contact, heel to toe (a band per foot: blue foot 1, orange foot 2), on the free mount "
        f"walking ({WALK_S:g} s, its own time axis) and taking the paper's pushes with the reaction step on "
        f"and off, and on the boom mount with the reaction on (the pushes' panels share one {PUSH_RUN_S:g} s "
        "time axis). A red vertical line marks a fall. With both feet loaded the combined CoP may lie "
        "between the two bands (the support is then the hull of both soles). The CoP lies on a loaded "
        "sole: " + shares + ".",
        look_for="walking, the CoP stays inside the band and passes from sole to sole at each step; under "
        "a push on the free mount it runs to the band's rear edge (the heels) and stays there until the "
        "robot tips; on the boom it stays inside the band even with the CoM behind the soles: the boom "
        "carries the rest of the moment.",
    )


def _grid_table(s: Section, limits: list[dict[str, Any]]) -> None:
    """The table of the free mount's push grid: per push duration and reaction, the strongest push
    survived and recovered and the weakest that fell (m/s)."""
    s.add_table(
        "Single pushes on the free mount (planner model full, one seed; push from 1 s, "
        f"{GRID_AFTER_S:g} s after it)",
        [
            "push duration (s)",
            "reaction",
            "strongest push survived",
            "strongest push recovered",
            "weakest push that fell",
        ],
        [
            [
                e["duration_s"],
                "on" if e["reaction"] else "off",
                _fmt_push(e["max_survived_push_mps"]),
                _fmt_push(e["max_recoverable_push_mps"]),
                "none"
                if e["first_fall"] is None
                else f"{e['first_fall']['peak_velocity_mps']:g} m/s ({e['first_fall']['fall_reason']})",
            ]
            for e in limits
        ],
    )


def _grid_outcome(s: Section, grid: list[dict[str, Any]], limits: list[dict[str, Any]]) -> None:
    """Whether the reaction step extends the pushes survived on the free mount, per push duration,
    in words (m/s)."""
    lim = {(e["duration_s"], e["reaction"]): e for e in limits}
    parts = []
    for dur in GRID_DURATIONS_S:
        on, off = lim.get((dur, True)), lim.get((dur, False))
        if on is None or off is None:
            continue
        a, b = on["max_survived_push_mps"], off["max_survived_push_mps"]
        if a == b:
            verdict = "the same"
        elif a is not None and (b is None or abs(a) > abs(b)):
            verdict = f"{abs(a) - abs(b or 0.0):.2g} m/s more with the reaction"
        else:
            verdict = f"{abs(b or 0.0) - abs(a or 0.0):.2g} m/s less with the reaction"
        parts.append(
            f"pushes of {dur:g} s: the strongest survived with every weaker one {_fmt_push(a)} with the "
            f"reaction, {_fmt_push(b)} without ({verdict}); survived with the reaction: "
            f"{_survived(grid, dur, True)}, without: {_survived(grid, dur, False)}"
        )
    s.outcome(
        "Does the reaction step extend the pushes survived on the free mount? "
        + "; ".join(parts)
        + f" (grid {', '.join(f'{v:g}' for v in GRID_PEAKS_MPS)} m/s; the full sweep with the three planner "
        "models and three seeds is examples/sweep_free_mount.toml, its table in docs/control.md)."
    )


def _add_free_video(
    s: Section, params: Params, results: dict[tuple[str, str, bool], RecoverResult], out: Path
) -> None:
    """The video of the free robot taking the paper's pushes with the reaction on, written to
    ``out`` (or a line saying why there is none)."""
    free_res = results[("free", "full", True)]
    try:
        run = free_res.run
        fall = (str(run.fall_reason), float(run.duration_s)) if run.fell else None
        video = render_video(
            with_default_pushes(on_mount(params, "free")), run.log, out / "free_pushes.mp4", fall=fall
        )
        s.video(
            video,
            "The free robot taking the paper's pushes with the reaction step on, rendered offscreen from "
            "the log: the camera is fixed on the scene (not on the trunk) and turned off the side so that "
            "the boom, which here holds only the sagittal plane, shows; the water as blue particles carried "
            "by the current, a blue PUSH banner while a push lasts"
            + (
                f", and a red banner from the fall on ({run.fall_reason} at {run.duration_s:.3g} s), its "
                "last frame held"
                if run.fell
                else ""
            )
            + "; the time, the current and the steps in the corner.",
        )
    except VideoError as err:
        s.paragraph(f"No video: {err}")


def _mounts_summary(
    ctx: DemoContext,
    s: Section,
    free_on: ClaimRow | None,
    walk_rows: list[ClaimRow],
    rows: list[ClaimRow],
    grid: list[dict[str, Any]],
    limits: list[dict[str, Any]],
) -> None:
    """The section's rows of the report's summary (the free mount, where balance is judged: its walk
    and the paper's pushes), and its numbers in the demo's summary."""
    free_walk = next((r for r in walk_rows if r.mount == "free"), None)
    if free_walk is not None:
        ctx.report.add_summary(
            f"walk of {WALK_S:g} s (free mount): fell",
            free_walk.outcome(),
            "no fall",
            "",
            (
                f"{free_walk.fall_reason} at {free_walk.end_s:.3g} s; measured CoP inside the soles "
                f"{100 * free_walk.cop_inside_support_fraction:.0f} % of the time (the paper walked on its "
                "boom)"
            )
            if free_walk.fell
            else f"nothing holds the pitch; measured CoP inside the soles "
            f"{100 * free_walk.cop_inside_support_fraction:.0f} % of the time",
            section=s,
            verdict="differs" if free_walk.fell else "reproduced",
            doc="docs/control.md",
            doc_section="The paper's claims on the free mount (measured)",
        )
    ctx.report.add_summary(
        "free mount, paper's pushes, reaction on",
        free_on.outcome() if free_on is not None else None,
        "recovered",
        "",
        (
            f"{free_on.fall_reason} at {free_on.end_s:.3g} s: without the boom the robot does not take the "
            "paper's pushes (the paper's rig held the pitch)"
            if free_on is not None and free_on.fell
            else "recovered without the boom"
            if free_on is not None and free_on.outcome() == "recovered"
            else "survived without the boom but did not recover by the run's end"
        ),
        section=s,
        verdict="reproduced" if free_on is not None and free_on.outcome() == "recovered" else "differs",
        doc="docs/control.md",
        doc_section="The paper's claims on the free mount (measured)",
    )
    ctx.summary["mounts"] = {
        "walks": [r.to_json_dict() for r in walk_rows],
        "pushes": [r.to_json_dict() for r in rows],
        "push_grid": grid,
        "push_limits": limits,
    }
