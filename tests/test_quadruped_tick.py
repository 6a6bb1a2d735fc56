"""The quadruped controller's compiled tick (aquawalk.quadruped.control; docs/quadruped.md, The
controller): the machine code is its own Python source, the legs' closed-form path is the path a
user's legs take through Python, and the small laws inside it against their references (DAQP for
the contact QP, least squares for the joint rates, MuJoCo for the rotations, the module's law for
the gait's weights)."""

from __future__ import annotations

import daqp
import mujoco
import numpy as np
import pytest

from aquawalk.numerics import rotation_exp, rotation_log
from aquawalk.params import Params
from aquawalk.quadruped.control import QuadrupedController, contact_forces, joint_rates
from aquawalk.quadruped.gait import GaitPlan
from aquawalk.quadruped.kinematics import LegKinematics
from aquawalk.quadruped.model import standing_model

QUAD = Params().with_overrides(robot={"model": "quadruped"})


class _PythonLegs:
    """The built-in legs' kinematics seen as a user's: no closed form, so the controller runs
    their inverse kinematics from Python between its two compiled halves."""

    def __init__(self, params: Params) -> None:
        self._kin = LegKinematics(params)

    def inverse(self, leg: int, foot: np.ndarray) -> np.ndarray:
        return self._kin.inverse(leg, foot)

    def jacobian(self, leg: int, angles: np.ndarray) -> np.ndarray:
        return self._kin.jacobian(leg, angles)


def _walk(params: Params, duration: float, legs: object | None = None) -> tuple[np.ndarray, np.ndarray]:
    """qpos and ctrl after every tick of a walk from the standing pose."""
    model, data = standing_model(params)
    plan = GaitPlan(params, duration + 4.0)
    ctl = QuadrupedController(model, data, params, plan, kinematics=legs)  # type: ignore[arg-type]
    qpos, ctrl = [], []
    for _ in range(round(duration / model.opt.timestep)):
        ctl.step(float(data.time))
        mujoco.mj_step(model, data)
        qpos.append(data.qpos.copy())
        ctrl.append(data.ctrl.copy())
    return np.array(qpos), np.array(ctrl)


@pytest.mark.parametrize("gait", ["crawl", "trot"])
def test_the_tick_compiled_is_its_python_source(gait: str) -> None:
    """0.4 s into the walk (a swing under way, four MPC samples, the sensors' noise and filters)
    compiled and as Python (``[control] compiled = false``): the same commands to rounding."""
    p = QUAD.with_overrides(quadruped={"gait": {"gait": gait, "start_s": 0.1}})
    fast = _walk(p, 0.4)
    slow = _walk(p.with_overrides(control={"compiled": False}), 0.4)
    np.testing.assert_allclose(fast[1], slow[1], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast[0], slow[0], rtol=1e-9, atol=1e-9)
    assert np.ptp(fast[1], axis=0).max() > 0.05  # the commands move: a swing and the stance's load


def test_a_users_legs_take_the_same_path_through_python() -> None:
    """The built-in legs' kinematics given as a user's (inverse kinematics from Python, the
    tick's two halves apart) walk as the closed form inside the tick does, to rounding."""
    p = QUAD.with_overrides(quadruped={"gait": {"start_s": 0.1}})
    inside = _walk(p, 0.4)
    outside = _walk(p, 0.4, _PythonLegs(p))
    np.testing.assert_allclose(outside[1], inside[1], rtol=1e-8, atol=1e-8)


def test_the_contact_qp_solves_what_daqp_solves() -> None:
    """Random feet, wrenches and friction: the forces are DAQP's optimum of the same QP."""
    rng = np.random.default_rng(7)
    for _ in range(60):
        n = int(rng.integers(2, 5))
        points = np.column_stack([rng.uniform(-0.3, 0.3, (n, 2)), np.zeros(n)])
        com = np.array([*rng.uniform(-0.05, 0.05, 2), 0.35])
        wrench = np.array([*rng.normal(0.0, 8.0, 2), rng.uniform(20.0, 60.0), *rng.normal(0.0, 2.0, 3)])
        mu = float(rng.uniform(0.2, 0.8))
        f = contact_forces(points, com, wrench, mu)
        # the same QP by DAQP (the problem of contact_qp's docstring)
        a = np.zeros((6, 3 * n))
        for k, pt in enumerate(points):
            r = pt - com
            a[:3, 3 * k : 3 * k + 3] = np.eye(3)
            a[3:, 3 * k : 3 * k + 3] = [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]
        w = np.array([1.0, 1.0, 1.0, 100.0, 100.0, 100.0])
        h = a.T @ (w[:, None] * a) + 1e-4 * np.eye(3 * n)
        rows, upper, lower = np.zeros((5 * n, 3 * n)), np.zeros(5 * n), np.full(5 * n, -1e30)
        for k in range(n):
            for j, (ax, sgn) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
                rows[5 * k + j, 3 * k + ax], rows[5 * k + j, 3 * k + 2] = sgn, -mu
            rows[5 * k + 4, 3 * k + 2], lower[5 * k + 4], upper[5 * k + 4] = 1.0, 1.0, 1e30
        x, _, flag, _ = daqp.solve(h, -a.T @ (w * wrench), rows, upper, lower)
        assert flag == 1
        np.testing.assert_allclose(f.ravel(), x, atol=1e-6)
        assert np.all(f[:, 2] >= 1.0 - 1e-9)
        assert np.all(np.abs(f[:, :2]) <= mu * f[:, 2:3] + 1e-9)


def test_joint_rates_invert_the_jacobian_and_fall_back_to_least_squares() -> None:
    rng = np.random.default_rng(3)
    out = np.empty(3)
    for _ in range(200):
        jac = rng.normal(0.0, 0.2, (3, 3))
        vel = rng.normal(0.0, 0.5, 3)
        joint_rates(jac, vel, out)
        np.testing.assert_allclose(
            jac @ out, vel, atol=1e-9 * (1.0 + np.abs(np.linalg.solve(jac, vel)).max())
        )
    # a straight leg: the hip and knee columns parallel, the rates those of least squares
    jac = np.array([[0.0, 0.4, 0.2], [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    vel = np.array([0.1, 0.05, 0.3])
    joint_rates(jac, vel, out)
    np.testing.assert_allclose(out, np.linalg.lstsq(jac, vel, rcond=None)[0], atol=1e-12)


def test_the_rotations_are_mujocos() -> None:
    """rotation_exp turns as mju_quatIntegrate does (in the body's frame), rotation_log is
    mju_quat2Vel of the matrix's quaternion, for angles from 1e-9 rad to nearly pi."""
    rng = np.random.default_rng(5)
    for angle in (1e-9, 1e-5, 0.01, 0.5, 2.0, 3.1):
        for _ in range(20):
            axis = rng.normal(size=3)
            v = angle * axis / np.linalg.norm(axis)
            q0 = rng.normal(size=4)
            q0 /= np.linalg.norm(q0)
            quat = q0.copy()
            mujoco.mju_quatIntegrate(quat, v, 1.0)
            expected, r0 = np.zeros(9), np.zeros(9)
            mujoco.mju_quat2Mat(expected, quat)
            mujoco.mju_quat2Mat(r0, q0)
            turn = np.empty((3, 3))
            rotation_exp(v, turn)
            np.testing.assert_allclose(r0.reshape(3, 3) @ turn, expected.reshape(3, 3), atol=1e-12)
            q, want, got = np.zeros(4), np.zeros(3), np.empty(3)
            mujoco.mju_mat2Quat(q, turn.ravel())
            mujoco.mju_quat2Vel(want, q, 1.0)
            rotation_log(turn, got)
            np.testing.assert_allclose(got, want, atol=1e-9)
            np.testing.assert_allclose(got, v, atol=1e-9)


def test_the_gaits_weights_ramp_over_the_transfer_and_vanish_in_swing() -> None:
    plan = GaitPlan(QUAD, 8.0)
    tr = plan.transfer_s
    assert tr > 0.0
    sw = plan.swings[0][2]
    times = np.array(
        [sw.t_lift - 2.0 * tr, sw.t_lift - tr, sw.t_lift - 0.25 * tr, sw.t_lift + 1e-6,
         0.5 * (sw.t_lift + sw.t_land), sw.t_land + 0.25 * tr, sw.t_land + tr + 1e-9]
    )  # fmt: skip
    w, feet, lifted, ref = plan.state_at(times)
    np.testing.assert_allclose(w[:, 0], [1.0, 1.0, 0.25, 0.0, 0.0, 0.25, 1.0], atol=1e-6)
    assert list(lifted[:, 0]) == [False, False, False, True, True, False, False]
    np.testing.assert_allclose(feet[-1, 0], sw.end, atol=0.0)  # landed: on the new foothold
    np.testing.assert_allclose(feet[3, 0], sw.start, atol=0.0)  # in swing: where it last stood
    np.testing.assert_allclose(ref, np.einsum("nk,nkc->nc", w, feet) / w.sum(axis=1)[:, None], atol=1e-15)


def test_replanning_from_the_estimate_starts_each_sample_where_the_com_is_sensed() -> None:
    """``replan_from_estimate``: every MPC sample after the first starts from the sensed CoM and
    velocity; by default from the plan's own state, which the sensed CoM leaves."""
    for from_estimate in (True, False):
        p = QUAD.with_overrides(quadruped={"gait": {"replan_from_estimate": from_estimate}})
        model, data = standing_model(p)
        ctl = QuadrupedController(model, data, p, GaitPlan(p, 6.0))
        gaps = []
        for _ in range(round(1.5 / model.opt.timestep)):
            t = float(data.time)
            sample = t >= ctl.next_sample - 1e-9
            ctl.step(t)
            if sample and t > 0.0:
                st, r = ctl.state[0], ctl.sense.reading[0]
                gaps.append(
                    np.abs(st["sample_state"][:, :2] - np.column_stack([r["com"][:2], r["vel"][:2]])).max()
                )
            mujoco.mj_step(model, data)
        if from_estimate:
            assert max(gaps) == 0.0
        else:
            assert max(gaps) > 1e-4


def _pushed_trot(gain: float, speed: float) -> dict[str, object]:
    """The trot pushed from its right (toward +y, 90 deg) at 2 s, the paper's pulse shape."""
    from aquawalk.quadruped.recover import pushes_toward
    from aquawalk.quadruped.walk import run_quadruped_walk

    p = QUAD.with_overrides(
        quadruped={"gait": {"gait": "trot", "step_adjustment_gain": gain}},
        current={
            "pulse_start": [2.0], "pulse_rise": [0.3], "pulse_duration": [1.5], "pulse_peak_x": [speed],
            "pulse_peak_y": [0.0], "pulse_peak_z": [0.0],
        },
    )  # fmt: skip
    return run_quadruped_walk(pushes_toward(p, 90.0), 7.0).summary


def test_steps_placed_by_the_capture_point_survive_a_push_the_gaits_footholds_do_not() -> None:
    """0.4 m/s across the trot: with its footholds where the gait puts them it falls; with each
    foothold moved at its lift-off by the capture point's error (the default) it walks on."""
    assert _pushed_trot(0.0, 0.4)["fell"]
    assert not _pushed_trot(1.0, 0.4)["fell"]


def test_a_committed_foothold_never_moves() -> None:
    """Each foothold moves once, at its swing's lift-off, by at most max_step_adjustment_m; the
    leg's next swing starts from it; without the gain the gait's footholds stay as planned."""
    p = QUAD.with_overrides(
        quadruped={"gait": {"gait": "trot", "start_s": 0.2}}, current={"velocity": [0.0, 0.2, 0.0]}
    )
    model, data = standing_model(p)
    plan = GaitPlan(p, 6.0)
    planned = plan.end_table.copy()
    ctl = QuadrupedController(model, data, p, plan)
    committed: dict[tuple[int, int], np.ndarray] = {}
    moved = 0
    for _ in range(round(3.0 / model.opt.timestep)):
        t = float(data.time)
        ctl.step(t)
        for i in range(4):
            for j in range(int(plan.swing_count[i])):
                if plan.lift_table[i, j] <= t:  # lifted: committed
                    end = plan.end_table[i, j].copy()
                    if (i, j) in committed:
                        assert np.array_equal(end, committed[(i, j)])
                    else:
                        committed[(i, j)] = end
                        step = float(np.hypot(*(end - planned[i, j])))
                        assert step <= p.quadruped.gait.max_step_adjustment_m + 1e-12
                        moved += step > 1e-4
                        if j + 1 < plan.swing_count[i]:
                            assert np.array_equal(plan.start_table[i, j + 1], end)
                else:  # not yet lifted: as the gait planned it
                    assert np.array_equal(plan.end_table[i, j], planned[i, j])
        mujoco.mj_step(model, data)
    assert len(committed) >= 8 and moved >= 4  # the side current moves them
    fixed = QUAD.with_overrides(quadruped={"gait": {"gait": "trot", "step_adjustment_gain": 0.0}})
    model, data = standing_model(fixed)
    plan = GaitPlan(fixed, 4.0)
    planned = plan.end_table.copy()
    ctl = QuadrupedController(model, data, fixed, plan)
    for _ in range(1500):
        ctl.step(float(data.time))
        mujoco.mj_step(model, data)
    assert np.array_equal(plan.end_table, planned)


def test_a_plan_walked_twice_starts_from_the_gaits_footholds_each_time() -> None:
    """A controller commits footholds into its plan's tables; the next controller on the same
    plan starts from the gait's footholds again, so the two runs are the same."""
    p = QUAD.with_overrides(
        quadruped={"gait": {"gait": "trot", "start_s": 0.2}}, current={"velocity": [0.0, 0.2, 0.0]}
    )
    plan = GaitPlan(p, 5.0)
    planned = plan.end_table.copy()
    runs = []
    for _ in range(2):
        model, data = standing_model(p)
        ctl = QuadrupedController(model, data, p, plan)
        ctrl = []
        for _ in range(1500):
            ctl.step(float(data.time))
            mujoco.mj_step(model, data)
            ctrl.append(data.ctrl.copy())
        runs.append(np.array(ctrl))
        assert not np.array_equal(plan.end_table, planned)  # this run moved some
    np.testing.assert_array_equal(runs[0], runs[1])
