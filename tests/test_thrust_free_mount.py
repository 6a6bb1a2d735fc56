"""Thrust on the free mount: the thrusters pitch with the trunk, the plan's thrust is in world axes."""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np
import pytest

from aquawalk.control.thrust import ThrustControl, make_thrust_control
from aquawalk.experiments.speed import speed_gait, with_thrust
from aquawalk.experiments.walk import run_walk
from aquawalk.params import Params


class _Plan:
    """The two numbers of a thrust plan that ThrustControl reads (constant: no lead)."""

    dt = 0.004

    def __init__(self, tx: float, tz: float) -> None:
        self.thrust_xz = np.array([tx, tz])
        self.thrust_next_xz = self.thrust_xz.copy()


def _settled(pitch: float, plan: tuple[float, float]) -> ThrustControl:
    p = Params().with_overrides(thrust={"enabled": True})
    ctl = ThrustControl(p, cast(Any, _Plan(*plan)), p.control.period_s)
    for _ in range(2000):  # 8 s: many time constants of the thrusters' lag
        ctl.step(pitch)
    return ctl


def test_a_pitched_trunk_gets_commands_in_its_own_frame_and_the_world_thrust_it_asked_for() -> None:
    plan = (20.0, -5.0)  # N, world: forward and pressing down
    level = _settled(0.0, plan)
    np.testing.assert_allclose(level.command, [20.0, 5.0])  # one thruster along x, one pointing down
    np.testing.assert_allclose(level.force_xz, plan, atol=1e-9)
    th = -0.2  # rad, the top leaning back (as the free mount walks fast)
    tilted = _settled(th, plan)
    c, s = math.cos(th), math.sin(th)
    trunk = (c * plan[0] - s * plan[1], s * plan[0] + c * plan[1])
    np.testing.assert_allclose(tilted.command, [trunk[0], -trunk[1]])
    assert not np.allclose(tilted.command, level.command, atol=1.0)
    # the estimate, turned back into the world, is the plan's thrust
    np.testing.assert_allclose(tilted.force_xz, plan, atol=1e-9)


def test_the_free_mount_plans_with_the_drag_and_walks_slowly_with_thrust_on() -> None:
    """The drag-free plan (plan_drag_compensated, the boom's) tipped the free robot with no thrust used."""
    boom = Params().with_overrides(thrust={"enabled": True})
    free = boom.with_overrides(robot={"mount": "free"})
    gain = {}
    for name, p in (("boom", boom), ("free", free)):
        planner, _ = make_thrust_control(p, "mpc", "full", p.mpc.dt)
        gain[name] = float(planner.model.C[1])  # the Uzmp's velocity gain (Eq 9): the drag's
    assert gain["boom"] == 0.0 and gain["free"] < 0.0


@pytest.mark.slow
def test_a_slow_walk_on_the_free_mount_with_thrust_on_stays_up() -> None:
    p = with_thrust(speed_gait(Params().with_overrides(robot={"mount": "free"}), 0.1), True)
    out = run_walk(p, duration_s=8.0)
    assert not out.run.fell and out.run.max_foot_slip_m < 0.25 * p.outcome.slip_m
    speed = out.to_json_dict()["steady_stepping_speed_mps"]
    assert speed is not None and speed > 0.05
