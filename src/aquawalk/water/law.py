"""The water's force on each body of a robot: Eq 4 with the Morison term, per body, in 3-D.

Per body ``b`` with its centre of mass at ``c_b``, frame ``R_b`` (columns: the body's axes in
the world), velocity ``v_b`` and angular velocity ``w_b`` (world), in a current of velocity
``v_f`` and acceleration ``a_f`` (uniform in space), the relative flow ``u = v_f - v_b`` and
``u' = R_b^T u`` in the body's axes:

- ``box`` bodies (trunk, boom): per body axis ``i``,
  ``F'_i = (X_i + X|i| |u'_i|) u'_i + M_i (R_b^T a_f)_i`` (Eq 4 per axis, physical sign: the
  drag pulls the body along with the water, so in still water it opposes the motion);
- ``cylinder`` bodies (the leg parts, axis along the body's z): cross-flow drag on the part of
  ``u`` normal to the axis, ``u_n = u - (u . z_b) z_b``: ``F = (X + X|u| |u_n|) u_n``, no axial
  drag; the Morison term per body axis as for a box;
- every body: rotational damping per body axis ``T'_i = -(K_i + K|i| |w'_i|) w'_i``
  (``w' = R_b^T w_b``: a uniform current does not rotate), and, where the centre of buoyancy
  ``c_B`` is offset from the centre of mass, the moment of the buoyant lift ``B`` about it,
  ``(R_b r_B) x (0, 0, B)`` (the lift itself acts through MuJoCo's ``gravcomp`` at ``c_b``).

``M_i = rho V + m'_i`` (Froude-Krylov plus added mass): zero effect in a steady current. The
added mass itself is in the model's inertia, buoyancy in ``gravcomp`` (see
:mod:`aquawalk.sim.model`). In still water every drag term is ``-c |u| u`` or ``-c u`` with
``c >= 0``: the fluid never adds energy.

The wrench ``(F, T)`` acts at ``c_b`` and enters the equations of motion as generalized force
``J_b^T (F, T)`` (:func:`aquawalk.kinematics.add_wrench`), from MuJoCo's own kinematics. The planar biped's
forces are the x-z special case (docs/physics.md).

The current (:func:`current_at`): a constant velocity plus plate-push pulses (start ``t0``,
rise ``tr``, duration ``T``, peak ``p``; a half-cosine rise and fall, Fig 24)::

    s(t) = (1 - cos(pi (t - t0) / tr)) / 2         t0 <= t < t0 + tr
         = 1                                       t0 + tr <= t < t0 + T - tr
         = (1 + cos(pi (t - t0 - T + tr) / tr)) / 2  t0 + T - tr <= t < t0 + T

contributing ``p s(t)`` to the velocity and ``p s'(t)`` to the acceleration.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable
from ..kinematics import CHAIN_SLOTS, add_wrench, body_velocity
from ..records import f8, record_type

FloatArray = NDArray[np.float64]

#: ``kind`` of a body's drag: per body axis, or cross-flow on a cylinder along the body's z
KIND_BOX, KIND_CYLINDER = 0.0, 1.0

#: the coefficients of one body's water (float64 fields: written in the model's MJCF as is)
WATER_COEFFICIENTS = (
    f8("kind", doc="0: drag per body axis (a box); 1: cross-flow drag of a cylinder along the body's z"),
    f8("linear", 3, "linear drag per body axis (cylinder: [0] across the axis), N s/m"),
    f8("quadratic", 3, "quadratic drag per body axis (cylinder: [0] across the axis), N s^2/m^2"),
    f8("morison", 3, "Morison mass rho V + m' per body axis, kg"),
    f8("angular_linear", 3, "linear rotational damping per body axis, N m s"),
    f8("angular_quadratic", 3, "quadratic rotational damping per body axis, N m s^2"),
    f8("buoyancy", doc="buoyant lift rho V g acting through the centre of buoyancy, N"),
    f8("cob", 3, "centre of buoyancy from the centre of mass, body axes, m"),
)
#: one body's water as the kernel reads it: the coefficients, then where the body is in the tree
WATER_BODY = record_type((*WATER_COEFFICIENTS, *CHAIN_SLOTS))
#: the names of the float coefficients, in the order the MJCF lists them
COEFFICIENT_NAMES: tuple[str, ...] = tuple(s.name for s in WATER_COEFFICIENTS)
#: one plate-push pulse of the current
PULSE = record_type(
    (
        f8("start", doc="start time, s"),
        f8("rise", doc="rise (and fall) time, s"),
        f8("duration", doc="total duration, s"),
        f8("peak", 3, "peak velocity (world x, y, z), m/s"),
    )
)
#: the water of one simulation, in ``mjData.userdata`` (float64 fields; see :mod:`.callback`):
#: the flow the bodies see and, per water body, the wrench the water last exerted
WATER_STATE_HEAD = (
    f8(
        "given",
        doc="0: the model's own current at the time of each step; 1: the velocity and acceleration below",
    ),
    f8("velocity", 3, "the flow's velocity (world), m/s"),
    f8("acceleration", 3, "the flow's acceleration (world), m/s^2"),
)


@jitable
def drag(u: float, linear: float, quadratic: float) -> float:
    """Eq 4 along one axis: ``(linear + quadratic |u|) u`` (N, or N m for a rotation), ``u`` the
    flow relative to the body (m/s, or rad/s), the coefficients magnitudes >= 0 (physical sign:
    along the relative flow)."""
    return (linear + quadratic * abs(u)) * u


@jitable
def pulse_shape(t: float, t0: float, tr: float, duration: float) -> tuple[float, float]:
    """A pulse's shape ``s(t)`` and its derivative ``s'(t)`` (1/s), see the module docstring."""
    tau = t - t0
    if tau < 0.0 or tau >= duration:
        return 0.0, 0.0
    if tr <= 0.0:
        return 1.0, 0.0
    if tau < tr:
        return 0.5 * (1.0 - math.cos(math.pi * tau / tr)), 0.5 * math.pi / tr * math.sin(math.pi * tau / tr)
    fall = duration - tr
    if tau < fall:
        return 1.0, 0.0
    phase = math.pi * (tau - fall) / tr
    return 0.5 * (1.0 + math.cos(phase)), -0.5 * math.pi / tr * math.sin(phase)


@jitable
def current_at(constant: FloatArray, pulses: NDArray[np.void], t: float, out: FloatArray) -> None:
    """The current at ``t`` (s) into ``out`` (6,): velocity (m/s) then acceleration (m/s^2),
    world x, y, z; ``constant`` (3,) its steady part, ``pulses`` a :data:`PULSE` array."""
    for i in range(3):
        out[i] = constant[i]
        out[3 + i] = 0.0
    for k in range(pulses.size):
        p = pulses[k]
        s, ds = pulse_shape(t, p["start"], p["rise"], p["duration"])
        if s != 0.0 or ds != 0.0:
            peak = p["peak"]
            for i in range(3):
                out[i] += peak[i] * s
                out[3 + i] += peak[i] * ds


@jitable
def body_wrench(
    b: NDArray[np.void], rot: FloatArray, vel: FloatArray, flow: FloatArray, out: FloatArray
) -> None:
    """The water's wrench on body ``b`` (a :data:`WATER_BODY`) into ``out`` (6,): force (N) then
    torque (N m), world axes, at its centre of mass. ``rot`` (9,): the body's frame (``xmat``,
    row-major); ``vel`` (6,): its angular and linear velocity (:func:`body_velocity`); ``flow``
    (6,): the current's velocity and acceleration (:func:`current_at`)."""
    ux, uy, uz = flow[0] - vel[3], flow[1] - vel[4], flow[2] - vel[5]
    # in the body's axes: u' = R^T u (R's columns are the axes), a' = R^T a_f, w' = R^T w
    ub = (
        rot[0] * ux + rot[3] * uy + rot[6] * uz,
        rot[1] * ux + rot[4] * uy + rot[7] * uz,
        rot[2] * ux + rot[5] * uy + rot[8] * uz,
    )
    ab = (
        rot[0] * flow[3] + rot[3] * flow[4] + rot[6] * flow[5],
        rot[1] * flow[3] + rot[4] * flow[4] + rot[7] * flow[5],
        rot[2] * flow[3] + rot[5] * flow[4] + rot[8] * flow[5],
    )
    wb = (
        rot[0] * vel[0] + rot[3] * vel[1] + rot[6] * vel[2],
        rot[1] * vel[0] + rot[4] * vel[1] + rot[7] * vel[2],
        rot[2] * vel[0] + rot[5] * vel[1] + rot[8] * vel[2],
    )
    lin, quad, mor = b["linear"], b["quadratic"], b["morison"]
    alin, aquad = b["angular_linear"], b["angular_quadratic"]
    if b["kind"] == KIND_CYLINDER:  # the part of the flow across the axis (the body's z)
        c = lin[0] + quad[0] * math.hypot(ub[0], ub[1])
        f0, f1, f2 = c * ub[0], c * ub[1], 0.0
    else:
        f0, f1, f2 = drag(ub[0], lin[0], quad[0]), drag(ub[1], lin[1], quad[1]), drag(ub[2], lin[2], quad[2])
    f0 += mor[0] * ab[0]
    f1 += mor[1] * ab[1]
    f2 += mor[2] * ab[2]
    t0, t1, t2 = (
        -drag(wb[0], alin[0], aquad[0]),
        -drag(wb[1], alin[1], aquad[1]),
        -drag(wb[2], alin[2], aquad[2]),
    )
    for i in range(3):  # back to the world: R x
        out[i] = rot[3 * i] * f0 + rot[3 * i + 1] * f1 + rot[3 * i + 2] * f2
        out[3 + i] = rot[3 * i] * t0 + rot[3 * i + 1] * t1 + rot[3 * i + 2] * t2
    lift = b["buoyancy"]
    cob = b["cob"]
    if lift != 0.0 and (cob[0] != 0.0 or cob[1] != 0.0 or cob[2] != 0.0):
        # (R r_B) x (0, 0, B)
        rx = rot[0] * cob[0] + rot[1] * cob[1] + rot[2] * cob[2]
        ry = rot[3] * cob[0] + rot[4] * cob[1] + rot[5] * cob[2]
        out[3] += ry * lift
        out[4] -= rx * lift


@jitable
def water_forces(
    bodies: NDArray[np.void], flow: FloatArray, xipos: FloatArray, xmat: FloatArray, cvel: FloatArray,
    subtree_com: FloatArray, cdof: FloatArray, qfrc: FloatArray, wrenches: FloatArray, vel: FloatArray,
) -> None:  # fmt: skip
    """Every water body's wrench (:func:`body_wrench`) into ``wrenches`` (n, 6) and its generalized
    force added to ``qfrc`` (:func:`add_wrench`), for the flow ``flow`` (6,) and MuJoCo's state
    (``vel``: a scratch of 6)."""
    for k in range(bodies.size):
        b = bodies[k]
        body = b["body"]
        point = xipos[body]
        body_velocity(b, point, cvel, subtree_com, vel)
        w = wrenches[k]
        body_wrench(b, xmat[body], vel, flow, w)
        add_wrench(b, point, w[0:3], w[3:6], cdof, subtree_com, qfrc)


__all__ = [
    "COEFFICIENT_NAMES",
    "KIND_BOX",
    "KIND_CYLINDER",
    "PULSE",
    "WATER_BODY",
    "WATER_COEFFICIENTS",
    "WATER_STATE_HEAD",
    "body_wrench",
    "current_at",
    "drag",
    "pulse_shape",
    "water_forces",
]
