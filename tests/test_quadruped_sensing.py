"""What the quadruped's controller reads (aquawalk.quadruped.sensing; docs/quadruped.md, Sensors):
the ideal readings are the twin's state, the noisy ones scatter by their standard deviations and
repeat with their seed, and the flow sensor's sphere follows a push with its lag."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from aquawalk.params import Params
from aquawalk.quadruped.control import builtin_layout
from aquawalk.quadruped.model import standing_model
from aquawalk.quadruped.recover import run_quadruped_recover
from aquawalk.quadruped.sensing import QuadrupedSensing
from aquawalk.quadruped.walk import run_quadruped_walk
from aquawalk.sim.sensors import FluidVelocitySensor

QUAD = Params().with_overrides(robot={"model": "quadruped"})


def _sensing(params: Params, seed: int = 0) -> tuple[mujoco.MjData, QuadrupedSensing, object]:
    model, data = standing_model(params)
    lay = builtin_layout(model, params)
    joints = (np.concatenate(lay.qadr), np.concatenate(lay.dadr))
    return data, QuadrupedSensing(model, data, params, lay.base, lay.base_dofs, *joints, seed), lay


def test_ideal_readings_are_the_twins_state() -> None:
    params = QUAD.with_overrides(quadruped={"sensor": {"ideal": True}}, current={"velocity": [0.0, 0.2, 0.0]})
    data, s, lay = _sensing(params)
    s.read()
    b = lay.base  # type: ignore[attr-defined]
    assert np.array_equal(s.rot, data.xmat[b].reshape(3, 3))
    assert np.array_equal(s.origin, data.xpos[b]) and np.array_equal(s.com, data.subtree_com[b])
    assert np.array_equal(s.qpos, data.qpos) and np.array_equal(s.qvel, data.qvel)
    assert s.flow == pytest.approx([0.0, 0.2, 0.0])


def test_noisy_readings_scatter_by_their_deviations_and_repeat_with_the_seed() -> None:
    # the raw readings (no filter: the twin is not stepped between them here)
    raw = QUAD.with_overrides(quadruped={"sensor": {"estimator": False}})
    data, s, lay = _sensing(raw, seed=3)
    q, r = QUAD.quadruped.sensor, QUAD.robot.sensor
    b = lay.base  # type: ignore[attr-defined]
    qadr = np.concatenate(lay.qadr)  # type: ignore[attr-defined]
    att, pos, ang = [], [], []
    for _ in range(2000):
        s.read()
        err = np.zeros(3)
        quat_true, quat = data.xquat[b].copy(), np.zeros(4)
        mujoco.mju_mat2Quat(quat, s.rot.ravel())
        mujoco.mju_subQuat(err, quat, quat_true)
        att.append(err)
        pos.append(s.origin - data.xpos[b])
        ang.append(s.qpos[qadr] - data.qpos[qadr])
        assert np.allclose(s.com - data.subtree_com[b], pos[-1])  # the same odometry
    assert np.std(att) == pytest.approx(q.attitude_noise, rel=0.1)
    assert np.std(pos) == pytest.approx(q.position_noise, rel=0.1)
    assert np.std(ang) == pytest.approx(r.leg_angle_noise, rel=0.1)
    # the same seed gives the same readings, another seed others
    _, again, _ = _sensing(QUAD, seed=3)
    _, other, _ = _sensing(QUAD, seed=4)
    again.read()
    other.read()
    first = _sensing(QUAD, seed=3)[1]
    first.read()
    assert np.array_equal(first.origin, again.origin) and not np.array_equal(first.origin, other.origin)


def _half_cosine_pulse(
    t: float, start: float, rise: float, duration: float, peak: float
) -> tuple[float, float]:
    """The velocity and acceleration of one pulse of aquawalk.water.law at ``t``."""
    u = t - start
    if u < 0.0 or u >= duration:
        return 0.0, 0.0
    if u < rise:
        return 0.5 * peak * (1 - math.cos(math.pi * u / rise)), 0.5 * peak * math.pi / rise * math.sin(
            math.pi * u / rise
        )
    if u < duration - rise:
        return peak, 0.0
    w = u - duration + rise
    return 0.5 * peak * (1 + math.cos(math.pi * w / rise)), -0.5 * peak * math.pi / rise * math.sin(
        math.pi * w / rise
    )


@pytest.mark.slow
def test_the_flow_sensor_reads_a_push_as_the_fig11_sphere_does() -> None:
    push = {
        "pulse_start": [0.5],
        "pulse_rise": [0.3],
        "pulse_duration": [1.5],
        "pulse_peak_x": [0.0],
        "pulse_peak_y": [0.2],
        "pulse_peak_z": [0.0],
    }
    run, _ = run_quadruped_recover(QUAD.with_overrides(current=push), 2.5)
    log = run.log
    t, est = log["t"], log["flow_y_est"]
    # the same sphere (the biped's law) on a mount held still, in the same push, without noise
    sphere = FluidVelocitySensor(QUAD, 0.001)
    sphere.reset(np.zeros(3))
    alone = {}
    for k in range(round(t[-1] / 0.001) + 1):
        v, a = _half_cosine_pulse(k * 0.001, 0.5, 0.3, 1.5, 0.2)
        alone[k] = sphere.step(0.0, 0.0, 0.0, 0.0, [0.0, v, 0.0], [0.0, a, 0.0], np.zeros(6))[1]
    ref = np.array([alone[round(x / 0.001)] for x in t])
    # in the loop the mount moves with the trunk, and the trunk's velocity estimate is added back:
    # the two readings differ by at most the trunk's own speed and the estimate's noise
    bound = np.max(np.abs(log["com_yd"])) + 4.0 * QUAD.robot.sensor.imu_velocity_noise
    assert np.max(np.abs(est - ref)) < bound
    # a sensor with dynamics, not the true flow: it lags the push's rise
    rise = (t > 0.5) & (t < 0.8)
    assert np.max(log["current_y"][rise] - est[rise]) > 0.01
    assert np.max(np.abs(est[t < 0.45])) < 0.005  # still water before the push


@pytest.mark.slow
def test_seeds_give_different_walks_and_a_seed_the_same_walk() -> None:
    a = run_quadruped_walk(QUAD, 2.0, seed=1).log
    b = run_quadruped_walk(QUAD, 2.0, seed=1).log
    c = run_quadruped_walk(QUAD, 2.0, seed=2).log
    assert np.array_equal(a["com_x"], b["com_x"])
    assert not np.array_equal(a["com_x"], c["com_x"])
    assert np.max(np.abs(a["com_x"] - c["com_x"])) < 0.005  # noise, not another gait


def _standing_errors(estimator: bool, seconds: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The controller's position and velocity readings less the truth, standing ``seconds``."""
    from aquawalk.quadruped.control import QuadrupedController
    from aquawalk.quadruped.gait import GaitPlan

    params = QUAD.with_overrides(quadruped={"sensor": {"estimator": estimator}})
    model, data = standing_model(params)
    ctl = QuadrupedController(model, data, params, GaitPlan(params, 10.0))
    b = ctl.trunk
    pos, vel = [], []
    for _ in range(round(seconds / model.opt.timestep)):
        ctl.step(float(data.time))
        pos.append(ctl.sense.origin - data.xpos[b])
        vel.append(ctl.sense.vel - data.qvel[ctl.base_dofs])
        mujoco.mj_step(model, data)
    return np.array(pos[100:]), np.array(vel[100:])  # after the filter's first 0.1 s


def test_the_estimator_filters_the_odometry_and_the_velocity_estimate() -> None:
    raw_p, raw_v = _standing_errors(False)
    est_p, est_v = _standing_errors(True)
    q, r = QUAD.quadruped.sensor, QUAD.robot.sensor
    # the raw readings scatter by their noise; the filter, driven by the accelerometer, far less
    assert np.sqrt(np.mean(raw_p**2)) == pytest.approx(q.position_noise, rel=0.15)
    assert np.sqrt(np.mean(raw_v**2)) == pytest.approx(r.imu_velocity_noise, rel=0.15)
    assert np.sqrt(np.mean(est_p**2)) < 0.5 * q.position_noise
    assert np.sqrt(np.mean(est_v**2)) < 0.5 * r.imu_velocity_noise
