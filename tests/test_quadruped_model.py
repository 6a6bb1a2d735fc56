"""The built-in quadruped twin (docs/quadruped.md): its model compiles and carries its water; in
water it weighs (m - rho V) g, sinks with its net weight over its apparent mass, and, released
rolled, rights itself because its centre of buoyancy is above its centre of mass (and does not
when the float is slung below)."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from aquawalk import water
from aquawalk.cli.main import main
from aquawalk.errors import ParameterError
from aquawalk.params import Params
from aquawalk.quadruped import design
from aquawalk.quadruped import model as qm

#: the legs held straight down: the robot is symmetric front to back and side to side
STRAIGHT = {name: 0.0 for name in qm.joint_names()}


def _released(params: Params, roll_deg: float = 0.0) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The robot 10 m above the floor (the water uniform: no surface), legs held straight, at rest."""
    m = qm.compile_model(params, held=STRAIGHT)
    d = mujoco.MjData(m)
    d.qpos[2] = 10.0
    a = math.radians(roll_deg)
    d.qpos[3:7] = (math.cos(a / 2), math.sin(a / 2), 0.0, 0.0)
    assert water.attach(m, d)
    mujoco.mj_forward(m, d)
    return m, d


def _roll_deg(d: mujoco.MjData) -> float:
    w, x, y, z = d.qpos[3:7]
    return math.degrees(math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))


def test_the_model_compiles_with_its_joints_motors_sensors_and_water() -> None:
    p = Params()
    m = qm.compile_model(p)
    assert m.njnt == 4 + 12 and m.nu == 12
    a = p.quadruped.actuator
    for name in qm.joint_names():
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        t = {"abduction": a.abduction_max_torque, "hip": a.hip_max_torque, "knee": a.knee_max_torque}[
            name.split("_", 1)[1]
        ]
        assert tuple(m.actuator_forcerange[i]) == (-t, t)
    for sensor in (
        "imu_quat",
        "imu_gyro",
        "imu_accel",
        "flow_sensor_velocity",
        "fl_knee_pos",
        "hr_foot_touch",
    ):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, sensor) >= 0
    w = water.read_water(m)
    assert w is not None and set(w.names) == {"trunk"} | {
        f"{k}_{b}" for k in design.LEGS for b in ("hip", "thigh", "shank")
    }
    # standing keyframe: the feet on the floor
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "fl_foot")
    assert d.geom_xpos[foot][2] == pytest.approx(p.quadruped.leg.foot_radius, abs=1e-9)


def test_its_net_weight_in_water_is_its_mass_less_the_displaced_water() -> None:
    p = Params()
    q, leg, rho, g = p.quadruped, p.quadruped.leg, p.fluid.density, p.fluid.gravity
    # by hand from the parameters: dry masses and sealed volumes
    v_float = q.float_length * q.float_width * q.float_thickness
    mass = q.hull_mass + q.float_density * v_float + 4 * (leg.hip_link_mass + leg.thigh_mass + leg.shank_mass)
    volume = q.hull_length * q.hull_width * q.hull_height + v_float
    volume += (
        4
        * math.pi
        * (
            leg.hip_link_radius**2 * leg.hip_link_length
            + leg.thigh_radius**2 * leg.thigh_length
            + leg.shank_radius**2 * leg.shank_length
            + 4.0 / 3.0 * leg.foot_radius**3
        )
    )
    expected = (mass - rho * volume) * g
    _m, d = _released(p)
    net = d.qfrc_bias[2] - d.qfrc_passive[2]  # at rest: gravity less gravcomp (the water's drag is 0)
    assert net == pytest.approx(expected, rel=0.01)
    assert 0.2 < net / (mass * g) < 0.4  # the design's band


def test_a_passive_quadruped_sinks_at_its_net_weight_over_its_apparent_mass() -> None:
    p = Params()
    s = design.summary(p)
    m, d = _released(p)
    assert d.qacc[2] == pytest.approx(-s.net_weight_n / s.apparent_mass_z_kg, rel=0.01)
    # terminal speed: the vertical drag of the box bodies (a cylinder along z has no axial drag)
    lin = quad = 0.0
    for b in qm.water_bodies(p).values():
        if b["kind"] == 0.0:
            lin += b["linear"][2]  # type: ignore[index]
            quad += b["quadratic"][2]  # type: ignore[index]
    v_t = (-lin + math.sqrt(lin * lin + 4 * quad * s.net_weight_n)) / (2 * quad)
    mujoco.mj_step(m, d, nstep=8000)
    water.raise_pending()
    assert -d.qvel[2] == pytest.approx(v_t, rel=0.01)
    assert d.qpos[2] > 1.0  # still in open water


def test_released_rolled_it_rights_itself_with_its_buoyancy_above_its_centre_of_mass() -> None:
    m, d = _released(Params(), roll_deg=30.0)
    lever = qm.buoyancy_lever(m, d)
    assert lever[2] > 0.02
    rolls = []
    for _ in range(80):
        mujoco.mj_step(m, d, nstep=100)
        rolls.append(_roll_deg(d))
    water.raise_pending()
    assert max(abs(r) for r in rolls[40:]) < 3.0  # from 4 s to 8 s within 3 degrees of level


def test_with_the_float_slung_below_it_does_not_right_itself() -> None:
    p = Params().with_overrides(quadruped={"float_elevation": -0.3})
    m, d = _released(p, roll_deg=30.0)
    assert qm.buoyancy_lever(m, d)[2] < 0.0
    rolls = []
    for _ in range(80):
        mujoco.mj_step(m, d, nstep=100)
        rolls.append(_roll_deg(d))
    water.raise_pending()
    assert min(abs(r) for r in rolls[40:]) > 30.0


def test_model_command_writes_the_watered_quadruped(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["model", "--robot", "quadruped", "--out", str(tmp_path / "q")]) == 0
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "q" / "scene.xml"))
    assert m.nu == 12 and water.read_water(m) is not None
    bad = tmp_path / "bad.toml"
    bad.write_text("[quadruped]\nhull_mass = -1.0\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["model", "--robot", "quadruped", "--params", str(bad), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "quadruped.hull_mass" in err[0] and "-1" in err[0]


def test_the_biped_builders_refuse_the_quadruped() -> None:
    from aquawalk.sim.model import compile_model

    with pytest.raises(ParameterError, match=r"robot\.model"):
        compile_model(Params().with_overrides(robot={"model": "quadruped"}))
    assert np.isfinite(qm.standing_height(Params()))
