"""``--out`` and another run's outputs: a command refuses a folder that holds them (one line, exit
2, nothing touched) unless ``--overwrite``, which removes them first (only what aquawalk wrote,
as its manifest lists it); a fresh folder gets a manifest of what was written; ``sweep --resume``
still finishes a sweep in its own folder."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from aquawalk.cli.main import main
from aquawalk.files import (
    OUTPUTS_MANIFEST,
    begin_outputs,
    end_outputs,
    remove_run_outputs,
    run_outputs,
    write_json,
)


def _lines(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln.strip()]


def _names(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def test_a_fresh_folder_lists_what_the_command_wrote(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "model"
    assert main(["model", "--out", str(out)]) == 0
    capsys.readouterr()
    assert _names(out) == sorted([OUTPUTS_MANIFEST, "robot.xml", "scene.xml"])
    assert [p.name for p in run_outputs(out)] == ["robot.xml", "scene.xml"]


def test_a_folder_with_user_files_only_is_not_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "notes.txt").write_text("mine\n")
    assert main(["model", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert (tmp_path / "notes.txt").read_text() == "mine\n"
    assert [p.name for p in run_outputs(tmp_path)] == ["robot.xml", "scene.xml"]


def test_another_runs_folder_is_refused_then_overwritten(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The issue's case: a walk's log.csv, then a walk with --log-format parquet into the same
    folder. Refused (the old files as they were); with --overwrite the old log is gone, the user's
    file stays, and the summary is the new run's."""
    out = tmp_path / "run"
    assert main(["walk", "--duration", "0.4", "--out", str(out)]) == 0
    capsys.readouterr()
    (out / "notes.txt").write_text("my notes\n")
    before = {n: (out / n).read_bytes() for n in _names(out)}
    assert "log.csv" in before and "summary.json" in before

    assert main(["walk", "--duration", "0.2", "--log-format", "parquet", "--out", str(out)]) == 2
    lines = _lines(capsys.readouterr().err)
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"aquawalk walk: error: --out {out} holds another run's outputs")
    assert "--overwrite" in lines[0] and "Traceback" not in lines[0]
    assert {n: (out / n).read_bytes() for n in _names(out)} == before  # nothing touched

    assert (
        main(["walk", "--duration", "0.2", "--log-format", "parquet", "--overwrite", "--out", str(out)]) == 0
    )
    capsys.readouterr()
    assert not (out / "log.csv").exists()
    assert (out / "notes.txt").read_text() == "my notes\n"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["duration_s"] == pytest.approx(0.2, abs=0.01)
    log = pd.read_parquet(out / "log.parquet")
    assert log["t"].iloc[-1] == pytest.approx(summary["duration_s"], abs=0.01)
    listed = {p.name for p in run_outputs(out)}
    assert "log.parquet" in listed and "notes.txt" not in listed and "log.csv" not in listed


def test_a_folder_of_an_older_run_without_a_manifest_is_recognised(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "summary.json").write_text("{}\n")
    (tmp_path / "plan.png").write_text("a user's own picture\n")
    assert main(["model", "--out", str(tmp_path)]) == 2
    assert "holds another run's outputs (summary.json)" in capsys.readouterr().err
    assert main(["model", "--out", str(tmp_path), "--overwrite"]) == 0
    capsys.readouterr()
    # the summary went; a file no manifest lists stays, whatever its name
    assert _names(tmp_path) == sorted([OUTPUTS_MANIFEST, "plan.png", "robot.xml", "scene.xml"])


def test_overwrite_removes_only_listed_files_inside_the_folder(tmp_path: Path) -> None:
    out = tmp_path / "out"
    outside = tmp_path / "precious.txt"
    outside.write_text("keep\n")
    begin_outputs(out)
    try:
        write_json(out / "summary.json", {"a": 1})
        write_json(out / "walk" / "summary.json", {"b": 2})
    finally:
        end_outputs()
    write_json(out / "walk" / "later.json", {"c": 3})  # written after the command: not listed
    write_json(out / "recover" / "summary.json", {"d": 4})
    with open(out / OUTPUTS_MANIFEST, "a", encoding="utf-8") as fh:  # a manifest that points outside
        fh.write("../precious.txt\n/etc/hostname\nrecover/../../precious.txt\n")
    assert [p.relative_to(out).as_posix() for p in run_outputs(out)] == ["summary.json", "walk/summary.json"]
    remove_run_outputs(out)
    assert outside.read_text() == "keep\n"
    assert _names(out) == ["recover/summary.json", "walk/later.json"]


def test_overwrite_removes_the_sub_folders_it_emptied(tmp_path: Path) -> None:
    begin_outputs(tmp_path)
    try:
        write_json(tmp_path / "walk" / "summary.json", {})
        write_json(tmp_path / "walk" / "deep" / "x.json", {})
    finally:
        end_outputs()
    remove_run_outputs(tmp_path)
    assert list(tmp_path.iterdir()) == []


SWEEP = """\
[sweep]
scenario = "pendulum"
peak_velocity_mps = [-0.05, -0.1]
duration_s = [0.5]
seeds = 1
duration_after_s = 2.0
"""


def test_sweep_refuses_its_folder_overwrites_it_and_still_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(SWEEP)
    out = tmp_path / "sweep"
    run = ["sweep", "--config", str(config), "--out", str(out), "--workers", "1", "--json"]
    assert main(run) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["cases_done"] == first["cases_total"] == 2

    # resume into its own folder: every case already done, none run again
    assert main([*run, "--resume"]) == 0
    assert json.loads(capsys.readouterr().out)["cases_done"] == 2
    rows_before = sorted(p.name for p in (out / "rows").iterdir())

    assert main(run) == 2
    lines = _lines(capsys.readouterr().err)
    assert len(lines) == 1 and f"--out {out}" in lines[0] and "--overwrite" in lines[0], lines
    assert sorted(p.name for p in (out / "rows").iterdir()) == rows_before

    assert main([*run, "--resume", "--overwrite"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err

    (out / "rows" / "stale.parquet").write_bytes(b"not a row file")  # a row of the old sweep
    assert main([*run, "--overwrite"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["cases_done"] == 2 and again["cases_failed"] == 0
    assert "stale.parquet" not in {p.name for p in (out / "rows").iterdir()}


def test_sweep_overwrite_still_refuses_a_folder_that_is_not_a_sweep(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(SWEEP)
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    assert main(["sweep", "--config", str(config), "--out", str(out), "--workers", "1", "--overwrite"]) == 2
    assert "is not a sweep folder" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine\n"
