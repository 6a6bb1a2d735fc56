"""Inverse kinematics and inverse dynamics of the controller (Eq 15) against the plant."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from aquawalk import water
from aquawalk.control.inverse_dynamics import InverseDynamics
from aquawalk.control.legs import LegKinematics
from aquawalk.control.sole_qp import FootWrenchQP
from aquawalk.errors import WorkspaceError
from aquawalk.params import Params
from aquawalk.robot import foot_position
from aquawalk.sim.simulator import Simulator


@pytest.mark.parametrize(("q", "ell"), [(0.0, 0.7), (0.3, 0.62), (-0.45, 0.84), (0.69, 0.56)])
def test_ik_fk_round_trip(q: float, ell: float) -> None:
    ik = LegKinematics(Params(), "1")
    dx, dz = foot_position(q, ell)
    q2, l2, *_ = ik.solve(dx, dz, 0.0, 0.0, 0.0, 0.0)
    assert (q2, l2) == pytest.approx((q, ell), abs=1e-12)


def test_ik_rates_match_finite_differences() -> None:
    ik = LegKinematics(Params(), "1")
    h = 1e-6

    def sole(t: float) -> tuple[float, float]:  # a smooth path of the sole relative to the hip
        return 0.1 * math.sin(t) - 0.02, -0.7 + 0.03 * math.cos(2 * t)

    def vel(t: float) -> tuple[float, float]:
        return 0.1 * math.cos(t), -0.06 * math.sin(2 * t)

    def acc(t: float) -> tuple[float, float]:
        return -0.1 * math.sin(t), -0.12 * math.cos(2 * t)

    t = 0.4
    _, _, qd, ld, qdd, ldd = ik.solve(*sole(t), *vel(t), *acc(t))
    qp, lp, qdp, ldp, *_ = ik.solve(*sole(t + h), *vel(t + h), *acc(t + h))
    qm, lm, qdm, ldm, *_ = ik.solve(*sole(t - h), *vel(t - h), *acc(t - h))
    assert qd == pytest.approx((qp - qm) / (2 * h), rel=1e-6)
    assert ld == pytest.approx((lp - lm) / (2 * h), rel=1e-6)
    assert qdd == pytest.approx((qdp - qdm) / (2 * h), rel=1e-5)
    assert ldd == pytest.approx((ldp - ldm) / (2 * h), rel=1e-5)


def test_unreachable_targets_are_named() -> None:
    ik = LegKinematics(Params(), "2")
    with pytest.raises(WorkspaceError, match=r"leg 2: .*needs L = 0\.9000 m, outside \[0\.55, 0\.85\]"):
        ik.solve(0.0, -0.9, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(WorkspaceError, match=r"needs Q = .* rad, outside \[-0\.7, 0\.7\]"):
        ik.solve(0.6, -0.5, 0.0, 0.0, 0.0, 0.0)
    assert isinstance(WorkspaceError("1", (0.0, 0.0), "x"), ValueError)


def _plant_mid_motion(params: Params) -> Simulator:
    """The twin after a second of random valve commands in a current (contacts, motion, damping)."""
    sim = Simulator(params, seed=3, n_steps=1, log_every=0)
    sim.reset()
    rng = np.random.default_rng(7)
    u0 = sim.holding_command()
    for _ in range(10):
        u = u0 + rng.normal(scale=0.05, size=4)
        for _ in range(100):
            sim.step(u)
    return sim


def test_generalized_force_equals_the_plant_forward_dynamics() -> None:
    """Eq 15 on the controller's model (believed = true) reproduces what acts in the plant:
    M qdd + C + D + g = actuator forces + contact forces, with the plant's own qacc (its water
    computed by MuJoCo in a steady current, the controller's given that current)."""
    p = Params().with_overrides(current={"velocity": [-0.12, 0.0, 0.03]})
    sim = _plant_mid_motion(p)
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)  # qacc, actuator and constraint forces of this state, the water included
    assert d.ncon > 0 and np.linalg.norm(d.qvel) > 1e-3
    idy = InverseDynamics(p)
    tau = idy.generalized_force(d.qpos.copy(), d.qvel.copy(), d.qacc.copy(), sim.current.velocity(d.time))
    expected = d.qfrc_actuator + d.qfrc_constraint
    np.testing.assert_allclose(tau, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())


def test_generalized_force_holds_the_waters_drag() -> None:
    """With contacts off and no actuators, Eq 15's left-hand side less the dry robot's is minus the
    water's generalized force: J^T of each body's wrench (MuJoCo's mj_applyFT of the law's
    wrenches), the drag opposing the motion in still water."""
    p = Params()
    sim = _plant_mid_motion(p)
    d = sim.data
    rng = np.random.default_rng(1)
    qacc = rng.normal(scale=0.3, size=sim.model.nv)
    idy = InverseDynamics(p)
    tau = idy.generalized_force(d.qpos.copy(), d.qvel.copy(), qacc, np.zeros(3))
    m2, d2 = idy.model, idy.data
    wrenches = water.body_wrenches(d2, idy.water.bodies.size)
    hydro = np.zeros(m2.nv)
    for w, body in zip(wrenches, idy.water.bodies["body"], strict=True):
        mujoco.mj_applyFT(m2, d2, w[:3].copy(), w[3:].copy(), d2.xipos[body].copy(), int(body), hydro)
    water.detach(d2)  # the dry robot: the same model, no water
    try:
        d2.qacc[:] = qacc
        mujoco.mj_inverse(m2, d2)
        dry = d2.qfrc_inverse.copy()
    finally:
        water.attach(m2, d2)
    np.testing.assert_allclose(tau, dry - hydro, rtol=1e-9, atol=1e-9)
    assert float(hydro @ d.qvel) < 0.0  # still water: the drag takes energy out


def test_believed_added_mass_changes_the_inertial_force() -> None:
    true, light = Params(), Params().with_overrides(body={"added_mass": 0.0})
    q = np.array([0.0, 0.7, 0.0, 0.7, 0.0, 0.7])
    acc = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
    z = np.zeros(6)
    f_true = InverseDynamics(true).generalized_force(q, z, acc, np.zeros(3))[0]
    f_light = InverseDynamics(light).generalized_force(q, z, acc, np.zeros(3))[0]
    assert f_true - f_light == pytest.approx(4.2 * 0.5, rel=1e-9)  # m' a along x


def test_actuator_forces_hold_the_standing_robot() -> None:
    """Standing still: the leg cylinders carry the weight above them, the hips nothing. Eq 15 on the
    controller's model at the standing pose, the ground wrench asked under the CoM (the ankles)
    and spread over both flat soles by the sole QP (Eq 16-18), its efforts over the actuators'
    moment arms."""
    p = Params()
    idy = InverseDynamics(p)
    sim = Simulator(p, n_steps=1, log_every=0)
    q = np.array([0.0, 0.7, 0.0, 0.7, 0.0, 0.7])
    tau = idy.generalized_force(q, np.zeros(6), np.zeros(6), np.zeros(3))
    m, d = idy.model, idy.data
    feet = [
        int(m.site_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"leg{i}_heel")]) for i in (1, 2)
    ]
    ankles = np.array([[d.xpos[b, 0] - q[0], d.xpos[b, 2] - q[1]] for b in feet])
    extent = np.array([[-p.robot.leg.heel, p.robot.leg.toe]] * 2)
    wrench = np.array([tau[0], tau[1], -q[1] * tau[0]])  # the centre of pressure at x = 0
    qp = FootWrenchQP(2, p.body.friction, moment_weight=10.0)
    sol = qp.solve(ankles, extent, np.ones(2, dtype=bool), wrench)
    effort = tau.copy()
    for b, (fx, fz, mo) in zip(feet, sol.wrenches, strict=True):
        mujoco.mj_applyFT(
            m, d, np.array([-fx, 0.0, -fz]), np.array([0.0, mo, 0.0]), d.xpos[b].copy(), b, effort
        )
    mujoco.mj_forward(m, d)  # the actuators' moment arms at this pose
    force = []
    for k, name in enumerate(("Q1", "Q2", "L1", "L2")):
        dof = idy.dof[name]
        start, nnz = int(d.moment_rowadr[k]), int(d.moment_rownnz[k])
        cols = list(d.moment_colind[start : start + nnz])
        force.append(effort[dof] / float(d.actuator_moment[start + cols.index(dof)]))
    hold = sim.holding_command() * np.array([1, 1, 226.2, 226.2])
    np.testing.assert_allclose(force[2:], hold[2:], rtol=2e-3)
    # the hips only carry what the QP's regularization (eps |f|^2) leaves of the moment row:
    # millinewtons against a capacity of P_s A = 402 N
    np.testing.assert_allclose(force[:2], 0.0, atol=0.05)
    assert np.allclose(sol.wrench_error[:2], 0.0, atol=0.01)


@pytest.mark.parametrize("model", ["full", "damping-only", "terrestrial"])
@pytest.mark.parametrize("period", [0.001, 0.004, 0.02])
def test_mpc_solved_every_controller_period_is_stable(model: str, period: float) -> None:
    """The MPC's gain (designed at mpc.dt = 50 ms) applied every period h: rho(A(h) - B(h) K) < 1."""
    from aquawalk.hydro import UnderwaterPendulum, discretize_zoh
    from aquawalk.planning.factory import make_planner

    planner = make_planner(Params(), "mpc", model)
    k = np.asarray(planner.gain_state)  # type: ignore[attr-defined]
    ss = discretize_zoh(UnderwaterPendulum.from_params().state_space(0.02), period)
    rho = max(abs(np.linalg.eigvals(ss.A - np.outer(ss.B, k))))
    assert rho < 1.0
    if model == "full":  # the slowest pole stays the mirror image of the unstable zero, -1.168 1/s
        assert rho == pytest.approx(math.exp(-1.1682 * period), abs=2e-5)
