"""The quadruped's bodies from its parameters: masses, displaced volumes, centres of buoyancy,
added masses, drag and rotational damping, each from the geometry (docs/quadruped.md).

Bodies: ``trunk`` (the hull and its float, one rigid body) and, per leg ``k`` in :data:`LEGS`,
``{k}_hip`` (the abduction link), ``{k}_thigh`` and ``{k}_shank`` (with its foot).

Sources of the coefficients:

- trunk: its envelope, the bounding box of hull and float (flush by default, so the box is
  exact); added mass along each axis from DNV-RP-C205 Table A-2 through the project's box
  estimate (:func:`aquawalk.identify.added_mass_table.box_added_mass`, the one Table 1 uses for
  the biped's hip); quadratic drag ``1/2 rho C_d A`` on each face with ``C_d =
  quadruped.trunk_drag_coefficient`` (1.05, a cube face-on); the rotational added inertia and
  damping by the strip estimate the biped's trunk pitch uses
  (:class:`aquawalk.robot.PitchHydrodynamics`) about each of the three axes;
- links: cylinders across their axis, ``C_m = 1`` (Table 1's legs,
  :func:`~aquawalk.identify.added_mass_table.cylinder_added_mass`), drag ``1/2 rho C_d d l``; the
  foot a sphere (``C_m = 0.5``, ``C_d = 0.47``, the fluid sensor's sphere values);
- linear drag everywhere: the quadratic coefficient times ``quadruped.linear_drag_speed``.
"""

from __future__ import annotations

import dataclasses
import math

from ..identify.added_mass_table import box_added_mass, cylinder_added_mass
from ..params import Params

Vec3 = tuple[float, float, float]

#: the legs: front left, front right, hind left, hind right
LEGS: tuple[str, ...] = ("fl", "fr", "hl", "hr")
#: added-mass coefficient of a sphere (potential flow)
SPHERE_CM = 0.5
#: drag coefficient of a sphere (subcritical Reynolds number)
SPHERE_CD = 0.47


def leg_side(leg: str) -> tuple[float, float]:
    """``(sx, sy)`` of a leg: +1 front / -1 hind, +1 left / -1 right."""
    return (1.0 if leg[0] == "f" else -1.0, 1.0 if leg[1] == "l" else -1.0)


@dataclasses.dataclass(frozen=True)
class Body:
    """One body of the quadruped, SI units, in the body's frame (the trunk's: the hull centre;
    a link's: its joint)."""

    name: str
    mass_kg: float  # dry
    volume_m3: float  # displaced
    com: Vec3  # centre of mass
    cob: Vec3  # centre of buoyancy from the centre of mass
    inertia: Vec3  # dry, about the centre of mass, body axes
    added_mass_kg: Vec3  # per body axis
    added_inertia: Vec3  # about the centre of mass, body axes
    cylinder: bool  # drag of a cylinder along the body's z (else per body axis)
    linear: Vec3
    quadratic: Vec3
    angular_linear: Vec3 = (0.0, 0.0, 0.0)
    angular_quadratic: Vec3 = (0.0, 0.0, 0.0)

    def buoyancy_n(self, rho: float, g: float) -> float:
        return rho * self.volume_m3 * g


def _box_inertia(m: float, a: float, b: float, c: float) -> Vec3:
    return (m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0)


def _rod_inertia(m: float, length: float, radius: float) -> Vec3:
    """A solid cylinder along z."""
    t = m * (3.0 * radius * radius + length * length) / 12.0
    return (t, t, 0.5 * m * radius * radius)


def strip_rotation(extent: Vec3, added: Vec3, linear: Vec3, quadratic: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """Added inertia, linear and quadratic rotational damping about each axis of a box of
    ``extent`` (x, y, z) whose translational added masses and drag per axis are given: the strip
    estimate of :class:`aquawalk.robot.PitchHydrodynamics` about each axis ``i`` with the other
    two ``j, k``: ``J' = (m'_j e_k^2 + m'_k e_j^2) / 12``, ``c_1 = (X_j e_k^2 + X_k e_j^2) / 12``,
    ``c_2 = (Q_j e_k^3 + Q_k e_j^3) / 32``."""
    out: list[list[float]] = [[], [], []]
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        ej, ek = extent[j], extent[k]
        out[0].append((added[j] * ek**2 + added[k] * ej**2) / 12.0)
        out[1].append((linear[j] * ek**2 + linear[k] * ej**2) / 12.0)
        out[2].append((quadratic[j] * ek**3 + quadratic[k] * ej**3) / 32.0)
    return (
        (out[0][0], out[0][1], out[0][2]),
        (out[1][0], out[1][1], out[1][2]),
        (out[2][0], out[2][1], out[2][2]),
    )


def trunk_envelope(params: Params) -> tuple[Vec3, float]:
    """The trunk's envelope box: its extent (x, y, z) and its centre's height above the hull centre."""
    q = params.quadruped
    bottom = min(-q.hull_height / 2, q.float_elevation - q.float_thickness / 2)
    top = max(q.hull_height / 2, q.float_elevation + q.float_thickness / 2)
    return (max(q.hull_length, q.float_length), max(q.hull_width, q.float_width), top - bottom), 0.5 * (
        top + bottom
    )


def trunk_body(params: Params) -> Body:
    """The trunk: hull (its mass at its centre) and float (foam of ``float_density``)."""
    q, rho = params.quadruped, params.fluid.density
    v_hull = q.hull_length * q.hull_width * q.hull_height
    v_float = q.float_length * q.float_width * q.float_thickness
    m_float = q.float_density * v_float
    mass = q.hull_mass + m_float
    e = q.float_elevation
    z_com = m_float * e / mass
    z_cob = v_float * e / (v_hull + v_float)
    hull_i = _box_inertia(q.hull_mass, q.hull_length, q.hull_width, q.hull_height)
    float_i = _box_inertia(m_float, q.float_length, q.float_width, q.float_thickness)
    dh, df = z_com, e - z_com  # parallel axes (about x and y; z is on the axis)
    par = q.hull_mass * dh * dh + m_float * df * df
    inertia = (hull_i[0] + float_i[0] + par, hull_i[1] + float_i[1] + par, hull_i[2] + float_i[2])
    (ex, ey, ez), _ = trunk_envelope(params)
    added = (
        box_added_mass(ex, ey, ez, rho),
        box_added_mass(ey, ex, ez, rho),
        box_added_mass(ez, ex, ey, rho),
    )
    half = 0.5 * rho * q.trunk_drag_coefficient
    quad = (half * ey * ez, half * ex * ez, half * ex * ey)
    lin = (quad[0] * q.linear_drag_speed, quad[1] * q.linear_drag_speed, quad[2] * q.linear_drag_speed)
    added_i, ang_lin, ang_quad = strip_rotation((ex, ey, ez), added, lin, quad)
    return Body(
        name="trunk",
        mass_kg=mass,
        volume_m3=v_hull + v_float,
        com=(0.0, 0.0, z_com),
        cob=(0.0, 0.0, z_cob - z_com),
        inertia=inertia,
        added_mass_kg=added,
        added_inertia=added_i,
        cylinder=False,
        linear=lin,
        quadratic=quad,
        angular_linear=ang_lin,
        angular_quadratic=ang_quad,
    )


def leg_bodies(params: Params, sy: float = 1.0) -> tuple[Body, Body, Body]:
    """One leg's abduction link, thigh and shank (``sy``: +1 a left leg, -1 a right one)."""
    leg, rho, vc = params.quadruped.leg, params.fluid.density, params.quadruped.linear_drag_speed
    half = 0.5 * rho * leg.drag_coefficient
    # the abduction link: a cylinder along y (the pitch motor's can) from the roll axis outwards
    r, length = leg.hip_link_radius, leg.hip_link_length
    v = math.pi * r * r * length
    across = cylinder_added_mass(2.0 * r, length, rho)
    q_across, q_end = half * 2.0 * r * length, half * math.pi * r * r  # the end face: C_d as across
    ix, iy, iz = _rod_inertia(leg.hip_link_mass, length, r)  # along z: rotate to y
    hip = Body(
        name="hip",
        mass_kg=leg.hip_link_mass,
        volume_m3=v,
        com=(0.0, sy * length / 2, 0.0),
        cob=(0.0, 0.0, 0.0),
        inertia=(ix, iz, iy),
        added_mass_kg=(across, 0.0, across),
        added_inertia=(0.0, 0.0, 0.0),
        cylinder=False,
        linear=(q_across * vc, q_end * vc, q_across * vc),
        quadratic=(q_across, q_end, q_across),
    )

    def link(name: str, mass: float, radius: float, length: float, foot: float) -> Body:
        v_rod = math.pi * radius * radius * length
        v_foot = 4.0 / 3.0 * math.pi * foot**3
        vol = v_rod + v_foot
        z = -(v_rod * length / 2 + v_foot * length) / vol  # uniform density: the volume's centroid
        m_across = cylinder_added_mass(2.0 * radius, length, rho) + SPHERE_CM * rho * v_foot
        q = half * 2.0 * radius * length + 0.5 * rho * SPHERE_CD * math.pi * foot * foot
        return Body(
            name=name,
            mass_kg=mass,
            volume_m3=vol,
            com=(0.0, 0.0, z),
            cob=(0.0, 0.0, 0.0),
            inertia=_rod_inertia(mass, length, radius),
            added_mass_kg=(m_across, m_across, SPHERE_CM * rho * v_foot),
            added_inertia=(0.0, 0.0, 0.0),
            cylinder=True,
            linear=(q * vc, 0.0, 0.0),
            quadratic=(q, 0.0, 0.0),
        )

    thigh = link("thigh", leg.thigh_mass, leg.thigh_radius, leg.thigh_length, 0.0)
    shank = link("shank", leg.shank_mass, leg.shank_radius, leg.shank_length, leg.foot_radius)
    return hip, thigh, shank


@dataclasses.dataclass(frozen=True)
class Summary:
    """The whole quadruped's masses and buoyancy (docs/quadruped.md)."""

    mass_kg: float
    volume_m3: float
    net_weight_n: float
    weight_n: float
    added_mass_z_kg: float  # the trunk's heave added mass plus the links' (in their bodies)

    @property
    def net_weight_fraction(self) -> float:
        return self.net_weight_n / self.weight_n

    @property
    def apparent_mass_z_kg(self) -> float:
        return self.mass_kg + self.added_mass_z_kg


def summary(params: Params) -> Summary:
    """Totals over the trunk and the four legs."""
    rho, g = params.fluid.density, params.fluid.gravity
    trunk = trunk_body(params)
    links = leg_bodies(params)
    mass = trunk.mass_kg + 4 * sum(b.mass_kg for b in links)
    volume = trunk.volume_m3 + 4 * sum(b.volume_m3 for b in links)
    added = trunk.added_mass_kg[2] + 4 * sum(link_added_mass(b) for b in links)
    return Summary(mass, volume, (mass - rho * volume) * g, mass * g, added)


def link_added_mass(body: Body) -> float:
    """The added mass a link carries in its body mass (isotropic in MuJoCo): its cross-flow value."""
    return max(body.added_mass_kg[0], body.added_mass_kg[1])


__all__ = [
    "LEGS",
    "Body",
    "Summary",
    "leg_bodies",
    "leg_side",
    "link_added_mass",
    "strip_rotation",
    "summary",
    "trunk_body",
    "trunk_envelope",
]
