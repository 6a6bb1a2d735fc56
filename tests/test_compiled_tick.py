"""The compiled controller tick (control/tick.py) against the Python tick, its oracle.

Two controllers are driven by the same readings every period: one with ``[control] compiled``
(the default) steering the twin, one with the Python tick following along. Their valve commands
must agree to 1e-9 at every tick (both mounts, a walk and the paper's pushes, with and without
thrusters); a whole run with each tick alone must end the same way.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

from aquawalk.compiled import compile_seconds
from aquawalk.control import tick
from aquawalk.control.controller import ControllerConfig, WalkingController
from aquawalk.errors import WorkspaceError
from aquawalk.experiments.recover import gait_start_x
from aquawalk.experiments.runner import run_closed_loop, run_loop
from aquawalk.interface import Readings
from aquawalk.params import Params
from aquawalk.planning.gait import Gait
from aquawalk.sim.current import paper_pushes

TOL = 1e-9


class _Lockstep:
    """The compiled controller drives; the Python one sees the same readings and is compared."""

    def __init__(self, params: Params, gait: Gait, config: ControllerConfig | None = None) -> None:
        self.fast = WalkingController(params, gait, config)
        slow = params.with_overrides(control={"compiled": False})
        self.slow = WalkingController(slow, gait, config)
        assert self.fast._tick is not None and self.slow._tick is None
        self.max_diff = 0.0
        self.max_ref_diff = 0.0
        self.ticks = 0
        self.saturated = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.fast, name)

    def reset(self, readings: Readings, com_x: float = 0.0) -> None:
        self.fast.reset(readings, com_x)
        self.slow.reset(readings, com_x)

    def step(self, r: Readings) -> Any:
        u = self.fast.step(r).copy()
        v = self.slow.step(r)
        self.max_diff = max(self.max_diff, float(np.max(np.abs(u - v))))
        a, b = self.fast.reference, self.slow.reference
        self.max_ref_diff = max(self.max_ref_diff, float(np.max(np.abs(a - b) / (1.0 + np.abs(b)))))
        self.ticks += 1
        self.saturated += int(np.any(np.abs(u) >= 1.0))
        return u


def _walk_gait(params: Params) -> Gait:
    leg = params.robot.leg
    return Gait.from_params(params.gait, start_x=0.5 * (leg.toe - leg.heel))


def _pushed(params: Params) -> Params:
    return dataclasses.replace(params, current=paper_pushes(params.current))


CASES = {
    "boom-walk": (Params(), "walk", 6.0),
    "free-walk": (Params().with_overrides(robot={"mount": "free"}), "walk", 6.0),
    "boom-pushes": (_pushed(Params()), "stand", 9.0),
    "free-pushes": (_pushed(Params().with_overrides(robot={"mount": "free"})), "stand", 9.0),
    "boom-thrust-walk": (Params().with_overrides(thrust={"enabled": True}), "walk", 4.0),
}


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_tick_gives_the_python_ticks_valve_commands(name: str) -> None:
    params, kind, duration = CASES[name]
    gait = (
        _walk_gait(params) if kind == "walk" else Gait.standing(params.gait, duration, x=gait_start_x(params))
    )
    ctrl = _Lockstep(params, gait)
    run = run_loop(params, ctrl, duration)  # type: ignore[arg-type]
    assert "control_tick" in compile_seconds()  # the machine code ran
    assert ctrl.ticks == round(duration / params.control.period_s) + 1 or run.fell
    assert ctrl.ticks > 500
    assert ctrl.max_diff <= TOL, f"valve commands differ by {ctrl.max_diff:g}"
    assert ctrl.max_ref_diff <= TOL, f"references differ by {ctrl.max_ref_diff:g}"


def test_the_tick_follows_a_gait_grid_that_grows() -> None:
    """A reaction step late in a short plan makes the gait grid grow (its arrays are new): the
    compiled tick, which reads them through its frame, follows them (the Python tick's commands)."""
    params = _pushed(Params())
    gait = Gait.standing(params.gait, 6.0, x=gait_start_x(params))
    ctrl = _Lockstep(params, gait)
    n0 = ctrl.fast.feet_grid.n
    run_loop(params, ctrl, 6.0)  # type: ignore[arg-type]
    assert ctrl.fast.feet_grid.n > n0
    assert ctrl.max_diff <= TOL, f"valve commands differ by {ctrl.max_diff:g}"
    assert ctrl.max_ref_diff <= TOL, f"references differ by {ctrl.max_ref_diff:g}"


@pytest.mark.parametrize("mount", ["boom", "free"])
def test_a_run_ends_the_same_with_either_tick(mount: str) -> None:
    params = _pushed(Params().with_overrides(robot={"mount": mount}))
    gait = _walk_gait(params)
    runs = [
        run_closed_loop(params.with_overrides(control={"compiled": c}), params, gait, 8.0)
        for c in (True, False)
    ]
    a, b = runs
    assert (a.fell, a.fall_reason, a.log.data.shape) == (b.fell, b.fall_reason, b.log.data.shape)
    assert np.array_equal(np.isnan(a.log.data), np.isnan(b.log.data))
    np.testing.assert_allclose(a.log.data, b.log.data, rtol=0.0, atol=1e-6)


def test_the_kernel_run_as_python_is_the_same_function(monkeypatch: pytest.MonkeyPatch) -> None:
    """``control_tick.py_func`` (the kernel's source run by the interpreter, ctypes for the C calls)
    gives the machine code's commands: the source, not only the compiled code, is the tick."""
    params = Params().with_overrides(robot={"mount": "free"})
    gait = _walk_gait(params)
    fast = _Lockstep(params, gait)
    run_loop(params, fast, 0.6)  # type: ignore[arg-type]
    monkeypatch.setattr(tick, "control_tick", tick.control_tick.py_func)  # type: ignore[attr-defined]
    slow = _Lockstep(params, gait)
    run_loop(params, slow, 0.6)  # type: ignore[arg-type]
    assert slow.ticks == fast.ticks > 100
    assert slow.max_diff <= TOL
    np.testing.assert_allclose(slow.fast.reference, fast.fast.reference, rtol=0.0, atol=1e-12)


def test_an_unreachable_foot_target_raises_the_python_ticks_error() -> None:
    params = Params()
    gait = _walk_gait(params)
    errors = []
    for compiled in (True, False):
        p = params.with_overrides(control={"compiled": compiled})
        ctrl = WalkingController(p, gait)
        from aquawalk.sim import Simulator

        sim = Simulator(p, n_steps=1, log_every=0, copy_readings=False)
        r = sim.reset()
        ctrl.reset(r, com_x=float(sim.data.qpos[0]) + 0.6)  # the CoM far ahead of the feet
        with pytest.raises(WorkspaceError) as info:
            ctrl.step(r)
        errors.append(str(info.value))
    assert errors[0] == errors[1]


def test_numba_disabled_runs_the_kernel_as_python() -> None:
    """``NUMBA_DISABLE_JIT=1`` (for a debugger): the compiled tick's source runs as Python, its C
    calls through ctypes, and the run's log is the Python tick's."""
    code = (
        "import hashlib\n"
        "from aquawalk.params import Params\n"
        "from aquawalk.experiments.runner import run_closed_loop\n"
        "from aquawalk.planning.gait import Gait\n"
        "p = Params().with_overrides(robot={'mount': MOUNT}, control={'compiled': COMPILED})\n"
        "g = Gait.from_params(p.gait, start_x=0.5 * (p.robot.leg.toe - p.robot.leg.heel))\n"
        "r = run_closed_loop(p, p, g, 0.4)\n"
        "print(hashlib.sha256(r.log.data.tobytes()).hexdigest())\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    digests = []
    for compiled in (True, False):
        src = code.replace("MOUNT", "'free'").replace("COMPILED", str(compiled))
        out = subprocess.run([sys.executable, "-c", src], env=env, capture_output=True, text=True, check=True)
        assert out.stderr == ""
        digests.append(out.stdout.strip())
    assert len(digests[0]) == 64 and digests[0] == digests[1]
