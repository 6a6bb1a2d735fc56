"""Shared fixtures."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def params():  # type: ignore[no-untyped-def]
    from aquawalk.params import Params

    return Params()


@pytest.fixture(scope="session")
def walk_startup_cpu_s(tmp_path_factory: pytest.TempPathFactory) -> float:
    """The CPU time (s, user) of a whole ``aquawalk walk`` that simulates almost nothing: its
    imports, its set-up, its kernels' cache loads, its figures. A test that signals a walk "while it
    simulates" waits for more CPU than this in the child, on whatever machine it runs."""
    import resource
    import subprocess
    import sys

    out = tmp_path_factory.mktemp("startup")
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
    subprocess.run(
        [sys.executable, "-m", "aquawalk.cli.main", "walk", "--duration", "0.01", "--out", str(out / "o")],
        check=True,
        capture_output=True,
    )
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - before
