"""The UIP and the Uzmp in 3-D (Eq 4-8, 14, 24 per horizontal axis): the planar law as the x-only
case, Kajita's limit in both axes, a current from any heading, the damping on |v| v, hand numbers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aquawalk.errors import ParameterError
from aquawalk.hydro import (
    UnderwaterPendulum,
    current_velocity,
    damping_force,
    heading_unit,
    horizontal_damping_force,
)

UIP = UnderwaterPendulum.from_params()
#: a body with lateral damping magnitudes of its own (Y_v, Y_v|v|)
ANISO = dataclasses.replace(UIP, lateral_linear_damping=30.0, lateral_quadratic_damping=200.0)
TIGHT = {"rtol": 1e-14, "atol": 1e-16}


def _on_x(a: np.ndarray) -> np.ndarray:
    return np.stack([a, np.zeros_like(a)], axis=-1)


def _on_y(a: np.ndarray) -> np.ndarray:
    return np.stack([np.zeros_like(a), a], axis=-1)


def _random_states(seed: int, n: int = 200) -> tuple[np.ndarray, ...]:
    return tuple(np.random.default_rng(seed).normal(scale=0.2, size=(5, n)))


@pytest.mark.parametrize("uip", [UIP, ANISO, UIP.damping_only()], ids=["table2", "lateral", "damping-only"])
def test_flow_along_x_is_the_planar_law(uip: UnderwaterPendulum) -> None:
    x, xd, xdd, p, vf = _random_states(1)
    acc = uip.acceleration_xy(_on_x(x), _on_x(xd), _on_x(p), _on_x(vf))
    np.testing.assert_allclose(acc[:, 0], uip.acceleration(x, xd, p, vf), **TIGHT)
    uz = uip.uzmp_xy(_on_x(x), _on_x(xd), _on_x(xdd), _on_x(vf))
    np.testing.assert_allclose(uz[:, 0], uip.uzmp(x, xd, xdd, vf), **TIGHT)
    np.testing.assert_allclose(uip.uzmp_aux_xy(_on_x(vf))[:, 0], uip.uzmp_aux(vf), **TIGHT)
    np.testing.assert_allclose(uip.damping_xy(_on_x(vf))[:, 0], uip.damping(vf), **TIGHT)
    # nothing happens along y
    for arr in (acc, uz, uip.uzmp_aux_xy(_on_x(vf))):
        np.testing.assert_array_equal(arr[:, 1], 0.0)
    # a current toward 0 deg is the planar v > 0, toward 180 deg the planar v < 0
    speed = np.abs(vf)
    np.testing.assert_allclose(uip.uzmp_aux_heading(speed, 0.0)[:, 0], uip.uzmp_aux(speed), **TIGHT)
    np.testing.assert_allclose(uip.uzmp_aux_heading(speed, 180.0)[:, 0], uip.uzmp_aux(-speed), **TIGHT)
    # the slip limit along x
    assert uip.slip_velocity_limit_heading(0.0) == pytest.approx(uip.slip_velocity_limit(), rel=1e-14)
    assert uip.slip_velocity_limit_heading(180.0) == pytest.approx(uip.slip_velocity_limit(), rel=1e-14)
    for force in (0.0, 1.0, 30.0):
        assert uip.speed_for_drag_heading(force, 0.0) == pytest.approx(uip.speed_for_drag(force), rel=1e-14)


def test_scalar_damping_force_is_the_vector_law_on_x() -> None:
    v = np.linspace(-0.4, 0.4, 81)
    vec = horizontal_damping_force(_on_x(v), 18.6, 134.4)
    np.testing.assert_allclose(vec[:, 0], damping_force(v, 18.6, 134.4), **TIGHT)
    np.testing.assert_array_equal(vec[:, 1], 0.0)
    # and by hand, from Eq 4 on a scalar
    np.testing.assert_allclose(vec[:, 0], (18.6 + 134.4 * np.abs(v)) * v, **TIGHT)


def test_terrestrial_limit_is_kajita_in_both_axes() -> None:
    air = UIP.terrestrial()
    z, g = air.com_height, air.gravity
    rng = np.random.default_rng(2)
    c, cd, cdd, p, vf = rng.normal(size=(5, 60, 2))
    np.testing.assert_allclose(air.uzmp_xy(c, cd, cdd, vf), c - z / g * cdd, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(air.acceleration_xy(c, cd, p, vf), g / z * (c - p), rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(air.uzmp_aux_xy(vf), 0.0)
    # the lateral magnitudes go with the rest of the water
    air_aniso = ANISO.terrestrial()
    np.testing.assert_allclose(air_aniso.uzmp_xy(c, cd, cdd, vf), c - z / g * cdd, rtol=1e-13, atol=1e-13)
    assert math.isinf(air_aniso.slip_velocity_limit_heading(37.0))


@pytest.mark.parametrize("speed", [0.05, 0.15, 0.2, 0.3])
def test_current_from_90_deg_gives_the_planar_numbers_along_y(speed: float) -> None:
    np.testing.assert_array_equal(heading_unit(90.0), [0.0, 1.0])
    aux = UIP.uzmp_aux_heading(speed, 90.0)
    assert aux[0] == 0.0
    assert aux[1] == pytest.approx(float(UIP.uzmp_aux(speed)), rel=1e-14)
    aux_back = UIP.uzmp_aux_heading(speed, 270.0)
    assert aux_back[0] == 0.0
    assert aux_back[1] == pytest.approx(float(UIP.uzmp_aux(-speed)), rel=1e-14)
    # the pendulum moving along y in that current: the planar dynamics and Uzmp, along y
    x, xd, xdd, p, _ = _random_states(3, 50)
    v = current_velocity(speed, 90.0)
    acc = UIP.acceleration_xy(_on_y(x), _on_y(xd), _on_y(p), v)
    np.testing.assert_array_equal(acc[:, 0], 0.0)
    np.testing.assert_allclose(acc[:, 1], UIP.acceleration(x, xd, p, speed), **TIGHT)
    uz = UIP.uzmp_xy(_on_y(x), _on_y(xd), _on_y(xdd), v)
    np.testing.assert_array_equal(uz[:, 0], 0.0)
    np.testing.assert_allclose(uz[:, 1], UIP.uzmp(x, xd, xdd, speed), **TIGHT)
    assert UIP.slip_velocity_limit_heading(90.0) == pytest.approx(UIP.slip_velocity_limit(), rel=1e-14)


def test_uzmp_aux_from_90_deg_hand_number() -> None:
    # 0.7 (18.6 + 134.4 * 0.15) 0.15 / 27.44 along +y; toward 270 deg the planar -0.1483 m of Eq 14
    expected = 0.7 * (18.6 + 134.4 * 0.15) * 0.15 / (4 * 9.8 * 0.7)
    assert UIP.uzmp_aux_heading(0.15, 90.0)[1] == pytest.approx(expected, rel=1e-12)
    assert UIP.uzmp_aux_heading(0.15, 270.0)[1] == pytest.approx(-0.14832, abs=1e-5)


@pytest.mark.parametrize("heading", [17.0, 30.0, 45.0, 123.0, -60.0, 200.0])
def test_isotropic_law_turns_with_the_heading(heading: float) -> None:
    """Isotropic, the pendulum moving along any heading in a current along it is the planar one
    along that line: every vector output is the planar number times the heading's unit vector."""
    x, xd, xdd, p, vf = _random_states(4, 50)
    u = heading_unit(heading)
    line = lambda a: a[:, None] * u  # noqa: E731
    acc = UIP.acceleration_xy(line(x), line(xd), line(p), line(vf))
    np.testing.assert_allclose(acc, line(UIP.acceleration(x, xd, p, vf)), rtol=1e-12, atol=1e-12)
    uz = UIP.uzmp_xy(line(x), line(xd), line(xdd), line(vf))
    np.testing.assert_allclose(uz, line(UIP.uzmp(x, xd, xdd, vf)), rtol=1e-12, atol=1e-12)
    speed = np.abs(vf)
    np.testing.assert_allclose(
        UIP.uzmp_aux_heading(speed, heading), line(UIP.uzmp_aux(speed)), rtol=1e-12, atol=1e-15
    )
    assert UIP.slip_velocity_limit_heading(heading) == pytest.approx(UIP.slip_velocity_limit(), rel=1e-13)


def test_diagonal_flow_is_damped_on_the_speed_not_per_axis() -> None:
    s = 0.2
    d = UIP.damping_xy(current_velocity(s, 45.0))
    planar = float(UIP.damping(s))
    # |D| of a 45 deg current is the planar drag at the same speed, along the flow
    assert math.hypot(*d) == pytest.approx(planar, rel=1e-13)
    np.testing.assert_allclose(d, planar / math.sqrt(2.0) * np.ones(2), rtol=1e-13)
    # damping each axis on its own speed |v_i| would be weaker by X_u|u| s^2 (1 - 1/sqrt 2)
    per_axis = damping_force(np.full(2, s / math.sqrt(2.0)), 18.6, 134.4)
    gap = 134.4 * s * s * (1.0 - 1.0 / math.sqrt(2.0))
    assert math.hypot(*d) - math.hypot(*per_axis) == pytest.approx(gap, rel=1e-10)
    assert gap > 1.5  # N: 1.575 N out of 9.096 N, not a rounding matter


def test_hand_computed_uzmp() -> None:
    # CoM (0.05, -0.02) m moving at (0.04, 0.03) m/s, accelerating (0.1, -0.2) m/s^2, in a current
    # (-0.1, 0.05) m/s: v_rel = (-0.14, 0.02), |v_rel| = sqrt(0.02) = 0.141421 m/s,
    # D = (18.6 + 134.4 * 0.141421) v_rel = 37.6070 v_rel = (-5.26498, 0.75214) N
    vrel = (-0.14, 0.02)
    k = 18.6 + 134.4 * math.sqrt(0.14**2 + 0.02**2)
    w, z, mm = 4 * 9.8 * 0.7, 0.7, 4.0 + 4.2
    expected = (
        0.05 - z * mm * 0.1 / w + z * k * vrel[0] / w,
        -0.02 - z * mm * -0.2 / w + z * k * vrel[1] / w,
    )
    got = UIP.uzmp_xy((0.05, -0.02), (0.04, 0.03), (0.1, -0.2), (-0.1, 0.05))
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    np.testing.assert_allclose(got, [-0.10523, 0.04102], atol=1e-5)
    # and the dynamics under that Uzmp as the ground point give back the acceleration (Eq 6 <-> 8)
    acc = UIP.acceleration_xy((0.05, -0.02), (0.04, 0.03), got, (-0.1, 0.05))
    np.testing.assert_allclose(acc, [0.1, -0.2], atol=1e-12)


def test_uzmp_of_the_3d_dynamics_is_the_input() -> None:
    rng = np.random.default_rng(5)
    c, cd, p, vf = rng.normal(scale=0.2, size=(4, 100, 2))
    for uip in (UIP, ANISO):
        cdd = uip.acceleration_xy(c, cd, p, vf)
        np.testing.assert_allclose(uip.uzmp_xy(c, cd, cdd, vf), p, atol=1e-12)


def test_lateral_coefficients_make_the_slip_limit_depend_on_the_heading() -> None:
    along_y = dataclasses.replace(UIP, linear_damping=30.0, quadratic_damping=200.0)
    assert ANISO.slip_velocity_limit_heading(0.0) == pytest.approx(UIP.slip_velocity_limit(), rel=1e-14)
    assert ANISO.slip_velocity_limit_heading(90.0) == pytest.approx(along_y.slip_velocity_limit(), rel=1e-14)
    # Eq 24 by hand along y: 200 v^2 + 30 v = 0.8 * 27.44
    vy = (-30.0 + math.sqrt(30.0**2 + 4 * 200.0 * 0.8 * 27.44)) / (2 * 200.0)
    assert ANISO.slip_velocity_limit_heading(270.0) == pytest.approx(vy, rel=1e-12)
    limits = [ANISO.slip_velocity_limit_heading(h) for h in (0.0, 30.0, 45.0, 60.0, 90.0)]
    assert np.all(np.diff(limits) < 0)  # the stiffer y damping lowers the limit as the flow turns to y
    friction = 0.8 * 27.44
    for h in (30.0, 45.0, 60.0, 135.0):
        s = ANISO.slip_velocity_limit_heading(h)
        d = ANISO.damping_xy(current_velocity(s, h))
        assert math.hypot(*d) == pytest.approx(friction, rel=1e-12)  # the definition of Eq 24
        # and the drag no longer points along the flow: D_y / D_x = (Y_v + Y_v|v| s) / (X_u + X_u|u| s) tan h
        ratio = (30.0 + 200.0 * s) / (18.6 + 134.4 * s) * math.tan(math.radians(h))
        assert d[1] / d[0] == pytest.approx(ratio, rel=1e-12)


def test_still_water_drag_never_adds_energy_in_3d() -> None:
    u = np.random.default_rng(6).normal(scale=0.3, size=(500, 2))
    for uip in (UIP, ANISO):
        power = np.sum(uip.damping_xy(-u) * u, axis=-1)
        assert np.all(power <= 0.0)


def test_headings_are_exact_on_the_axes() -> None:
    np.testing.assert_array_equal(
        heading_unit([0.0, 90.0, 180.0, 270.0, 360.0, -90.0, 450.0]),
        [[1, 0], [0, 1], [-1, 0], [0, -1], [1, 0], [0, -1], [0, 1]],
    )
    np.testing.assert_allclose(heading_unit(30.0), [math.sqrt(3) / 2, 0.5], rtol=1e-15)
    np.testing.assert_allclose(current_velocity(0.2, 135.0), [-0.2 / math.sqrt(2), 0.2 / math.sqrt(2)])


@pytest.mark.parametrize(
    ("call", "field", "text"),
    [
        (lambda: UIP.uzmp_xy((0.0, 0.0, 0.0), (0, 0), (0, 0)), "com", "trailing axis of 2"),
        (lambda: UIP.uzmp_xy((0, 0), (0, 0), (0, 0), (math.nan, 0.0)), "v_fluid", "finite"),
        (lambda: UIP.acceleration_xy((0, 0), 0.1, (0, 0)), "com_vel", "trailing axis of 2"),
        (lambda: UIP.acceleration_xy((0, 0), (0, 0), (0, math.inf)), "zmp", "finite"),
        (lambda: UIP.uzmp_aux_xy("fast"), "v_fluid", "numbers"),
        (lambda: UIP.uzmp_aux_heading(-0.1, 0.0), "speed", ">= 0"),
        (lambda: UIP.uzmp_aux_heading(0.1, math.nan), "heading_deg", "finite"),
        (lambda: UIP.slip_velocity_limit_heading(math.inf), "heading_deg", "finite"),
        (lambda: UIP.speed_for_drag_heading(-1.0, 0.0), "force", ">= 0"),
        (lambda: horizontal_damping_force((0.1, 0.0), -18.6, 134.4), "linear", ">= 0"),
        (lambda: horizontal_damping_force((0.1, 0.0), 18.6, (1.0, 2.0, 3.0)), "quadratic", "pair"),
        (lambda: dataclasses.replace(UIP, lateral_linear_damping=-1.0), "lateral_linear_damping", ">= 0"),
    ],
)
def test_bad_inputs_name_the_field_value_and_range(call: object, field: str, text: str) -> None:
    with pytest.raises(ParameterError) as err:
        call()  # type: ignore[operator]
    assert err.value.name == field
    assert text in err.value.valid
    assert str(err.value).startswith(f"{field} = ")
