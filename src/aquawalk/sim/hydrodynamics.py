"""Hydrodynamic forces on the twin: damping on the velocity relative to the current, Morison inertia.

Per body ``b`` (trunk, boom, the two parts of each leg), with ``v_rel = v_fluid - v_b`` at the
body's centre of mass (Eq 4, physical sign, see :mod:`aquawalk.hydro.uip`)::

    F_b = D_b(v_rel) + (rho V_b + m'_b) dv_fluid/dt

- Trunk: ``D = (X_u + X_u|u| |v_rel|) v_rel`` per axis, X_u and X_u|u| from ``[body]`` along x,
  scaled by ``robot.trunk_damping_z_ratio`` along z.
- Boom and leg parts: cylinders in cross-flow. Quadratic coefficient ``1/2 rho C_d d l``; linear
  coefficient that times ``v_c = X_u / X_u|u|`` of the trunk (the speed at which the trunk's
  CFD fit has equal linear and quadratic parts, 0.138 m/s), for want of a measured value. For a
  leg only the component of ``v_rel`` normal to the leg axis is damped; the boom (along y) sees
  all of x and z.
- Morison inertia term ``(rho V + m') a_fluid``: Froude-Krylov (``rho V = m (1 - lambda)``) plus
  added mass, zero in a steady current; x and z components.

The added mass itself is in the model's inertia (see :mod:`aquawalk.sim.model`); buoyancy is
``gravcomp``. These coefficients go into the model (:func:`water_bodies`, written as the MJCF's
``<custom>`` fields, :mod:`aquawalk.water.mjcf`); the law that applies them at every physics
step is :mod:`aquawalk.water.law`. In still water every term is ``-c |v| v`` or ``-c v`` with
``c >= 0``: the fluid never adds energy.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from ..params import Params
from ..robot import mass_properties

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class DampingCoefficients:
    """Linear (N s/m) and quadratic (N s^2/m^2) damping and Morison mass (kg) of one body."""

    linear_x: float
    quadratic_x: float
    linear_z: float
    quadratic_z: float
    morison_mass_x_kg: float
    morison_mass_z_kg: float


def crossover_speed(params: Params) -> float:
    """``v_c = X_u / X_u|u|`` of the trunk, m/s (0 when the trunk has no quadratic damping)."""
    b = params.body
    return b.linear_damping / b.quadratic_damping if b.quadratic_damping > 0.0 else 0.0


def body_coefficients(params: Params) -> dict[str, DampingCoefficients]:
    """Coefficients by part: ``trunk``, ``boom``, ``leg_upper``, ``leg_lower`` (each leg alike).

    For the leg parts ``*_x`` are the cross-flow coefficients (normal to the leg axis) and
    ``*_z`` are zero (no axial drag).
    """
    rho = params.fluid.density
    b, r, leg = params.body, params.robot, params.robot.leg
    mp = mass_properties(params)
    vc = crossover_speed(params)
    zr = r.trunk_damping_z_ratio
    trunk = DampingCoefficients(
        linear_x=b.linear_damping,
        quadratic_x=b.quadratic_damping,
        linear_z=zr * b.linear_damping,
        quadratic_z=zr * b.quadratic_damping,
        morison_mass_x_kg=b.mass * (1.0 - b.buoyancy_factor) + mp.trunk_added_mass_x_kg,
        morison_mass_z_kg=b.mass * (1.0 - b.buoyancy_factor) + mp.trunk_added_mass_z_kg,
    )
    qb = 0.5 * rho * r.boom.drag_coefficient * r.boom.diameter * r.boom.wetted_length
    boom_m = r.boom.mass * (1.0 - r.boom.buoyancy_factor) + r.boom.added_mass
    boom = DampingCoefficients(qb * vc, qb, qb * vc, qb, boom_m, boom_m)
    q_per_m = 0.5 * rho * leg.drag_coefficient * leg.diameter
    q_up = q_per_m * leg.upper_length
    q_lo = q_per_m * leg.lower_length
    m_up = mp.upper_leg_mass_kg * (1.0 - leg.buoyancy_factor) + mp.upper_leg_added_mass_kg
    m_lo = mp.lower_leg_mass_kg * (1.0 - leg.buoyancy_factor) + mp.lower_leg_added_mass_kg
    return {
        "trunk": trunk,
        "boom": boom,
        "leg_upper": DampingCoefficients(q_up * vc, q_up, 0.0, 0.0, m_up, m_up),
        "leg_lower": DampingCoefficients(q_lo * vc, q_lo, 0.0, 0.0, m_lo, m_lo),
    }


def locked_drag_n(params: Params, speed_mps: float) -> float:
    """Drag (N) on the whole robot, legs vertical and locked, towed along x at ``speed`` in still water.

    Sum over trunk, boom and the four leg parts of ``(X_lin + X_quad |u|) u`` (all move at u).
    """
    c = body_coefficients(params)
    u = abs(speed_mps)
    total = 0.0
    for name, n in (("trunk", 1), ("boom", 1), ("leg_upper", 2), ("leg_lower", 2)):
        total += n * (c[name].linear_x + c[name].quadratic_x * u) * u
    return math.copysign(total, speed_mps)


def water_bodies(params: Params) -> dict[str, dict[str, object]]:
    """The water's coefficients of each body of the twin (:data:`aquawalk.water.law.WATER_COEFFICIENTS`),
    by body name, from :func:`body_coefficients` and the trunk's rotational damping
    (:func:`aquawalk.robot.trunk_pitch_hydrodynamics`, about the trunk's y: the twin is planar,
    so it has no lateral coefficients and no lateral degree of freedom to use them).

    Trunk and boom: drag per body axis (x and z); each leg part: cross-flow drag of a cylinder
    along its axis; Morison masses along x and z. The free mount's sole plates feel no water (2 %
    of a leg's mass, 0.1 m long next to the floor). The centres of buoyancy are the centres of
    mass (buoyancy acts through ``gravcomp``, see :mod:`aquawalk.sim.model`).
    """
    from ..robot import trunk_pitch_hydrodynamics
    from ..water.law import KIND_BOX, KIND_CYLINDER

    c = body_coefficients(params)
    pitch = trunk_pitch_hydrodynamics(params)
    t, b = c["trunk"], c["boom"]

    def box(k: DampingCoefficients) -> dict[str, object]:
        return {
            "kind": KIND_BOX,
            "linear": (k.linear_x, 0.0, k.linear_z),
            "quadratic": (k.quadratic_x, 0.0, k.quadratic_z),
            "morison": (k.morison_mass_x_kg, 0.0, k.morison_mass_z_kg),
        }

    out: dict[str, dict[str, object]] = {"trunk": box(t), "boom": box(b)}
    out["trunk"]["angular_linear"] = (0.0, pitch.linear_nms, 0.0)
    out["trunk"]["angular_quadratic"] = (0.0, pitch.quadratic_nms2, 0.0)
    for i in (1, 2):
        for part, k in (("upper", c["leg_upper"]), ("lower", c["leg_lower"])):
            out[f"leg{i}_{part}"] = {
                "kind": KIND_CYLINDER,
                "linear": (k.linear_x, 0.0, 0.0),
                "quadratic": (k.quadratic_x, 0.0, 0.0),
                "morison": (k.morison_mass_x_kg, 0.0, k.morison_mass_z_kg),
            }
    return out


__all__ = ["DampingCoefficients", "body_coefficients", "crossover_speed", "locked_drag_n", "water_bodies"]
