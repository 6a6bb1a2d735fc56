"""The compiled simulator step (sim/step_kernel.py) against the Python step, its oracle.

Two twins are stepped with the same commands: the compiled one (``Simulator(compiled=True)``)
steers the closed loop, the Python one follows along. Their readings, MuJoCo state, fluid forces
and sensor state must be equal bit for bit after every controller period (both mounts, walks
under the paper's pushes, with and without thrusters); divergence raises the same error.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco
import numpy as np
import pytest

from aquawalk import compiled as kernels
from aquawalk.compiled import compile_seconds
from aquawalk.control.controller import WalkingController
from aquawalk.errors import SimulationError
from aquawalk.experiments import runner
from aquawalk.interface import Readings
from aquawalk.params import Params
from aquawalk.planning.gait import Gait
from aquawalk.sim import Simulator, step_kernel
from aquawalk.sim.current import paper_pushes


def _same(a: Any, b: Any) -> bool:
    return bool(np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True))


def _contact_cop_x(sim: Simulator) -> tuple[float, float]:
    """The centre of pressure of the floor's contacts with the feet, written plainly (the oracle of
    :meth:`Simulator.contact_cop_x`)."""
    m, d = sim.model, sim.data
    feet = {sim.foot_body(0), sim.foot_body(1)}
    f6 = np.zeros(6)
    num = den = 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        if sim._floor not in (c.geom1, c.geom2):
            continue
        other = c.geom2 if c.geom1 == sim._floor else c.geom1
        if int(m.geom_bodyid[other]) in feet:
            mujoco.mj_contactForce(m, d, i, f6)
            num += float(f6[0]) * float(c.pos[0])
            den += float(f6[0])
    return (num / den if den > 0 else math.nan), den


def _assert_twins_equal(fast: Simulator, slow: Simulator, ra: Readings, rb: Readings, where: str) -> None:
    for name, x, y in zip(Readings.layout.names, ra.current(), rb.current(), strict=True):
        assert _same(x, y), f"{where}: reading {name} differs: {x!r} != {y!r}"
    for name in ("qpos", "qvel", "qacc", "act", "ctrl", "xfrc_applied", "sensordata"):
        assert _same(getattr(fast.data, name), getattr(slow.data, name)), f"{where}: data.{name} differs"
    assert fast.data.time == slow.data.time
    assert _same(fast.sensor.state, slow.sensor.state), f"{where}: the fluid sensor's state differs"
    assert _same(fast.fluid.trunk_force, slow.fluid.trunk_force), f"{where}: the trunk's fluid force differs"
    cop = fast.contact_cop_x()
    assert _same(cop, slow.contact_cop_x()) and _same(cop, _contact_cop_x(slow)), f"{where}: {cop}"


class _LockstepSim:
    """The compiled twin, which the loop drives; a Python twin given the same commands and compared."""

    steps = 0

    def __init__(self, params: Params, *args: Any, **kwargs: Any) -> None:
        self.fast = Simulator(params, *args, compiled=True, **kwargs)
        self.slow = Simulator(params, *args, compiled=False, **kwargs)
        _LockstepSim.last = self

    def __getattr__(self, name: str) -> Any:
        return getattr(self.fast, name)

    def reset(self, *args: Any, **kwargs: Any) -> Readings:
        ra, rb = self.fast.reset(*args, **kwargs), self.slow.reset(*args, **kwargs)
        _assert_twins_equal(self.fast, self.slow, ra, rb, "reset")
        return ra

    def step(self, u: Any, substeps: int = 1) -> Readings:
        self.slow.data.ctrl[:] = self.fast.data.ctrl  # the thrusters' commands, set by the loop
        self.slow.fluid.external_trunk_force[:] = self.fast.fluid.external_trunk_force
        ra = self.fast.step(u, substeps)
        rb = self.slow.step(u, substeps)
        _LockstepSim.steps += 1
        _assert_twins_equal(self.fast, self.slow, ra, rb, f"t = {self.fast.time:.3f} s")
        return ra


def _walk_gait(params: Params) -> Gait:
    leg = params.robot.leg
    return Gait.from_params(params.gait, start_x=0.5 * (leg.toe - leg.heel))


def _pushed(params: Params) -> Params:
    return dataclasses.replace(params, current=paper_pushes(params.current))


FREE = {"robot": {"mount": "free"}}
THRUST = {"thrust": {"enabled": True}}
#: 12 s walks (the free mount falls in the first push, after 2-3 s: compared up to the fall)
CASES = {
    "boom-pushes": _pushed(Params()),
    "boom-thrust-pushes": _pushed(Params().with_overrides(**THRUST)),
    "free": Params().with_overrides(**FREE),
    "free-pushes": _pushed(Params().with_overrides(**FREE)),
    "free-thrust-pushes": _pushed(Params().with_overrides(**FREE, **THRUST)),
}


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_step_gives_the_python_steps_readings_and_state(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    params = CASES[name]
    duration = 12.0
    monkeypatch.setattr(runner, "Simulator", _LockstepSim)
    _LockstepSim.steps = 0
    run = runner.run_loop(params, WalkingController(params, _walk_gait(params)), duration)
    assert "sim_step" in compile_seconds()  # the machine code ran
    assert _LockstepSim.last.fast.current.is_constant == (name == "free")
    assert _LockstepSim.steps == round(duration / params.control.period_s) or (
        run.fell and name.startswith("free-")
    )
    assert _LockstepSim.steps > 500


@pytest.mark.parametrize("substeps", [1, 3])
@pytest.mark.parametrize("mount", ["boom", "free"])
def test_unread_readings_log_and_truth_match(mount: str, substeps: int) -> None:
    """Readings read only now and then (the lazy fill's draws of the upstream sensor and the extra
    sensors' noise), the log every step, the ground truth: as the Python step gives them."""
    params = _pushed(Params().with_overrides(robot={"mount": mount}))
    sims = [
        Simulator(params, seed=4, n_steps=3000, log_every=1, copy_readings=False, compiled=c)
        for c in (True, False)
    ]
    u = sims[0].holding_command()
    u[0] = 0.2
    for k in range(2500 // substeps):
        ra, rb = (s.step(u, substeps) for s in sims)
        if k % 7 == 0:
            _assert_twins_equal(*sims, ra, rb, f"call {k}")
    assert _same(sims[0].log.data, sims[1].log.data)
    ta, tb = sims[0].truth(), sims[1].truth()
    for f in dataclasses.fields(ta):
        assert _same(getattr(ta, f.name), getattr(tb, f.name)), f.name


@pytest.mark.parametrize("substeps", [1, 4])
def test_divergence_raises_the_python_steps_error(substeps: int) -> None:
    errors = []
    for compiled in (True, False):
        sim = Simulator(Params(), n_steps=10, compiled=compiled)
        sim.set_external_force((1e6, 0.0, 0.0))
        with pytest.raises(SimulationError) as info:
            sim.run(np.zeros(4), 1000, substeps=substeps)
        errors.append((str(info.value), info.value.time_s, info.value.state, sim.time, sim._noise_k))
    assert errors[0] == errors[1]


def test_the_kernel_run_as_python_is_the_same_function(monkeypatch: pytest.MonkeyPatch) -> None:
    """``sim_step.py_func`` (the kernel's source run by the interpreter, ctypes for ``mj_step``)
    gives the machine code's numbers: the source, not only the compiled code, is the step."""
    params = _pushed(Params().with_overrides(robot={"mount": "free"}))
    fast = Simulator(params, seed=1, copy_readings=False)
    monkeypatch.setattr(step_kernel, "sim_step", step_kernel.sim_step.py_func)  # type: ignore[attr-defined]
    slow = Simulator(params, seed=1, copy_readings=False)
    assert fast.compiled and slow.compiled
    u = fast.holding_command()
    for k in range(300):
        ra, rb = fast.step(u, 4), slow.step(u, 4)
        _assert_twins_equal(fast, slow, ra, rb, f"call {k}")


def test_the_step_is_compiled_when_the_simulator_is_built() -> None:
    """The machine code is ready before the first step (a watchdog-bound first period)."""
    Simulator(Params(), n_steps=1, log_every=0)
    assert "sim_step" in compile_seconds()
    assert not Simulator(Params().with_overrides(control={"compiled": False}), n_steps=1).compiled


def test_the_cache_stamp_covers_the_helpers_the_kernel_calls_only() -> None:
    """The stamp of a cached kernel covers the modules of the helpers it calls, not every helper
    the process happens to have imported (else processes that import different parts of aquawalk
    would recompile it in turn)."""
    kernel = step_kernel.sim_step.py_func  # type: ignore[attr-defined]
    before = kernels._helpers_digest(kernel)
    import aquawalk.control.tick  # noqa: F401  (registers the controller's helpers)

    @kernels.jitable
    def unrelated(x: float) -> float:
        return x

    assert kernels._helpers_digest(kernel) == before
    used = {h.__name__ for h in kernels._used_helpers(kernel)}
    assert used == {"step_body", "boom_fluid_forces", "free_fluid_forces", "sensor_advance"}
