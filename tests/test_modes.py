"""Every output file has the mode the umask gives (0644 under umask 022), folders 0755."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]


def _run(cwd: Path, *argv: str) -> None:
    r = subprocess.run(
        [sys.executable, "-m", "aquawalk.cli.main", *argv],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=900,
        preexec_fn=lambda: os.umask(0o022),
    )
    assert r.returncode == 0, r.stderr


def _modes(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root)): p.stat().st_mode & 0o777 for p in sorted(root.rglob("*"))}


@pytest.mark.parametrize(
    "argv",
    [
        ["walk", "--duration", "1", "--out", "walk"],
        [
            "recover",
            "--duration",
            "1",
            "--log-format",
            "parquet",
            "--figure-format",
            "svg",
            "--out",
            "recover",
        ],
        ["plan", "--out", "plan"],
        ["model", "--out", "model"],
        ["identify", "rig", "--trials", "2", "--out", "rig"],
        ["sweep", "--config", str(ROOT / "examples" / "sweep.toml"), "--workers", "1", "--out", "sweep"],
    ],
)
def test_outputs_have_the_umasks_mode(tmp_path: Path, argv: list[str]) -> None:
    _run(tmp_path, *argv)
    out = tmp_path / argv[argv.index("--out") + 1]
    modes = _modes(out)
    assert any(not (out / name).is_dir() for name in modes)  # something was written
    expected = {name: 0o755 if (out / name).is_dir() else 0o644 for name in modes}
    assert modes == expected


def test_identify_outputs_have_the_umasks_mode(tmp_path: Path) -> None:
    _run(tmp_path, "identify", "rig", "--trials", "2", "--out", "rig")
    trials = sorted(str(p) for p in (tmp_path / "rig").glob("trial_*.csv"))[:2]
    towing = next(str(p) for p in (tmp_path / "rig").glob("towing.csv"))
    _run(
        tmp_path,
        "identify",
        "added-mass",
        *trials,
        "--spring-stiffness",
        "120",
        "--mass",
        "4.2",
        "--out",
        "am",
    )
    _run(tmp_path, "identify", "damping", towing, "--out", "dm")
    for d in ("am", "dm"):
        modes = _modes(tmp_path / d)
        assert modes and set(modes.values()) == {0o644}, modes
