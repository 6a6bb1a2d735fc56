"""``--mount boom|free`` on every command that builds the twin, and the keys the free mount adds."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from aquawalk.cli.main import main
from aquawalk.experiments.mounts import ClaimRow, on_mount, run_push_table, timed_gait
from aquawalk.experiments.speed import stepping_speed_mps
from aquawalk.params import Params
from aquawalk.planning.planner import PLANNER_MODELS

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

BALANCE_KEYS = {
    "mount",
    "cop_inside_support_fraction",
    "min_cop_margin_m",
    "pitch_rms_rad",
    "max_abs_pitch_rad",
}
BOOM_KEYS = {"boom_pitch_moment_rms_nm", "boom_pitch_moment_max_nm"}


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, object]:
    assert main(argv) == 0
    out: dict[str, object] = json.loads(capsys.readouterr().out)
    return out


def test_walk_json_has_the_balance_keys_on_each_mount(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    free = _json(
        capsys, ["walk", "--mount", "free", "--duration", "2", "--json", "--out", str(tmp_path / "f")]
    )
    assert BALANCE_KEYS <= set(free) and not BOOM_KEYS & set(free)
    assert free["mount"] == "free" and not free["fell"]
    assert 0.9 < float(str(free["cop_inside_support_fraction"])) <= 1.0
    assert json.loads((tmp_path / "f" / "summary.json").read_text())["mount"] == "free"
    boom = _json(capsys, ["walk", "--duration", "2", "--json", "--out", str(tmp_path / "b")])
    assert boom["mount"] == "boom" and BALANCE_KEYS | BOOM_KEYS <= set(boom)
    assert float(str(boom["boom_pitch_moment_max_nm"])) > 0.0
    # the free mount's log has its own columns
    header = (tmp_path / "f" / "log.csv").read_text().splitlines()[0].split(",")
    assert {"cop_x", "pitch", "ankle1", "ankle2"} <= set(header)


def test_recover_and_ablation_run_on_the_free_mount(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    rec = _json(
        capsys, ["recover", "--mount", "free", "--duration", "1", "--json", "--out", str(tmp_path / "r")]
    )
    assert rec["mount"] == "free" and BALANCE_KEYS <= set(rec)
    abl = _json(
        capsys,
        [
            "ablation",
            "--mount",
            "free",
            "--walk-duration",
            "0.5",
            "--recover-duration",
            "0.5",
            "--json",
            "--out",
            str(tmp_path / "a"),
        ],
    )
    rows = abl["rows"]
    # walk and recover, each with every planner model and the reaction off
    assert isinstance(rows, list) and len(rows) == 2 * (len(PLANNER_MODELS) + 1)
    assert {r["mount"] for r in rows} == {"free"}
    assert all(0.0 <= r["cop_inside_support_fraction"] <= 1.0 for r in rows)


def test_model_and_sim_check_take_the_mount(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["model", "--mount", "free", "--out", str(tmp_path / "free")]) == 0
    assert main(["model", "--out", str(tmp_path / "boom")]) == 0
    capsys.readouterr()
    free_xml = (tmp_path / "free" / "robot.xml").read_text()
    boom_xml = (tmp_path / "boom" / "robot.xml").read_text()
    assert 'name="pitch"' in free_xml and 'name="ankle1"' in free_xml
    assert 'name="pitch"' not in boom_xml
    assert _json(capsys, ["sim-check", "--mount", "free", "--json"])["mount"] == "free"


def test_demo_runs_its_steps_on_the_mount_asked(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from aquawalk.cli import demo_steps as demo

    seen: list[str] = []
    monkeypatch.setattr(demo, "DEMO_STEPS", [("mount", lambda ctx: seen.append(ctx.params.robot.mount))])
    assert main(["demo", "--mount", "free", "--no-video", "--out", str(tmp_path)]) == 0
    assert seen == ["free"]


def test_timed_gait_keeps_the_step_and_sets_the_speed() -> None:
    p = Params()
    for v in (0.02, 0.05, 0.1):
        q = timed_gait(p, v)
        assert stepping_speed_mps(q) == pytest.approx(v)
        assert q.gait.step_length == p.gait.step_length
        assert q.gait.single_support_s / q.gait.double_support_s == pytest.approx(2.5)
    assert timed_gait(p, 0.05).gait.single_support_s == pytest.approx(1.0)


def test_push_table_rows_follow_their_runs() -> None:
    """A short run of the push table: each row is its run's outcome on the mount asked."""
    rows, results = run_push_table(Params(), mounts=("free",), models=("full",), duration_s=1.0)
    assert [(r.mount, r.planner_model, r.reaction) for r in rows] == [
        ("free", "full", True),
        ("free", "full", False),
    ]
    for r in rows:
        res = results[(r.mount, r.planner_model, r.reaction)]
        assert isinstance(r, ClaimRow) and r.fell == res.run.fell and r.end_s == res.run.duration_s
        assert r.max_abs_pitch_rad == pytest.approx(float(np.nanmax(np.abs(res.run.log["pitch"]))))
        assert r.max_abs_pitch_rad > 0.0  # the free trunk pitches under the push
    assert on_mount(Params(), "free").robot.mount == "free"


def test_video_replays_the_free_mounts_pitch(tmp_path: Path) -> None:
    """The replay sets every joint of the mount's model (the free one has the pitch and the ankles)."""
    from aquawalk.experiments.runner import RunLog
    from aquawalk.experiments.video import VideoError, render_video

    free = on_mount(Params(), "free")
    log = run_push_table(free, models=("full",), reactions=(False,), duration_s=0.3)[1][
        ("free", "full", False)
    ]
    base = log.run.log
    try:
        out = render_video(free, base, tmp_path / "upright.mp4", fps=10)
    except VideoError as err:  # a machine without an OpenGL back-end: the error must say so
        assert "OSMesa" in str(err) and "broadcast" not in str(err)
        return
    tilted = base.data.copy()
    tilted[:, base.columns.index("pitch")] = 0.4
    out2 = render_video(free, RunLog(base.columns, tilted), tmp_path / "tilted.mp4", fps=10)
    import imageio.v2 as imageio

    a = next(iter(imageio.get_reader(out, format="FFMPEG"))).astype(float)
    b = next(iter(imageio.get_reader(out2, format="FFMPEG"))).astype(float)
    assert np.abs(a - b).mean() > 1.0  # the trunk drawn at another pitch


def test_demo_mounts_section_reuses_the_demos_runs(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The "boom vs free" section on short runs: both mounts' rows, the figure, the demo's own walk reused."""
    from aquawalk.cli import demo_mounts
    from aquawalk.cli.demo_context import DemoContext
    from aquawalk.cli.demo_steps import run_demo
    from aquawalk.experiments.walk import WalkResult, run_walk

    for name, value in (
        ("WALK_S", 1.0),
        ("PUSH_RUN_S", 1.0),
        ("GRID_PEAKS_MPS", (-0.05,)),
        ("GRID_DURATIONS_S", (0.5,)),
        ("GRID_AFTER_S", 0.5),
    ):
        monkeypatch.setattr(demo_mounts, name, value)
    boom_walk = run_walk(Params(), duration_s=1.0)
    walked: list[str] = []

    def counting_walk(params: Params, **kwargs: Any) -> WalkResult:
        walked.append(params.robot.mount)
        return run_walk(params, **kwargs)

    monkeypatch.setattr(demo_mounts, "run_walk", counting_walk)

    def preset(ctx: DemoContext) -> None:
        ctx.runs["walk"] = boom_walk

    ctx = run_demo(
        tmp_path, Params(), video=False, steps=[("walk", preset), ("mounts", demo_mounts.mounts_step)]
    )
    assert walked == ["free"]  # the demo's own (boom) walk was reused
    m = ctx.summary["mounts"]
    assert [w["mount"] for w in m["walks"]] == ["boom", "free"]
    assert [(r["mount"], r["reaction"]) for r in m["pushes"]] == [
        ("boom", True),
        ("boom", False),
        ("free", True),
        ("free", False),
    ]
    assert [(e["duration_s"], e["reaction"]) for e in m["push_limits"]] == [(0.5, True), (0.5, False)]
    assert (tmp_path / "mounts" / "cop_soles.png").read_bytes().startswith(b"\x89PNG")
    assert "Boom vs free" in (tmp_path / "index.html").read_text()
