"""The state estimator (aquawalk.balance.estimator) against the twin's truth."""

from __future__ import annotations

import numpy as np
import pytest

from _pushes import one_push
from aquawalk.balance.estimator import kalman_gain
from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.recover import run_recover
from aquawalk.experiments.walk import run_walk
from aquawalk.params import Params


def _rms(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a)))


def test_the_kalman_gain_weighs_the_better_sensor_more() -> None:
    """Steady-state gain of (x, x'): a precise position measurement is trusted more than a noisy
    one, and the gain is that of a stable filter (the error's transition inside the unit circle)."""
    dt = 0.004
    precise = kalman_gain(dt, 0.02, 0.001, 0.01)
    noisy = kalman_gain(dt, 0.02, 0.05, 0.01)
    assert precise[0, 0] > noisy[0, 0] > 0.0
    a = np.array([[1.0, dt], [0.0, 1.0]])
    for k in (precise, noisy):
        assert np.abs(np.linalg.eigvals((np.eye(2) - k) @ a)).max() < 1.0


@pytest.mark.parametrize("mount", ["boom", "free"])
def test_the_walks_centre_of_mass_is_estimated_within_5_mm(mount: str) -> None:
    """The 20 s walk: the estimate against the twin's trunk, and its divergent component against
    the truth's (x + x'/lambda); the free robot's feet land up to 18 mm off their plan, so the plan's
    footholds alone would not do (the leg odometry is what is tested)."""
    # the paper's method: on the free mount its feet land up to 18 mm off their plan
    params = Params().with_overrides(robot={"mount": mount})
    res = run_walk(params, duration_s=20.0, config=ControllerConfig(strategy="paper"))
    log = res.run.log
    assert not res.run.fell
    assert res.to_json_dict()["com_estimate_rms_error_m"] == pytest.approx(_rms(log["com_x_est"] - log["x"]))
    assert _rms(log["com_x_est"] - log["x"]) < 0.005
    if mount == "free":
        planned = log["foot_1_ref_x"] - 0.02  # the sole centre's plan, its ankle 2 cm behind
        stance = log["foot_1_stance"] > 0.5
        assert np.abs(log["foot_1_x"] - planned)[stance].max() > 0.005


def test_a_push_and_the_waters_force_are_estimated() -> None:
    """A 1.5 s push on the free robot: the centre of mass within 5 mm, and the water's force on the
    whole robot (from the flow sensor through the whole robot's Eq 4) follows the twin's: an RMS
    error under a third of the push's peak force, and of its sign at the peak."""
    p = one_push(-0.08, start_s=2.0, duration_s=1.5, params=Params().with_overrides(robot={"mount": "free"}))
    res = run_recover(p, config=ControllerConfig(strategy="paper"))  # it stands, without a step
    log = res.run.log
    assert not res.run.fell
    assert _rms(log["com_x_est"] - log["x"]) < 0.005
    t, f, fe = log["t"], log["fluid_force_x"], log["fluid_force_x_est"]
    push = (t > 1.8) & (t < 4.0)
    peak = np.abs(f[push]).max()
    assert peak > 2.0  # the push is felt
    assert _rms((fe - f)[push]) < peak / 3.0
    k = np.argmax(np.abs(f * push))
    assert np.sign(fe[k]) == np.sign(f[k])
    # the momentum observer, from the load cells and the IMU alone, to the same standard
    fo = log["fluid_force_x_obs"]
    assert np.all(np.isfinite(fo))
    assert _rms((fo - f)[push]) < peak / 3.0
    assert np.sign(fo[k]) == np.sign(f[k])


def test_a_steady_current_is_estimated() -> None:
    """Standing 12 s in a steady current of -0.1 m/s on the boom, no reaction step (the free
    robot's paper strategy tips in it, and its reaction slides a foot on the boom: strategies'
    results, not the estimator's): the estimate of the water's force (the flow sensor's and the
    momentum observer's) settles within 20 % of the twin's, the centre of mass within 5 mm."""
    p = Params().with_overrides(current={"velocity": (-0.1, 0.0, 0.0)})
    res = run_recover(p, config=ControllerConfig(reaction=False))
    log = res.run.log
    assert not res.run.fell
    t = log["t"]
    late = t > 0.6 * t[-1]
    assert _rms(log["com_x_est"] - log["x"]) < 0.005
    f, fe = log["fluid_force_x"][late], log["fluid_force_x_est"][late]
    assert abs(np.mean(fe) - np.mean(f)) < 0.2 * abs(np.mean(f))


def test_the_momentum_observer_reads_a_steady_current_on_the_free_robot() -> None:
    """The free robot in a current of -0.08 m/s arriving at 1 s over 0.3 s and staying, the capture
    strategy: the momentum observer, blind to the flow sensor, settles within 20 % of the twin's
    force on the whole robot. (On the boom the boom's moment, which no sensor reads, would enter
    its balance.)"""
    free = Params().with_overrides(robot={"mount": "free"})
    p = one_push(-0.08, start_s=1.0, duration_s=60.0, params=free)
    res = run_recover(p, config=ControllerConfig(strategy="capture"))
    log = res.run.log
    assert not res.run.fell
    t = log["t"]
    late = t > 0.6 * t[-1]
    f, fo = log["fluid_force_x"][late], log["fluid_force_x_obs"][late]
    assert np.mean(f) < -1.0  # the current is felt
    assert abs(np.mean(fo) - np.mean(f)) < 0.2 * abs(np.mean(f))


@pytest.mark.parametrize("gain", [0.0, 1.5])
def test_the_ankles_centre_of_pressure_leads_by_the_dcm_feedback(gain: float) -> None:
    """``[control] dcm_feedback_gain``: the centre of pressure asked of the ankles is the planned
    Uzmp plus the gain times the estimated DCM's lead over the plan's (``x + x'/lambda``, the
    whole robot's still-water rate), wherever that lies well inside the loaded soles."""
    from aquawalk.balance.estimator import estimator_record

    params = Params().with_overrides(robot={"mount": "free"}, control={"dcm_feedback_gain": gain})
    rate = float(estimator_record(params)[0]["rate"])
    log = run_walk(params, duration_s=4.0).run.log.to_frame()
    leg = params.robot.leg
    lead = log["dcm_x_est"] - (log["com_ref_x"] + log["com_ref_xd"] / rate)
    asked = log["uzmp_plan"] + gain * lead
    lo = np.full(len(log), np.inf)
    hi = np.full(len(log), -np.inf)
    for i in (1, 2):
        on = log[f"foot_{i}_stance"].to_numpy() > 0
        x = log[f"foot_{i}_x"].to_numpy()
        lo = np.where(on, np.minimum(lo, x - leg.heel), lo)
        hi = np.where(on, np.maximum(hi, x + leg.toe), hi)
    inside = (asked > lo + 0.015) & (asked < hi - 0.015)
    assert inside.sum() > 300
    np.testing.assert_allclose(log["cop_target"][inside], asked[inside], atol=1e-9)
    assert float(np.abs(lead[inside]).max()) > 0.003  # the estimate leaves the plan: the gain acts
