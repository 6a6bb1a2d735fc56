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

from ..params import Params
from .design import LEGS, leg_side

FloatArray = NDArray[np.float64]


class LegKinematics:
    """Forward and inverse kinematics of the four legs (:data:`~aquawalk.quadruped.design.LEGS`)."""

    def __init__(self, params: Params) -> None:
        q, leg = params.quadruped, params.quadruped.leg
        self.l1, self.l2, self.l3 = leg.hip_link_length, leg.thigh_length, leg.shank_length
        self.sides = [leg_side(k) for k in LEGS]
        self.hips = np.array([(sx * q.hip_x, sy * q.hip_y, q.hip_z) for sx, sy in self.sides])
        self.knee_range = (leg.knee_min, leg.knee_max)

    def forward(self, leg: int, angles: FloatArray) -> FloatArray:
        """The foot's centre in the trunk frame (m) for ``angles = (abduction, hip, knee)`` (rad)."""
        a, q1, q2 = (float(v) for v in angles)
        sy = self.sides[leg][1]
        x = self.l2 * math.sin(q1) + self.l3 * math.sin(q1 + q2)
        ln = self.l2 * math.cos(q1) + self.l3 * math.cos(q1 + q2)
        th = sy * a
        yy, zz = sy * self.l1, -ln
        c, s = math.cos(th), math.sin(th)
        out: FloatArray = self.hips[leg] + np.array([x, c * yy - s * zz, s * yy + c * zz])
        return out

    def jacobian(self, leg: int, angles: FloatArray) -> FloatArray:
        """``d foot / d (abduction, hip, knee)`` (3 x 3, m/rad) of :meth:`forward`, in closed form."""
        a, q1, q2 = (float(v) for v in angles)
        sy = self.sides[leg][1]
        s1, s12, c12 = math.sin(q1), math.sin(q1 + q2), math.cos(q1 + q2)
        x = self.l2 * s1 + self.l3 * s12
        ln = self.l2 * math.cos(q1) + self.l3 * c12
        c, s = math.cos(sy * a), math.sin(sy * a)
        dl = (-x, -self.l3 * s12)
        out = np.zeros((3, 3))
        out[0, 1], out[0, 2] = ln, self.l3 * c12
        out[1, 0] = sy * (-s * sy * self.l1 + c * ln)
        out[2, 0] = sy * (c * sy * self.l1 + s * ln)
        for j in (1, 2):
            out[1, j] = s * dl[j - 1]
            out[2, j] = -c * dl[j - 1]
        return out

    def inverse(self, leg: int, foot: FloatArray) -> FloatArray:
        """``(abduction, hip, knee)`` (rad) that put the foot's centre at ``foot`` (trunk frame, m)."""
        sy = self.sides[leg][1]
        x, y, z = (float(v) for v in np.asarray(foot) - self.hips[leg])
        r2 = y * y + z * z
        ln = math.sqrt(max(r2 - self.l1 * self.l1, 1e-12))
        th = math.atan2(y, -z) - math.atan2(sy * self.l1, ln)
        d2 = x * x + ln * ln
        reach = self.l2 + self.l3 - 1e-6
        if d2 > reach * reach:
            k = reach / math.sqrt(d2)
            x, ln, d2 = x * k, ln * k, reach * reach
        c2 = (d2 - self.l2 * self.l2 - self.l3 * self.l3) / (2.0 * self.l2 * self.l3)
        q2 = -math.acos(min(1.0, max(-1.0, c2)))
        q1 = math.atan2(x, ln) - math.atan2(self.l3 * math.sin(q2), self.l2 + self.l3 * math.cos(q2))
        return np.array([sy * th, q1, q2])
