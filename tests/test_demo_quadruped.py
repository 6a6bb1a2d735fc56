"""The demo's quadruped section (aquawalk.cli.demo_quadruped) on short runs: each run's outcome,
top view and log land in the report and the summary, and a run that falls is reported as
fallen, not as walked."""

from __future__ import annotations

from pathlib import Path

import pytest

from aquawalk.cli import demo_quadruped as dq
from aquawalk.cli.demo_steps import run_demo
from aquawalk.params import Params

pytestmark = pytest.mark.slow


def test_the_quadruped_section_reports_its_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(dq, "RUN_S", 2.0)
    monkeypatch.setattr(dq, "RECOVER_S", 4.0)
    # the envelope on a small grid: 2.5 s runs, a current it stands and one that tips it at once
    monkeypatch.setattr(dq, "ENVELOPE_HEADINGS_DEG", (0.0, 90.0))
    monkeypatch.setattr(dq, "ENVELOPE_SPEEDS_MPS", (0.1, 2.0))
    monkeypatch.setattr(dq, "ENVELOPE_RUN_S", 2.5)
    # the cross-current strong enough to tip it: the section must say so
    runs = (
        *dq.RUNS[:2],
        ("crawl_cross", "crawl in a strong cross-current", {"gait": "crawl"}, (0.0, 1.0, 0.0)),
    )
    monkeypatch.setattr(dq, "RUNS", runs)
    ctx = run_demo(tmp_path, Params(), video=False, steps=[("quadruped", dq.quadruped_step)])
    q = ctx.summary["quadruped"]
    assert set(q["runs"]) == {"crawl", "trot_turn", "crawl_cross"}
    assert not q["runs"]["crawl"]["fell"] and not q["runs"]["trot_turn"]["fell"]
    assert q["runs"]["trot_turn"]["gait"] == "trot"
    assert q["runs"]["crawl_cross"]["fell"]
    for key in q["runs"]:
        assert (tmp_path / "quadruped" / f"{key}_top_view.png").stat().st_size > 10_000
        header = (tmp_path / "quadruped" / f"{key}_log.csv").read_text().splitlines()[0]
        assert header.startswith("t,x,y,z,roll,pitch,yaw")
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert "2 of 3 runs walked 2 s without a fall" in page
    assert "(not: crawl_cross)" in page
    rows = [r for r in ctx.report.summary if r.quantity.startswith("quadruped")]
    assert len(rows) == 4 and all(r.verdict == "beyond the paper" for r in rows)
    assert any(str(r.ours).startswith("fell at") for r in rows)
    # the standing recovery: the paper's two pushes turned to flow toward +y; in 4 s only the
    # first has come (and passed, and been recovered from: 1.1 s after it, held 0.5 s)
    rec = q["recover"]
    assert [d["heading_deg"] for d in rec["disturbances"]] == [90.0]
    assert rec["disturbances"][0]["peak_velocity_mps"] == [0.0, 0.15]
    assert rec["disturbances"][0]["recovered_at_s"] is not None
    assert "recovered from 1 of 1 pushes" in page
    assert (tmp_path / "quadruped" / "recover.png").stat().st_size > 10_000
    env = {e["current_heading_deg"]: e for e in q["envelope"]}
    assert set(env) == {0.0, 90.0}
    for e in env.values():
        assert e["strongest_survived_mps"] == 0.1 and e["weakest_fallen_mps"] == 2.0
        assert 0.0 < e["fraction_of_ceiling"] < 1.0
    assert (tmp_path / "quadruped" / "envelope.png").stat().st_size > 10_000
    assert "Walking, it survived 0.1 to 0.1 m/s across the headings" in page
