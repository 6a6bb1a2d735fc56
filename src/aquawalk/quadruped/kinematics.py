"""The quadruped's leg kinematics in closed form (docs/quadruped.md, The controller).

Trunk frame (x forward, y left, z up, origin at the hull centre). A leg ``k`` with sides
``(sx, sy)`` (:func:`~aquawalk.quadruped.design.leg_side`): the abduction axis through
``h = (sx hip_x, sy hip_y, hip_z)`` along ``(sy, 0, 0)``; the pitch axis ``L1 = hip_link_length``
further out along y; the thigh ``L2`` and the shank ``L3`` hang along -z at zero angles and turn
about -y (positive: the foot forwards). With ``a, q1, q2`` the abduction, hip and knee angles and
``theta = sy a`` the roll of the leg's plane about x, the foot's centre relative to ``h`` is::

    x = L2 sin q1 + L3 sin(q1 + q2)
    (y, z) = R_x(theta) (sy L1, -l),   l = L2 cos q1 + L3 cos(q1 + q2)

Inverted: ``l = sqrt(y^2 + z^2 - L1^2)``, ``theta = atan2(y, -z) - atan2(sy L1, l)``, and in the
leg's plane the two-link solution with the knee bent backwards (``q2 <= 0``):
``cos q2 = (x^2 + l^2 - L2^2 - L3^2) / (2 L2 L3)``, ``q1 = atan2(x, l) - atan2(L3 sin q2, L2 + L3 cos q2)``.
Targets out of reach are brought to the nearest reachable point on the same ray.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable
from ..params import Params
from ..records import f8, new_record, record_type
from .design import LEGS, leg_side

FloatArray = NDArray[np.float64]

#: the legs' geometry the closed form reads (trunk frame, m; legs in the order of ``LEGS``)
LEG_GEOMETRY = record_type(
    (
        f8("l1", doc="hip link: the pitch axis from the abduction axis along y, m"),
        f8("l2", doc="thigh length, m"),
        f8("l3", doc="shank length, m"),
        f8("hips", (len(LEGS), 3), "each leg's abduction axis point h, trunk frame, m"),
        f8("sy", len(LEGS), "each leg's side: +1 left, -1 right"),
    )
)


@jitable
def leg_forward(geo: NDArray[np.void], leg: int, angles: FloatArray, out: FloatArray) -> None:
    """The foot's centre in the trunk frame (m) into ``out`` (3,) for ``angles = (abduction, hip,
    knee)`` (rad): the module's formula."""
    g = geo[0]
    l1, l2, l3, sy = g["l1"], g["l2"], g["l3"], g["sy"][leg]
    a, q1, q2 = angles[0], angles[1], angles[2]
    x = l2 * math.sin(q1) + l3 * math.sin(q1 + q2)
    ln = l2 * math.cos(q1) + l3 * math.cos(q1 + q2)
    th = sy * a
    yy, zz = sy * l1, -ln
    c, s = math.cos(th), math.sin(th)
    h = g["hips"][leg]
    out[0] = h[0] + x
    out[1] = h[1] + (c * yy - s * zz)
    out[2] = h[2] + (s * yy + c * zz)


@jitable
def leg_jacobian(geo: NDArray[np.void], leg: int, angles: FloatArray, out: FloatArray) -> None:
    """``d foot / d (abduction, hip, knee)`` (3 x 3, m/rad) of :func:`leg_forward` into ``out``."""
    g = geo[0]
    l1, l2, l3, sy = g["l1"], g["l2"], g["l3"], g["sy"][leg]
    a, q1, q2 = angles[0], angles[1], angles[2]
    s1, s12, c12 = math.sin(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    x = l2 * s1 + l3 * s12
    ln = l2 * math.cos(q1) + l3 * c12
    c, s = math.cos(sy * a), math.sin(sy * a)
    dl1, dl2 = -x, -l3 * s12
    out[0, 0], out[0, 1], out[0, 2] = 0.0, ln, l3 * c12
    out[1, 0] = sy * (-s * sy * l1 + c * ln)
    out[2, 0] = sy * (c * sy * l1 + s * ln)
    out[1, 1], out[2, 1] = s * dl1, -c * dl1
    out[1, 2], out[2, 2] = s * dl2, -c * dl2


@jitable
def leg_inverse(geo: NDArray[np.void], leg: int, foot: FloatArray, out: FloatArray) -> None:
    """``(abduction, hip, knee)`` (rad) into ``out`` (3,) that put the foot's centre at ``foot``
    (trunk frame, m): the module's inversion, a target out of reach brought onto the reach."""
    g = geo[0]
    l1, l2, l3, sy = g["l1"], g["l2"], g["l3"], g["sy"][leg]
    h = g["hips"][leg]
    x, y, z = foot[0] - h[0], foot[1] - h[1], foot[2] - h[2]
    r2 = y * y + z * z
    ln = math.sqrt(max(r2 - l1 * l1, 1e-12))
    th = math.atan2(y, -z) - math.atan2(sy * l1, ln)
    d2 = x * x + ln * ln
    reach = l2 + l3 - 1e-6
    if d2 > reach * reach:
        k = reach / math.sqrt(d2)
        x, ln, d2 = x * k, ln * k, reach * reach
    c2 = (d2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    q2 = -math.acos(min(1.0, max(-1.0, c2)))
    q1 = math.atan2(x, ln) - math.atan2(l3 * math.sin(q2), l2 + l3 * math.cos(q2))
    out[0], out[1], out[2] = sy * th, q1, q2


def leg_geometry(params: Params) -> NDArray[np.void]:
    """The :data:`LEG_GEOMETRY` record of the built-in quadruped of ``params``."""
    q, leg = params.quadruped, params.quadruped.leg
    sides = [leg_side(k) for k in LEGS]
    return new_record(
        LEG_GEOMETRY,
        {
            "l1": leg.hip_link_length,
            "l2": leg.thigh_length,
            "l3": leg.shank_length,
            "hips": np.array([(sx * q.hip_x, sy * q.hip_y, q.hip_z) for sx, sy in sides]),
            "sy": np.array([sy for _, sy in sides], dtype=float),
        },
    )


class LegKinematics:
    """Forward and inverse kinematics of the four legs (:data:`~aquawalk.quadruped.design.LEGS`):
    the closed form of :func:`leg_forward`, :func:`leg_jacobian`, :func:`leg_inverse` (which the
    controller's compiled tick runs) from Python."""

    #: the controller may run these legs' kinematics inside its compiled tick
    closed_form = True

    def __init__(self, params: Params) -> None:
        self.geometry = leg_geometry(params)

    def forward(self, leg: int, angles: FloatArray) -> FloatArray:
        """The foot's centre in the trunk frame (m) for ``angles = (abduction, hip, knee)`` (rad)."""
        out = np.empty(3)
        leg_forward(self.geometry, leg, np.asarray(angles, dtype=float), out)
        return out

    def jacobian(self, leg: int, angles: FloatArray) -> FloatArray:
        """``d foot / d (abduction, hip, knee)`` (3 x 3, m/rad) of :meth:`forward`, in closed form."""
        out = np.empty((3, 3))
        leg_jacobian(self.geometry, leg, np.asarray(angles, dtype=float), out)
        return out

    def inverse(self, leg: int, foot: FloatArray) -> FloatArray:
        """``(abduction, hip, knee)`` (rad) that put the foot's centre at ``foot`` (trunk frame, m)."""
        out = np.empty(3)
        leg_inverse(self.geometry, leg, np.asarray(foot, dtype=float), out)
        return out
