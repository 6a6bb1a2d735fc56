"""The UIP with thrust (hydro/thrust.py): reduction to Eq 6-9 and 24, limits, linearization."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from aquawalk.cli.main import main
from aquawalk.hydro import UnderwaterPendulum
from aquawalk.hydro.thrust import ThrustPendulum
from aquawalk.params import Params


@pytest.fixture
def tp() -> ThrustPendulum:
    return ThrustPendulum.from_params(Params())


def test_zero_thrust_is_the_paper_model(tp: ThrustPendulum) -> None:
    uip = tp.uip
    rng = np.random.default_rng(1)
    x, xd, xdd, vf, p = rng.normal(size=(5, 50)) * [[0.1], [0.3], [1.0], [0.2], [0.1]]
    np.testing.assert_allclose(
        tp.uzmp(x, xd, xdd, 0.0, 0.0, vf), uip.uzmp(x, xd, xdd, vf), rtol=0, atol=1e-15
    )
    np.testing.assert_allclose(
        tp.acceleration(x, xd, p, 0.0, 0.0, vf), uip.acceleration(x, xd, p, vf), atol=1e-14
    )
    for speed in (0.0, 0.02, 0.3):
        lin, ref = tp.linearize(speed), uip.linearize(speed)
        assert lin.velocity_gain_s == ref.velocity_gain_s
        assert lin.acceleration_gain_s2 == ref.acceleration_gain_s2
        assert lin.offset_m == pytest.approx(ref.offset_m, abs=1e-16)
        assert lin.thrust_x_gain_m_per_n == pytest.approx(uip.com_height / uip.net_weight_n)
    # Eq 24 bit for bit
    assert tp.slip_velocity_limit(0.0, 0.0) == uip.slip_velocity_limit()
    assert tp.min_thrust_for_walk(0.9 * uip.slip_velocity_limit()).magnitude_n == 0.0


def test_thrust_cancelling_drag_puts_uzmp_under_the_com(tp: ThrustPendulum) -> None:
    """At steady speed a forward thrust at the CoM equal to the drag leaves no moment, no friction."""
    v = 0.5
    drag = -float(tp.uip.damping(-v))
    assert float(tp.uzmp(0.2, v, 0.0, drag, 0.0)) == pytest.approx(0.2, abs=1e-12)
    assert float(tp.ground_force_x(v, 0.0, drag)) == pytest.approx(0.0, abs=1e-12)
    # a thrust above the CoM tips the Uzmp forward by its extra arm
    high = dataclasses.replace(tp, point_z_m=0.1)
    assert float(high.uzmp(0.0, v, 0.0, drag, 0.0)) == pytest.approx(0.1 * drag / tp.uip.net_weight_n)


def test_terrestrial_limit_with_vertical_thrust() -> None:
    """lambda 1, m' 0, no damping: Kajita's ZMP with gravity reduced by an upward thrust."""
    uip = UnderwaterPendulum.from_params(Params()).terrestrial()
    tp = ThrustPendulum(uip)
    m, g, z = uip.mass, uip.gravity, uip.com_height
    tz = 10.0
    assert float(tp.uzmp(0.0, 0.3, 1.0, 0.0, tz)) == pytest.approx(-z * m * 1.0 / (m * g - tz))
    with pytest.raises(ValueError, match="thrust_z"):
        tp.uzmp(0.0, 0.0, 0.0, 0.0, m * g)


def test_dynamics_and_uzmp_agree(tp: ThrustPendulum) -> None:
    """Eq 6 with thrust puts the Uzmp of Eq 8 with thrust at the ground point (Eq 7)."""
    tpo = dataclasses.replace(tp, point_x_m=0.05, point_z_m=-0.1)
    rng = np.random.default_rng(2)
    x, xd, p, tx, tz, vf = rng.normal(size=(6, 30)) * [[0.1], [0.3], [0.1], [20.0], [10.0], [0.1]]
    xdd = tpo.acceleration(x, xd, p, tx, tz, vf)
    np.testing.assert_allclose(tpo.uzmp(x, xd, xdd, tx, tz, vf), p, atol=1e-12)


def test_slip_limit_with_thrust(tp: ThrustPendulum) -> None:
    uip = tp.uip
    base = uip.slip_velocity_limit()
    for tx, tz in ((10.0, 0.0), (0.0, -20.0), (15.0, -15.0), (0.0, 10.0), (-5.0, 0.0)):
        v = tp.slip_velocity_limit(tx, tz)
        drag = uip.linear_damping * v + uip.quadratic_damping * v * v
        assert abs(drag - tx) == pytest.approx(uip.friction * (uip.net_weight_n - tz), rel=1e-12)
        assert (v > base) == (tx - uip.friction * tz > 0)
    # backwards thrust beyond friction: no speed holds; forward beyond friction: standing slides
    assert tp.slip_velocity_limit(-30.0, 0.0) == 0.0
    low, high = tp.slip_velocity_range(30.0, 0.0)
    assert 0.0 < low < high


def test_min_thrust_for_walk_is_the_least(tp: ThrustPendulum) -> None:
    v = 0.5
    m = tp.min_thrust_for_walk(v)
    assert m.magnitude_n == pytest.approx(math.hypot(m.x_n, m.z_n))
    assert m.x_n > 0 and m.z_n < 0
    assert tp.slip_velocity_limit(m.x_n, m.z_n) == pytest.approx(v, rel=1e-9)
    # every thrust 1 % weaker, in any direction, lets the feet slide at v
    for ang in np.linspace(-math.pi, math.pi, 73):
        tx, tz = 0.99 * m.magnitude_n * math.cos(ang), 0.99 * m.magnitude_n * math.sin(ang)
        assert tp.slip_velocity_limit(tx, tz) < v
    back = tp.min_thrust_for_walk(-v)
    assert back.x_n == -m.x_n and back.z_n == m.z_n


def test_linearization_against_finite_differences(tp: ThrustPendulum) -> None:
    tpo = dataclasses.replace(tp, point_x_m=0.04, point_z_m=0.08)
    speed, direction, acc, tx0, tz0 = 0.4, 1.0, 0.3, 12.0, -8.0
    lin = tpo.linearize(speed, direction, thrust_x=tx0, thrust_z=tz0, acceleration=acc)
    x0 = 0.1
    op = np.array([x0, direction * speed, acc, tx0, tz0])

    def f(s: np.ndarray) -> float:
        return float(tpo.uzmp(s[0], s[1], s[2], s[3], s[4]))

    h = 1e-6
    grads = []
    for k in range(5):
        e = np.zeros(5)
        e[k] = h
        grads.append((f(op + e) - f(op - e)) / (2 * h))
    assert grads[0] == pytest.approx(1.0, abs=1e-8)
    assert lin.velocity_gain_s == pytest.approx(grads[1], rel=1e-6)
    assert lin.acceleration_gain_s2 == pytest.approx(grads[2], rel=1e-6)
    assert lin.thrust_x_gain_m_per_n == pytest.approx(grads[3], rel=1e-6)
    assert lin.thrust_z_gain_m_per_n == pytest.approx(grads[4], rel=1e-6)
    gains = np.array(
        [
            1.0,
            lin.velocity_gain_s,
            lin.acceleration_gain_s2,
            lin.thrust_x_gain_m_per_n,
            lin.thrust_z_gain_m_per_n,
        ]
    )
    assert float(gains @ op) + lin.offset_m == pytest.approx(f(op), abs=1e-14)
    ss = tpo.discrete_state_space(speed, 0.05, thrust_z=tz0)
    assert ss.D[0, 0] == pytest.approx(lin.thrust_x_gain_m_per_n)
    assert ss.jerk.C[0, 1] == pytest.approx(tpo.linearize(speed, thrust_z=tz0).velocity_gain_s)


def test_analyze_thrust_keys(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert "slip_velocity_limit_with_thrust_mps" not in plain and "min_thrust_for_walk_n" not in plain
    assert main(["analyze", "--json", "--thrust-x", "10", "--thrust-z", "-5", "--walk-speed", "0.5"]) == 0
    out = json.loads(capsys.readouterr().out)
    tp = ThrustPendulum.from_params(Params())
    assert out["slip_velocity_limit_with_thrust_mps"] == tp.slip_velocity_limit(10.0, -5.0)
    assert out["slip_velocity_limit_with_thrust_mps"] > out["slip_velocity_limit_mps"]
    m = tp.min_thrust_for_walk(0.5)
    assert (out["min_thrust_for_walk_n"], out["min_thrust_for_walk_x_n"], out["min_thrust_for_walk_z_n"]) == (
        m.magnitude_n,
        m.x_n,
        m.z_n,
    )
    assert main(["analyze", "--thrust-z", "30"]) == 2
    assert "--thrust-z = 30.0: must be < the net weight" in capsys.readouterr().err
    assert main(["analyze", "--walk-speed", "inf"]) == 2
    assert "--walk-speed = inf: must be in [-10, 10] m/s" in capsys.readouterr().err
