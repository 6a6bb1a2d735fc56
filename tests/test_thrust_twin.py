"""Thrusters on the twin (sim/thrusters.py): MJCF only when on, lag, and the CoP they move."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from aquawalk.hydro import UnderwaterPendulum
from aquawalk.hydro.thrust import ThrustPendulum
from aquawalk.params import Params
from aquawalk.robot import standing_leg_length
from aquawalk.sim.model import robot_xml, scene_xml
from aquawalk.sim.simulator import Simulator
from aquawalk.sim.thrusters import allocate, electrical_power_w

ON = Params().with_overrides(thrust={"enabled": True})


def test_thrusters_only_in_the_mjcf_when_on() -> None:
    assert "thruster" not in robot_xml(Params())
    xml = robot_xml(ON)
    assert xml.count('<general name="thruster') == 2 and xml.count('<site name="thruster') == 2
    assert 'ctrlrange="-29 36"' in xml and 'dyntype="filter" dynprm="0.15"' in xml


def test_zero_thrust_twin_is_bit_for_bit_the_same() -> None:
    runs = []
    for p in (Params(), ON):
        sim = Simulator(p, seed=3, n_steps=400)
        u = sim.holding_command() + np.array([0.05, -0.05, 0.02, 0.0])
        sim.run(u, 300, substeps=4)
        runs.append((sim.data.qpos.copy(), sim.data.qvel.copy(), sim.log.data.copy()))
    for a, b in zip(runs[0], runs[1], strict=True):
        assert np.array_equal(a, b)


def test_thrust_lag_and_power() -> None:
    sim = Simulator(ON, n_steps=10)
    bank = sim.thrusters
    assert bank is not None
    bank.set_command(allocate(ON, (20.0, -10.0)))  # forward, and pressing down
    tau = ON.robot.thrusters.time_constant_s[0]
    sim.run(sim.holding_command(), round(tau / sim.dt))
    frac = bank.force_trunk_frame() / np.array([20.0, -10.0])
    np.testing.assert_allclose(frac, 1.0 - np.exp(-1.0), rtol=0.02)
    t = bank.thrust()
    assert bank.power_w() == pytest.approx(0.93 * float(np.sum(np.abs(t) ** 1.5)))
    assert electrical_power_w(ON, [36.0, 0.0]) == pytest.approx(0.93 * 36.0**1.5)
    # commands are clamped to the thruster's limits: 29 N reverse
    np.testing.assert_allclose(allocate(ON, (-100.0, 0.0)), [-29.0, 0.0])


def _standing_cop(tx: float, tz: float) -> tuple[float, float, float]:
    """The twin standing rigid (legs locked) with its pitch freed, 3-4 s into a constant thrust.

    Returns (CoP from MuJoCo's contact forces, net-weight centroid x, trunk x), m.
    """
    lo = standing_leg_length(ON)
    xml = robot_xml(ON, locked={"Q1": 0.0, "Q2": 0.0, "L1": lo, "L2": lo})
    # pitch freed (damped, so that it settles: statics are unchanged)
    hinge = '<joint name="pitch" type="hinge" axis="0 1 0" limited="false" damping="5"/>\n      '
    xml = xml.replace('<joint name="z" type="slide"', hinge + '<joint name="z" type="slide"', 1)
    m = mujoco.MjModel.from_xml_string(scene_xml(ON), {"robot.xml": xml.encode()})
    d = mujoco.MjData(m)

    def q(name: str) -> int:
        return int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)])

    d.qpos[q("z")] = ON.body.com_height
    d.qpos[q("L1")] = d.qpos[q("L2")] = lo
    cmd = allocate(ON, (tx, tz))
    d.ctrl[4:6] = cmd
    d.act[4:6] = cmd
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    f6 = np.zeros(6)
    num = den = 0.0
    for k in range(4000):
        mujoco.mj_step(m, d)
        if k < 3000:
            continue
        for i in range(d.ncon):  # the last second, averaged
            c = d.contact[i]
            mujoco.mj_contactForce(m, d, i, f6)
            fz = float((c.frame.reshape(3, 3).T @ f6[:3])[2]) * (1.0 if c.geom1 == floor else -1.0)
            num += fz * float(c.pos[0])
            den += fz
    net = m.body_mass * (1.0 - m.body_gravcomp)
    centroid = float(net @ d.xipos[:, 0] / net.sum())
    return num / den, centroid, float(d.xipos[1, 0])


@pytest.mark.parametrize(("tx", "tz"), [(1.5, 0.0), (1.5, -10.0), (-0.5, 5.0)])
def test_standing_cop_shift_matches_the_thrust_uzmp(tx: float, tz: float) -> None:
    """Eq 8 with thrust (its moment about the ground over the normal force) against MuJoCo.

    The whole robot stands rigid, so the model's constants are the whole robot's: its net weight
    (trunk, boom, legs) and the trunk's height for the thrust's arm.
    """
    g = ON.fluid.gravity
    m = mujoco.MjModel.from_xml_string(scene_xml(ON), {"robot.xml": robot_xml(ON).encode()})
    mass = float(m.body_mass.sum())
    weight = float((m.body_mass * (1.0 - m.body_gravcomp)).sum() * g)
    uip = UnderwaterPendulum(
        mass=mass,
        added_mass=0.0,
        com_height=ON.body.com_height,
        buoyancy_factor=weight / (mass * g),
        linear_damping=0.0,
        quadratic_damping=0.0,
        friction=ON.body.friction,
        gravity=g,
    )
    cop0, c0, _ = _standing_cop(0.0, 0.0)
    cop, c, trunk_x = _standing_cop(tx, tz)
    model = ThrustPendulum(uip, point_x_m=trunk_x - c)
    shift_model = float(model.uzmp(c, 0.0, 0.0, tx, tz)) - c0
    shift = cop - cop0
    assert abs(shift_model) > 0.005
    assert shift == pytest.approx(shift_model, rel=0.05)
