"""The upstream flow sensor (a Doppler profiler looking upstream) and its forecast at the robot."""

from __future__ import annotations

import math

import numpy as np

from aquawalk.params import Params
from aquawalk.planning.forecast import UpstreamForecast
from aquawalk.sim.current import CurrentField, paper_pushes
from aquawalk.sim.simulator import Simulator
from aquawalk.sim.upstream import UpstreamFlowSensor


def _params() -> Params:
    p = Params()
    return p.with_overrides(current=paper_pushes(p.current).to_dict())


def test_upstream_reading_shifted_by_distance_over_c_is_the_flow_at_the_robot() -> None:
    params = _params()
    u = params.sensor.upstream
    field = CurrentField(params.current)
    sensor = UpstreamFlowSensor(params, field, np.random.default_rng(4))
    lead = u.distance / params.current.advection_speed
    samples = []
    for k in range(int(10.0 / 0.004)):
        t = k * 0.004
        tm, v = sensor.latest(t)
        if tm >= 0.0 and (not samples or tm > samples[-1][0]):
            assert t >= tm + u.latency - 1e-9  # it reached the controller after its latency
            samples.append((tm, v))
    tm = np.array([s[0] for s in samples])
    v = np.array([s[1] for s in samples])
    assert tm.size > 0.9 * 10.0 * u.rate
    at_robot = np.array([field.at(x + lead)[0] for x in tm])
    residual = v - at_robot
    assert abs(float(np.std(residual)) - u.noise) < 0.2 * u.noise
    assert float(np.max(np.abs(residual))) < 5.0 * u.noise
    # not shifted, the reading is far from the flow at the robot (the pushes are seen ahead)
    unshifted = v - np.array([field.at(x)[0] for x in tm])
    assert float(np.max(np.abs(unshifted))) > 10.0 * u.noise


def test_simulator_readings_carry_the_upstream_sample_and_the_forecast_advects_it() -> None:
    params = _params().with_overrides(sensor={"upstream": {"noise": 0.0}})
    sim = Simulator(params, seed=1, log_every=0)
    r = sim.reset()
    fc = UpstreamForecast(params, 91, 0.05)
    cmd = sim.holding_command()
    lead = params.sensor.upstream.distance / params.current.advection_speed
    field = CurrentField(params.current)
    for _ in range(int(4.0 / 0.004)):
        r = sim.step(cmd, 4)
        fc.observe(r.t, 0.0, r)
    assert r.upstream_time <= r.t - params.sensor.upstream.latency + 1e-9
    out = np.zeros(91)
    fc.window(r.t, out)
    # the forecast for the next (lead - latency) seconds is the true flow at the robot then
    known = np.arange(91) * 0.05 <= lead - params.sensor.upstream.latency - 0.1
    truth = np.array([field.at(r.t + i * 0.05)[0] for i in range(91)])
    assert known.sum() > 20
    # linear interpolation between samples 1/rate apart: error <= h^2/8 max|v''|; the pushes' half
    # cosine rise has |v''| <= peak (pi / rise)^2 / 2
    h = 1.0 / params.sensor.upstream.rate
    c = params.current
    vdd = max(abs(pk) * (math.pi / tr) ** 2 / 2 for pk, tr in zip(c.pulse_peak_x, c.pulse_rise, strict=True))
    np.testing.assert_allclose(out[known], truth[known], atol=h * h / 8 * vdd + 1e-9)
    assert np.ptp(truth[known]) > 0.1  # a push passes inside that window


def test_the_forecast_holds_the_flow_at_the_robot_where_the_sensor_has_not_read_yet() -> None:
    # a run starts with a push already between the sensor and the robot: the sensor's first reading
    # (the water that arrives lead seconds later) says nothing of the flow before then
    from types import SimpleNamespace

    params = _params()
    lead = params.sensor.upstream.distance / params.current.advection_speed
    fc = UpstreamForecast(params, 91, 0.05)
    out = np.zeros(91)
    fc.observe(0.0, -0.15, SimpleNamespace(upstream_time=-1.0, upstream_velocity=0.0))  # no sample yet
    assert np.all(fc.window(0.0, out) == -0.15)
    fc.observe(0.1, -0.15, SimpleNamespace(upstream_time=0.0, upstream_velocity=0.0))
    fc.observe(0.2, -0.14, SimpleNamespace(upstream_time=0.1, upstream_velocity=0.0))
    fc.window(0.2, out)
    tau = 0.2 + np.arange(91) * 0.05
    before = tau < lead - 1e-9  # water that passed the sensor before its first reading
    assert before.sum() > 30
    np.testing.assert_allclose(out[before], -0.14)
    np.testing.assert_allclose(out[tau >= lead + 0.1 + 1e-9], 0.0)  # the readings, advected
