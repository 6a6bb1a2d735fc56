"""The examples folder: the Fig 20 script runs, the other robot's parameters are valid and walk."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from aquawalk.cli.main import main

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

EXAMPLES = Path(__file__).parents[1] / "examples"


def test_fig20_script_runs_and_draws(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "fig20.py"), "6"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stderr == ""
    assert "fell: False" in proc.stdout
    assert (tmp_path / "fig20.png").read_bytes().startswith(b"\x89PNG")


def test_other_robot_walks(tmp_path: Path) -> None:
    params = str(EXAMPLES / "robot_heavy.toml")
    assert main(["params", "--check", params]) == 0
    assert main(["walk", "--params", params, "--duration", "10", "--out", str(tmp_path), "--json"]) == 0
    import json

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["fell"] is False
    assert summary["steps_taken"] >= 2
