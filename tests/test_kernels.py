"""Every compiled kernel of the closed loop against its own Python source (``py_func``), and the
closed loop's trajectories against their golden values.

One source per law: ``[control] compiled = false`` runs the same kernels' source as Python on
the same named records. The whole loop (the controller's stages, the simulator's water and
sensors, the run loop's capture and checks) compiled and as Python must agree to rounding on
walks, pushes and both mounts; the golden trajectories (tests/golden/trajectories.json, from
``tests/golden/make_golden.py``) hold the outputs users see, with the tolerances stated there.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.runner import LOG_COLUMNS, MAY_BE_UNDEFINED, run_closed_loop
from aquawalk.experiments.walk import gait_start_x
from aquawalk.params import Params
from aquawalk.planning.gait import Gait
from aquawalk.sim.current import paper_pushes

GOLDEN = Path(__file__).parent / "golden" / "trajectories.json"


def _run(mount: str, compiled: bool, pushes: bool, duration: float) -> np.ndarray:
    p = Params().with_overrides(robot={"mount": mount}, control={"compiled": compiled})
    if pushes:
        p = p.with_overrides(
            current={k: list(v) for k, v in vars(paper_pushes(p.current)).items() if k.startswith("pulse")}
        )
        gait = Gait.standing(p.gait, duration, x=gait_start_x(p))
    else:
        gait = Gait.from_params(p.gait, start_x=gait_start_x(p))
    run = run_closed_loop(p, p, gait, duration, ControllerConfig(strategy="paper"))  # the paper's method
    assert not run.fell, run.fall_message
    return run.log.data


@pytest.mark.parametrize(
    ("mount", "pushes"), [("boom", False), ("free", False), ("boom", True), ("free", True)]
)
def test_the_loop_compiled_is_its_python_source(mount: str, pushes: bool) -> None:
    """The same 0.6 s (150 periods) compiled and as Python: every log column to rounding."""
    fast = _run(mount, True, pushes, 0.6)
    slow = _run(mount, False, pushes, 0.6)
    assert fast.shape == slow.shape
    defined = [c not in MAY_BE_UNDEFINED for c in LOG_COLUMNS]
    np.testing.assert_allclose(fast[:, defined], slow[:, defined], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(slow))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["walk_boom", "walk_free", "pushes_boom"])
def test_golden_trajectories(case: str) -> None:
    """The 54 s walk on both mounts and the paper's two pushes: the run's outcome numbers against
    their golden values, each within its stated tolerance."""
    golden = json.loads(GOLDEN.read_text())[case]
    from golden.make_golden import CASES, outcome

    got = outcome(*CASES[case])
    for key, (value, tol) in golden["values"].items():
        assert got[key] == pytest.approx(value, abs=tol), (key, got[key], value)
