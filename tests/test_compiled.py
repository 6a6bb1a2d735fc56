"""The compiled kernels against their own Python source, the oracle (:mod:`aquawalk.compiled`)."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aquawalk.compiled import compile_seconds
from aquawalk.params import Params
from aquawalk.sweep import Case, pendulum, simulate_push

SRC = Path(__file__).resolve().parents[1] / "src"


def _case(peak: float, duration: float, reaction: bool, damping_scale: float = 1.0) -> Case:
    return Case("pendulum", peak, duration, 1.0, damping_scale, 1.0, reaction, 7, 6.0, "x")


CASES = [
    _case(-0.15, 1.0, True),  # recovered with a step back
    _case(-0.15, 1.0, False),
    _case(-0.6, 2.0, True),  # falls: the early return
    _case(0.2, 0.5, True, damping_scale=0.5),
    _case(0.0, 0.5, False),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.peak_velocity_mps}-{c.duration_s}-{c.reaction}")
def test_compiled_pendulum_loop_equals_its_python_source(case: Case, monkeypatch: pytest.MonkeyPatch) -> None:
    compiled = simulate_push(case, Params())
    assert "_push_loop" in compile_seconds()  # the machine code ran, not the Python function
    monkeypatch.setattr(pendulum, "_push_loop", pendulum._push_loop.py_func)  # type: ignore[attr-defined]
    python = simulate_push(case, Params())
    for f in dataclasses.fields(compiled):
        a, b = getattr(compiled, f.name), getattr(python, f.name)
        if isinstance(a, np.ndarray):
            assert a.shape == b.shape and a.size > 0
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12, err_msg=f.name)
        else:
            assert a == b, f.name


def test_the_falling_case_falls_and_the_gentle_one_does_not() -> None:
    # the oracle comparison above is only worth something if the cases take both branches
    assert simulate_push(CASES[2], Params()).fell
    assert not simulate_push(CASES[0], Params()).fell


def test_editing_a_helper_recompiles_the_kernel_that_calls_it(tmp_path: Path) -> None:
    """numba checks a cached kernel against its own file only; aquawalk.compiled adds the helpers'
    modules, so a cached kernel never runs a helper's old code."""
    pkg = tmp_path / "kpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    helper = pkg / "helper.py"
    helper.write_text(
        "from aquawalk.compiled import jitable\n\n"
        "@jitable\ndef value(x: float) -> float:\n    return x + 1.0\n"
    )
    (pkg / "kern.py").write_text(
        "from aquawalk.compiled import kernel\nfrom .helper import value\n\n"
        "@kernel\ndef run(x: float) -> float:\n    return value(x)\n"
    )
    cache = tmp_path / "cache"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(tmp_path), str(SRC)]),
        "NUMBA_CACHE_DIR": str(cache),
    }
    code = "from kpkg.kern import run; print(run(1.0))"

    def result() -> str:
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        return out.stdout.strip()

    assert result() == "2.0"
    assert list(cache.rglob("kern.run-*.nbi"))  # cached on disk, under NUMBA_CACHE_DIR
    assert result() == "2.0"
    helper.write_text(helper.read_text().replace("x + 1.0", "x + 5.0"))
    assert result() == "6.0"


def test_the_first_compile_is_announced_once_and_a_cached_run_is_quiet(tmp_path: Path) -> None:
    from aquawalk.compiled import COMPILE_NOTICE

    pkg = tmp_path / "npkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "kern.py").write_text(
        "from aquawalk.compiled import kernel\n\n"
        "@kernel\ndef one(x: float) -> float:\n    return x + 1.0\n\n"
        "@kernel\ndef two(x: float) -> float:\n    return x * 2.0\n"
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(tmp_path), str(SRC)]),
        "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
    }
    code = "from npkg.kern import one, two; print(one(1.0), two(3.0))"

    def run() -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )

    cold = run()
    assert cold.stdout.split() == ["2.0", "6.0"]
    assert cold.stderr.splitlines() == [COMPILE_NOTICE]  # two kernels compiled, one line
    warm = run()
    assert warm.stdout.split() == ["2.0", "6.0"]
    assert warm.stderr == ""  # loaded from the cache: nothing said
