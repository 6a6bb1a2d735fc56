"""The MuJoCo twin: model generation, hydrodynamics, actuators, sensors, simulator API, sim-check."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest
from numpy.typing import NDArray

from aquawalk.cli.main import main
from aquawalk.errors import ParameterError, SimulationError
from aquawalk.params import CurrentParams, Params
from aquawalk.robot import (
    actuator_constants,
    foot_position,
    mass_properties,
    net_weight_n,
)
from aquawalk.sim import LOG_COLUMNS, CurrentField, Simulator, compile_model, hydrodynamics, write_model
from aquawalk.sim.actuators import cylinder_force, valve_command_for
from aquawalk.sim.checks import check_energy, run_checks
from aquawalk.sim.current import paper_pushes
from aquawalk.sim.hydrodynamics import body_coefficients
from aquawalk.sim.sensors import FluidVelocitySensor

VARIANTS = {
    "defaults": Params(),
    "terrestrial": Params().with_overrides(
        body={"buoyancy_factor": 1.0, "added_mass": 0.0, "linear_damping": 0.0, "quadratic_damping": 0.0},
        robot={
            "leg": {"buoyancy_factor": 1.0, "added_mass": 0.0, "drag_coefficient": 0.0},
            "boom": {"buoyancy_factor": 1.0, "added_mass": 0.0, "drag_coefficient": 0.0},
        },
    ),
    "heavy_short": Params().with_overrides(
        body={"mass": 6.0, "com_height": 0.6},
        robot={
            "height": 0.8,
            "trunk_added_mass_z_ratio": 0.5,
            "leg": {"min_length": 0.5, "lower_length": 0.5},
        },
    ),
}


def _locked(params: Params, x_free: bool = True) -> Simulator:
    lo = params.robot.leg.min_length
    locked = {"z": params.body.com_height, "Q1": 0.0, "Q2": 0.0, "L1": lo, "L2": lo}
    if not x_free:
        locked["x"] = 0.0
    sim = Simulator(params, n_steps=1, log_every=0, copy_readings=False, locked=locked)
    sim.reset({"L1": lo, "L2": lo}, hold=False)
    return sim


# --------------------------------------------------------------------------- model
@pytest.mark.parametrize("name", sorted(VARIANTS))

# the analytical geometry the model is held to (the references of the tests below)
def contact_points(angle_rad: float, length_m: float, heel_m: float, toe_m: float) -> NDArray[np.float64]:
    """Heel and toe points relative to the hip, shape (2, 2): rows heel, toe; columns dx, dz (m).

    The foot is perpendicular to the leg: its forward axis is ``(cos Q, sin Q)`` in (x, z).
    These are the points on the sole; the contact spheres sit one radius above them.
    """
    s, c = math.sin(angle_rad), math.cos(angle_rad)
    ax, az = length_m * s, -length_m * c
    return np.array([[ax - heel_m * c, az - heel_m * s], [ax + toe_m * c, az + toe_m * s]])


def leg_inverse_kinematics(dx_m: float, dz_m: float) -> tuple[float, float]:
    """``(Q, L)`` putting the sole at ``(dx, dz)`` from the hip (``dz < 0``: below it)."""
    return math.atan2(dx_m, -dz_m), math.hypot(dx_m, dz_m)


def leg_jacobian(angle_rad: float, length_m: float) -> NDArray[np.float64]:
    """``d(dx, dz)/d(Q, L)`` of :func:`foot_position`, shape (2, 2)."""
    s, c = math.sin(angle_rad), math.cos(angle_rad)
    return np.array([[length_m * c, s], [length_m * s, -c]])


def hip_moment_arm(params: Params, angle_rad: float) -> float:
    """Lever arm of the hip cylinder (m), exactly as in the MuJoCo model: torque = force x arm.

    The Fig 10 slider is a scotch yoke, arm ``r cos(Q)``; the model realises it as a MuJoCo
    slider-crank with a long connecting rod ``l`` (``robot.actuator.hip_rod_length``), whose arm is

        r cos Q + r^2 (1 - cos Q) sin Q / sqrt(l^2 - r^2 (1 - cos Q)^2)

    (within 0.5 % of ``r cos Q`` for |Q| <= 0.7 rad with the defaults). The rod speed is
    ``arm x Qdot``.
    """
    a = params.robot.actuator
    r, rod = a.hip_lever_arm, a.hip_rod_length
    s, c = math.sin(angle_rad), math.cos(angle_rad)
    return r * c + r * r * (1.0 - c) * s / math.sqrt(rod * rod - (r * (1.0 - c)) ** 2)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_every_model_compiles_and_steps_without_warning(name: str) -> None:
    sim = Simulator(VARIANTS[name], n_steps=500)
    u = sim.holding_command()
    for _ in range(500):
        sim.step(u)
    assert sim.warnings() == []
    assert np.all(np.isfinite(sim.data.qpos))


def test_model_files_load_in_mujoco_and_carry_the_names(tmp_path: Path) -> None:
    robot, scene = write_model(Params(), tmp_path)
    assert robot.name == "robot.xml" and scene.name == "scene.xml"
    assert '<include file="robot.xml"/>' in scene.read_text()
    assert "<default>" in robot.read_text()
    m = mujoco.MjModel.from_xml_path(str(scene))
    joints = [m.joint(i).name for i in range(m.njnt)]
    assert joints == ["x", "z", "Q1", "L1", "Q2", "L2"]
    assert [m.actuator(i).name for i in range(m.nu)] == ["Q1", "Q2", "L1", "L2"]
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_compile_model_is_pure_and_masses_follow_table_1() -> None:
    p = Params()
    m1, m2 = compile_model(p), compile_model(p)
    assert np.array_equal(m1.body_mass, m2.body_mass)
    mp = mass_properties(p)
    # Table 1: 4 + 4.2 + 0.5 + 0.079 + 2 (0.7 + 0.186) = 10.551 kg
    assert mp.apparent_mass_x_kg == pytest.approx(10.551, abs=1e-12)
    total_body = float(m1.body_mass.sum())
    assert total_body == pytest.approx(4.0 + 0.5 + 2 * (0.7 + 0.186), rel=1e-9)
    assert float(m1.dof_armature[0]) == pytest.approx(4.2 + 0.079)
    # net weight of each body is m g lambda (gravcomp = 1 - m lambda / (m + m'))
    net = m1.body_mass * (1.0 - m1.body_gravcomp) * 9.8
    assert float(net.sum()) == pytest.approx(net_weight_n(p), rel=1e-9)


def test_mj_inverse_on_the_compiled_model_gives_the_holding_forces() -> None:
    """The controller's use: its own model, mj_inverse (Eq 15) with the robot standing still."""
    sim = Simulator(Params())
    u = sim.holding_command()
    sim.run(u, 1500)
    m = compile_model(Params())
    d = mujoco.MjData(m)
    d.qpos[:] = sim.data.qpos
    d.qvel[:] = 0.0
    d.qacc[:] = 0.0
    mujoco.mj_inverse(m, d)
    # generalized forces the joints need to stand still: contact forces included by mj_inverse
    leg_force = actuator_constants(Params())["L1"].max_force_n * u[2]
    assert d.qfrc_inverse[3] == pytest.approx(leg_force, rel=0.02)
    assert d.qfrc_inverse[5] == pytest.approx(leg_force, rel=0.02)


# --------------------------------------------------------------------------- kinematics
def test_leg_kinematics_match_the_mujoco_model() -> None:
    p = Params()
    m = compile_model(p)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    heel = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "leg1_heel")
    toe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "leg1_toe")
    r = p.robot.leg.contact_radius
    for _ in range(5):
        q, ell = rng.uniform(-0.6, 0.6), rng.uniform(0.56, 0.84)
        d.qpos[:] = [0.0, 0.7, q, ell, 0.0, 0.7]
        mujoco.mj_kinematics(m, d)
        hip = np.array([0.0, 0.7])
        pts = contact_points(q, ell, p.robot.leg.heel, p.robot.leg.toe)
        normal_up = np.array([-math.sin(q), math.cos(q)])  # the foot's "up", towards the hip
        for site, row in ((heel, 0), (toe, 1)):
            expected = hip + pts[row] + r * normal_up
            assert d.site_xpos[site][[0, 2]] == pytest.approx(expected, abs=1e-9)
        dx, dz = foot_position(q, ell)
        assert leg_inverse_kinematics(dx, dz) == pytest.approx((q, ell), abs=1e-12)
    assert foot_position(0.3, 0.7)[0] > 0.0  # positive Q: foot forward


def test_leg_jacobian_matches_finite_differences() -> None:
    q, ell, h = 0.27, 0.68, 1e-6
    jac = leg_jacobian(q, ell)
    num = np.column_stack(
        [
            (np.array(foot_position(q + h, ell)) - foot_position(q - h, ell)) / (2 * h),
            (np.array(foot_position(q, ell + h)) - foot_position(q, ell - h)) / (2 * h),
        ]
    )
    assert jac == pytest.approx(num, abs=1e-8)


def test_hip_slider_moment_arm_is_r_cos_q() -> None:
    p = Params()
    m = compile_model(p)
    d = mujoco.MjData(m)
    for q in (-0.6, 0.0, 0.4):
        d.qpos[:] = [0.0, 0.7, q, 0.7, q, 0.7]
        mujoco.mj_forward(m, d)
        moment = np.zeros((m.nu, m.nv))
        mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
        assert moment[0, 2] == pytest.approx(hip_moment_arm(p, q), rel=1e-9)
        assert moment[0, 2] == pytest.approx(0.04 * math.cos(q), rel=5e-3)
        assert moment[0, 2] > 0.0  # positive force, positive Q


# --------------------------------------------------------------------------- current
def test_pulse_is_continuous_and_its_acceleration_is_the_derivative() -> None:
    field = CurrentField(paper_pushes())
    ts = np.arange(-0.5, 8.0, 0.001)
    v = np.array([field.velocity(t) for t in ts])
    a = np.array([field.acceleration(t) for t in ts])
    assert v[:, 0].min() == pytest.approx(-0.2, abs=1e-9)
    assert np.abs(np.diff(v[:, 0])).max() < 0.002  # no jump
    fd = np.gradient(v[:, 0], ts)
    assert np.abs(fd - a[:, 0])[5:-5].max() < 0.01
    assert field.velocity(7.0)[0] == 0.0 and field.velocity(-0.1)[0] == 0.0
    assert field.velocity(0.75)[0] == pytest.approx(-0.15)


def test_pulse_lists_must_match() -> None:
    with pytest.raises(ParameterError, match=r"current\.pulse_rise"):
        CurrentParams(pulse_start=(0.0,), pulse_rise=(), pulse_duration=(1.0,))
    with pytest.raises(ParameterError, match=r"current\.pulse_duration\[0\]"):
        dataclasses.replace(paper_pushes(), pulse_duration=(0.5, 1.5))


# --------------------------------------------------------------------------- hydrodynamics
def test_sim_check_quantities_match_their_expectations() -> None:
    # the required bound is 2 %; the twin does far better, and a bound that tight also catches a
    # body's added mass or buoyancy lost (one leg's added mass is 1.8 % of the total)
    for name in ("defaults", "heavy_short"):
        r = run_checks(VARIANTS[name])
        assert r.net_weight_n == pytest.approx(r.expected_net_weight_n, rel=1e-5)
        assert r.tow_drag_n == pytest.approx(r.expected_tow_drag_n, rel=1e-5)
        assert r.apparent_mass_x_kg == pytest.approx(r.expected_apparent_mass_x_kg, rel=1e-4)
        assert r.max_energy_gain_j <= 1e-6
        assert r.warnings == []
    # the hand-computed expectations with the defaults
    d = run_checks(Params())
    assert d.expected_net_weight_n == pytest.approx(9.8 * (4 * 0.7 + 0.5 * 0.7 + 2 * 0.7 * 0.7))
    assert d.expected_apparent_mass_x_kg == pytest.approx(10.551)
    trunk = 18.6 * 0.1 + 134.4 * 0.01
    assert d.expected_tow_drag_n > trunk


def test_energy_check_catches_a_fluid_that_adds_energy(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the paper's printed (anti-damping) sign the same check reports an energy gain."""
    original = hydrodynamics.water_bodies

    def flipped(params: Params) -> dict[str, dict[str, object]]:
        bodies = original(params)
        lin = bodies["trunk"]["linear"]
        assert isinstance(lin, tuple)
        bodies["trunk"]["linear"] = (-lin[0], lin[1], lin[2])
        bodies["trunk"]["quadratic"] = (0.0, 0.0, 0.0)
        return bodies

    monkeypatch.setattr(hydrodynamics, "water_bodies", flipped)
    gain, _ = check_energy(Params(), duration=1.0)
    assert gain > 0.01


def test_terminal_velocity_in_a_steady_current_matches_the_damping_law() -> None:
    """Trunk only (boom and legs without drag): F + (X_u + X_u|u| |w|) w = 0 with w = v_f - v."""
    p = Params().with_overrides(
        robot={"leg": {"drag_coefficient": 0.0}, "boom": {"drag_coefficient": 0.0}},
        current={"velocity": [0.05, 0.0, 0.0]},
    )
    sim = _locked(p)
    force = 2.0
    sim.set_external_force((force, 0.0, 0.0))
    sim.run(np.zeros(4), 8000)
    xu, xuu = 18.6, 134.4
    w = -(-xu + math.sqrt(xu * xu + 4 * xuu * force)) / (2 * xuu)  # w < 0: the robot outruns the current
    expected = 0.05 - w
    assert float(sim.data.qvel[0]) == pytest.approx(expected, rel=1e-3)
    assert float(sim.data.qacc[0]) == pytest.approx(0.0, abs=1e-4)


def test_whole_robot_drifts_with_the_current() -> None:
    """No external force: the locked robot ends up moving with the current (relative velocity 0)."""
    p = Params().with_overrides(current={"velocity": [-0.08, 0.0, 0.0]})
    sim = _locked(p)
    sim.run(np.zeros(4), 8000)
    assert float(sim.data.qvel[0]) == pytest.approx(-0.08, rel=5e-3)


def test_morison_inertia_makes_a_neutral_body_follow_an_accelerating_flow() -> None:
    """lambda -> 0, no damping: (m + m') a = (rho V + m') a_f with rho V = m, so a = a_f."""
    tiny = 1e-6
    p = Params().with_overrides(
        body={"buoyancy_factor": tiny, "linear_damping": 0.0, "quadratic_damping": 0.0},
        robot={
            "leg": {"buoyancy_factor": tiny, "drag_coefficient": 0.0},
            "boom": {"buoyancy_factor": tiny, "drag_coefficient": 0.0},
        },
        current={
            "pulse_start": [0.0],
            "pulse_rise": [1.0],
            "pulse_duration": [3.0],
            "pulse_peak_x": [0.2],
            "pulse_peak_y": [0.0],
            "pulse_peak_z": [0.0],
        },
    )
    sim = _locked(p)
    for _ in range(400):
        sim.step(np.zeros(4))
    a_f = sim.current.acceleration(sim.time - sim.dt)[0]
    assert a_f > 0.1
    assert float(sim.data.qacc[0]) == pytest.approx(a_f, rel=1e-3)
    assert float(sim.data.qvel[0]) == pytest.approx(sim.current.velocity(sim.time)[0], rel=1e-2)


def test_leg_drag_is_cross_flow_only() -> None:
    c = body_coefficients(Params())
    assert c["leg_upper"].quadratic_x == pytest.approx(0.5 * 1000 * 1.2 * 0.0184 * 0.35)
    assert c["leg_upper"].quadratic_z == 0.0
    assert c["trunk"].linear_x == 18.6 and c["trunk"].quadratic_x == 134.4


# --------------------------------------------------------------------------- actuators
def test_actuator_force_never_exceeds_pressure_times_area() -> None:
    p = Params()
    sim = Simulator(p, n_steps=3300, seed=3)
    rng = np.random.default_rng(0)
    u = sim.holding_command()
    for k in range(3000):
        if k % 40 == 0:
            u = rng.choice([-1.0, 1.0], size=4)
        sim.step(u)
    # full extension command while a push of 600 N (beyond both legs' stall force) compresses them
    sim.set_external_force((0.0, 0.0, -600.0))
    for _ in range(300):
        sim.step([0.0, 0.0, 1.0, 1.0])
    limits = {n: c.max_force_n for n, c in actuator_constants(p).items()}
    for name, limit in limits.items():
        f = np.abs(sim.log[f"force_{name}"])
        assert f.max() <= limit * (1 + 1e-9)
        assert f.max() >= 0.99 * limit  # the clamp was reached: the test exercises it


def test_cylinder_model_and_its_inverse() -> None:
    c = actuator_constants(Params())["L1"]
    assert c.max_force_n == pytest.approx(2e6 * 1.131e-4)
    assert cylinder_force(c, 1.0, 0.0) == pytest.approx(c.max_force_n)
    assert cylinder_force(c, 1.0, c.max_speed_mps) == pytest.approx(0.0, abs=1e-9)
    assert cylinder_force(c, 1.0, -1.0) == pytest.approx(c.max_force_n)  # clamped
    u = valve_command_for(c, 50.0, 0.05)
    assert cylinder_force(c, u, 0.05) == pytest.approx(50.0)


def test_leg_extends_at_no_load_speed_when_lifted() -> None:
    """Legs off the ground, full command: the rod reaches v_max (1 - F_load / (P_s A))."""
    p = Params().with_overrides(body={"com_height": 0.84}, robot={"height": 1.0})
    sim = Simulator(p, n_steps=1, log_every=0)
    sim.reset({"L1": 0.6, "L2": 0.6}, hold=False)
    for _ in range(150):
        sim.step([0.0, 0.0, 1.0, 1.0])
    c = actuator_constants(p)["L1"]
    assert float(sim.data.qvel[3]) == pytest.approx(c.max_speed_mps, rel=0.03)


# --------------------------------------------------------------------------- sensors
def test_fluid_sensor_converges_to_the_relative_velocity_in_a_steady_flow() -> None:
    p = Params().with_overrides(current={"velocity": [0.1, -0.05, 0.08]})
    sim = _locked(p, x_free=False)
    sim.sensor.reset()  # start from rest, not from the steady state
    est = np.zeros((1000, 3))
    # the Morison observer converges at 2 g |w| / M + 1 / morison_blend_time ~ 0.8 1/s here
    sim.run(np.zeros(4), 9000)
    for k in range(1000):
        est[k] = sim.step(np.zeros(4)).fluid_velocity
    assert est.mean(axis=0) == pytest.approx([0.1, -0.05, 0.08], abs=0.004)


def test_fluid_sensor_alone_inverts_its_drag_law() -> None:
    p = Params().with_overrides(robot={"sensor": {"deflection_noise": 0.0, "sphere_accel_noise": 0.0}})
    s = FluidVelocitySensor(p, 0.001)
    vf, af, nz = np.array([-0.15, 0.0, 0.0]), np.zeros(3), np.zeros(6)
    for _ in range(20000):
        est = s.step(0.0, 0.0, 0.0, 0.0, vf, af, nz)
    assert est == pytest.approx(vf, abs=1e-4)
    # the sphere's deflection is drag / stiffness: 1/2 rho C_d A v^2 / k
    drag = 0.5 * 1000 * 0.47 * math.pi * 0.05**2 * 0.15**2
    assert s.s[0] == pytest.approx(-drag / 5.0, rel=1e-3)


def test_readings_noise_is_seeded_and_contacts_close_when_standing() -> None:
    a, b, c = Simulator(Params(), seed=7), Simulator(Params(), seed=7), Simulator(Params(), seed=8)
    u = a.holding_command()
    ra, rb, rc = a.run(u, 300), b.run(u, 300), c.run(u, 300)
    assert np.array_equal(ra.imu_accel, rb.imu_accel)
    assert not np.array_equal(ra.imu_accel, rc.imu_accel)
    assert ra.contacts.all()
    assert ra.imu_accel[2] == pytest.approx(9.8, abs=0.1)  # specific force at rest: +g
    assert ra.leg_length == pytest.approx([0.7, 0.7], abs=0.003)


# --------------------------------------------------------------------------- API
def test_log_is_named_round_trips_and_grows(tmp_path: Path) -> None:
    sim = Simulator(Params(), n_steps=100)
    sim.run(sim.holding_command(), 250)
    assert len(sim.log) == 251  # the reset row and every step
    assert sim.log.columns == LOG_COLUMNS
    assert np.all(np.diff(sim.log["t"]) > 0)
    csv = pd.read_csv(sim.log.to_csv(tmp_path / "log.csv"))
    pq = pd.read_parquet(sim.log.to_parquet(tmp_path / "log.parquet"))
    assert list(csv.columns) == list(LOG_COLUMNS)
    assert csv["z"].to_numpy() == pytest.approx(sim.log["z"])
    assert pq["force_L1"].to_numpy() == pytest.approx(sim.log["force_L1"])


def test_divergence_raises_with_the_state() -> None:
    sim = Simulator(Params(), n_steps=10)
    sim.set_external_force((1e6, 0.0, 0.0))
    with pytest.raises(SimulationError) as info:
        sim.run(np.zeros(4), 1000)
    assert "qpos_before" in info.value.state and len(info.value.state["qpos_before"]) == 6


def test_bad_commands_and_reset_keys_are_rejected_by_name() -> None:
    sim = Simulator(Params(), n_steps=10)
    with pytest.raises(ParameterError, match="valve_command"):
        sim.step([0.0, math.nan, 0.0, 0.0])
    with pytest.raises(ParameterError, match="valve_command"):
        sim.step([0.0, 0.0])
    with pytest.raises(ParameterError, match=r"q_init\.Q3"):
        sim.reset({"Q3": 0.1})


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"robot": {"leg": {"mass": -0.7}}}, "robot.leg.mass"),
        ({"robot": {"boom": {"mass": -1.0}}}, "robot.boom.mass"),
        ({"robot": {"leg": {"max_length": 1.5}}}, "robot.leg.max_length"),
        ({"robot": {"leg": {"buoyancy_factor": 1.2}}}, "robot.leg.buoyancy_factor"),
        ({"robot": {"boom": {"buoyancy_factor": 0.0}}}, "robot.boom.buoyancy_factor"),
        ({"body": {"com_height": 0.95}, "robot": {"height": 1.2}}, "body.com_height"),
    ],
)
def test_bad_robot_parameters_are_rejected_by_name(
    overrides: dict[str, dict[str, object]], name: str
) -> None:
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        Simulator(Params().with_overrides(**overrides))


def test_cli_model_and_sim_check(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model", "--out", str(tmp_path / "m")]) == 0
    assert (tmp_path / "m" / "scene.xml").is_file()
    capsys.readouterr()
    assert main(["sim-check", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert list(out) == [
        "net_weight_n",
        "expected_net_weight_n",
        "tow_drag_n",
        "expected_tow_drag_n",
        "apparent_mass_x_kg",
        "expected_apparent_mass_x_kg",
        "max_energy_gain_j",
        "warnings",
        "mount",
    ]
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot.leg]\nmass = -1.0\n")
    assert main(["sim-check", "--params", str(bad), "--json"]) == 2
    assert "robot.leg.mass" in capsys.readouterr().err


def test_fluid_sensor_reads_the_peak_of_an_accelerating_push() -> None:
    """The paper's pushes rise in 0.3 s: a drag-only read-back takes the flow's inertia for drag."""
    from aquawalk.sim.current import CurrentField, paper_pushes
    from aquawalk.sim.sensors import FluidVelocitySensor

    def peaks(blend: float) -> tuple[float, float]:
        p = Params().with_overrides(robot={"sensor": {"morison_blend_time": blend}})
        field = CurrentField(paper_pushes())
        sensor = FluidVelocitySensor(p, 0.001)
        sensor.reset(np.zeros(3))
        v, a, noise = np.zeros(3), np.zeros(3), np.zeros(6)
        out = np.zeros(8000)
        for k in range(out.size):
            field.evaluate(k * 0.001, v, a)
            out[k] = sensor.step(0.0, 0.0, 0.0, 0.0, v, a, noise)[0]
        return float(out[:5000].min()), float(out[5000:].min())

    first, second = peaks(8.0)
    assert first == pytest.approx(-0.15, rel=0.15)
    assert second == pytest.approx(-0.2, rel=0.15)
    drag_only = peaks(0.0)
    assert drag_only[0] < -0.3  # the over-reading the observer removes
