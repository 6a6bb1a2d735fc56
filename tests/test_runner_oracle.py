"""The run loop (raw buffers a tick, columns derived a block at a time) against the per-row loop it
replaced (tests/_runner_oracle.py): the whole log (NaN where NaN, the sign of every zero), the
energy rows and every outcome field equal bit for bit, on both mounts, walking, in the paper's
pushes, with thrust, in each kind of fall, interrupted, and for a run shorter than three rows.
The blocks are made small so that every run crosses block edges and ends inside a block."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from _pushes import one_push
from _runner_oracle import run_loop as oracle_run_loop
from aquawalk.control.controller import REFERENCE_COLUMNS, WalkingController
from aquawalk.experiments import runner, truth
from aquawalk.experiments.recover import with_default_pushes
from aquawalk.experiments.speed import with_thrust
from aquawalk.experiments.walk import gait_start_x, walking_gait
from aquawalk.params import Params
from aquawalk.planning.gait import Gait

BOOM = Params()
FREE = dataclasses.replace(BOOM, robot=dataclasses.replace(BOOM.robot, mount="free"))
OUTCOME = ("fell", "fall_reason", "fall_message", "duration_s", "physics_steps", "max_foot_slip_m")


class Fixed:
    """A stand-in controller (a LoopController): fixed valve commands; its references are NaN
    (unknown), or, with ``bad_at_s``, known and zero until they turn ``bad`` at that time."""

    def __init__(self, u: list[float], bad_at_s: float | None = None, bad: float = np.nan) -> None:
        self.period = BOOM.control.period_s
        self.u = np.array(u)
        self.bad_at_s, self.bad = bad_at_s, bad
        self.references_known = bad_at_s is not None
        self.reference = (
            np.zeros(len(REFERENCE_COLUMNS))
            if self.references_known
            else np.full(len(REFERENCE_COLUMNS), np.nan)
        )
        self.thrust_command = None

    def reset(self, readings: Any, com_x: float = 0.0) -> None:
        pass

    def step(self, r: Any) -> np.ndarray:
        if self.bad_at_s is not None and r.t >= self.bad_at_s:
            self.reference[3] = self.bad
        return self.u


def _walker(params: Params, duration_s: float) -> Callable[[], WalkingController]:
    return lambda: WalkingController(params, walking_gait(params, duration_s))


def _stander(params: Params, duration_s: float) -> Callable[[], WalkingController]:
    return lambda: WalkingController(params, Gait.standing(params.gait, duration_s, x=gait_start_x(params)))


def _outcome(params: Params, **kw: float) -> Params:
    return dataclasses.replace(params, outcome=dataclasses.replace(params.outcome, **kw))


PUSHES = with_default_pushes(BOOM)
FREE_PUSHES = with_default_pushes(FREE)
THRUST = with_thrust(BOOM, True)
ROLL = _outcome(FREE, foot_roll_rad=0.01, foot_roll_s=0.01)
SLIP = one_push(-0.5, 0.5)
PLAIN = BOOM.with_overrides(control={"compiled": False})

CASES: dict[str, tuple[Params, Callable[[], Any], float, str | None]] = {
    "boom walk": (BOOM, _walker(BOOM, 3.0), 3.0, None),
    "free walk": (FREE, _walker(FREE, 3.0), 3.0, None),
    "boom, the paper's pushes": (PUSHES, _stander(PUSHES, 6.0), 6.0, None),
    "free, the paper's pushes": (FREE_PUSHES, _stander(FREE_PUSHES, 4.0), 4.0, "tipped"),
    "thrust walk": (THRUST, _walker(THRUST, 2.0), 2.0, None),
    "slip": (SLIP, _stander(SLIP, 2.0), 2.0, "slip"),
    "foot_rolled": (ROLL, _walker(ROLL, 2.0), 2.0, "foot_rolled"),
    "sank": (BOOM, lambda: Fixed([-1.0] * 4), 1.0, "sank"),
    "force": (BOOM, lambda: Fixed([1.0] * 4), 2.0, "force"),
    "diverged, NaN": (BOOM, lambda: Fixed([0.0] * 4, 0.3), 1.0, "diverged"),
    "diverged, infinite": (BOOM, lambda: Fixed([0.0] * 4, 0.3, np.inf), 1.0, "diverged"),
    "two rows": (BOOM, _walker(BOOM, 1.0), 0.004, None),
    # the run loop's kernels run as plain Python (with the Python tick and step)
    "boom walk, plain Python": (PLAIN, _walker(PLAIN, 2.0), 2.0, None),
    "free, the paper's pushes, plain Python": (
        FREE_PUSHES.with_overrides(control={"compiled": False}),
        _stander(FREE_PUSHES.with_overrides(control={"compiled": False}), 4.0),
        4.0,
        "tipped",
    ),
}


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return (
        a.shape == b.shape
        and np.array_equal(a, b, equal_nan=True)
        and bool(np.array_equal(np.signbit(a), np.signbit(b)))
    )


@pytest.mark.parametrize("name", list(CASES))
def test_run_loop_equals_the_per_row_loop(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    params, make_ctrl, duration, reason = CASES[name]
    monkeypatch.setattr(truth, "BLOCK_ROWS", 64)
    new = runner.run_loop(params, make_ctrl(), duration)
    old = oracle_run_loop(params, make_ctrl(), duration)
    assert new.fall_reason == reason, new.fall_message
    for field in OUTCOME:
        assert getattr(new, field) == getattr(old, field), field
    assert new.log.columns == old.log.columns
    assert _same(new.log.data, old.log.data)
    assert new.energy is not None and old.energy is not None
    assert _same(new.energy, old.energy)


def test_an_interrupted_run_keeps_the_same_rows(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(truth, "BLOCK_ROWS", 64)

    def stop(t: float) -> None:
        if t >= 1.0:
            raise KeyboardInterrupt

    runs = [
        loop(FREE, _walker(FREE, 3.0)(), 3.0, progress=stop) for loop in (runner.run_loop, oracle_run_loop)
    ]
    new, old = runs
    assert new.interrupted and old.interrupted
    assert new.log.data.shape[0] > 64
    assert _same(new.log.data, old.log.data)
    for field in OUTCOME:
        assert getattr(new, field) == getattr(old, field), field


def test_the_tick_kernel_is_compiled_once() -> None:
    """Ticks with no, one and several contacts, on both mounts, share one machine code (a second
    compile in the middle of a run would cost seconds)."""
    from aquawalk.experiments import truth_kernel

    runner.run_loop(BOOM, Fixed([-1.0] * 4), 1.0)  # sinks: contacts come and go
    runner.run_loop(FREE, _walker(FREE, 1.0)(), 1.0)
    machine = truth_kernel.capture_tick.machine()  # type: ignore[attr-defined]
    assert len(machine.signatures) == 1


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize(("lift_m", "tilt_rad", "contacts"), [(0.0, 0.0, 4), (0.05, 0.05, 1), (0.05, 0.2, 0)])
def test_a_captured_tick_derives_the_per_row_values(
    compiled: bool, lift_m: float, tilt_rad: float, contacts: int
) -> None:
    """A tick captured by the kernel (compiled, or run as plain Python) and derived gives the
    per-row path's columns, with four, one and no contacts (foot 2 lifted by ``lift_m``, leg 1
    tilted by ``tilt_rad``: its heel alone, then nothing, on the floor; the trunk 2 mm down)."""
    import mujoco

    from aquawalk.sim import Simulator

    params = BOOM.with_overrides(control={"compiled": compiled})
    sim = Simulator(params, n_steps=1, log_every=0, copy_readings=False)
    r = sim.reset()
    m, d = sim.model, sim.data
    d.qpos[sim.joint_names.index("L2")] -= lift_m
    d.qpos[sim.joint_names.index("Q1")] += tilt_rad
    d.qpos[1] -= 0.002  # the soles pressed into the floor: the contacts carry load
    mujoco.mj_forward(m, d)
    assert d.ncon == contacts
    rec = truth.TruthRecorder(sim, params, len(REFERENCE_COLUMNS), 4)
    stance = (REFERENCE_COLUMNS.index("foot_1_stance"), REFERENCE_COLUMNS.index("foot_2_stance"))
    watch = runner._TickWatch(sim, rec, params, np.full(4, 1e9), True, stance)
    ref = np.arange(len(REFERENCE_COLUMNS), dtype=float)
    assert watch.capture(2, r, ref, False) in (0, 1)  # (ok, or sank: the checks are not the point)
    rows = np.full((3, len(runner.LOG_COLUMNS)), np.nan)
    rec.derive(rows, np.zeros((3, 4)), 3)
    row = np.full(len(runner.LOG_COLUMNS), np.nan)
    rec.fill_row(row, r)
    row[len(runner.TRUTH_COLUMNS) :] = ref
    keep = [k for k, c in enumerate(runner.LOG_COLUMNS) if c != "uzmp_true"]
    assert _same(rows[2, keep], row[keep])
    assert (contacts == 0) == bool(np.isnan(row[runner.LOG_COLUMNS.index("cop_contact_x")]))
