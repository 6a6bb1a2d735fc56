"""Inverse kinematics of the legs (hip angle Q, leg length L) with velocities and accelerations.

Frames and signs are those of :mod:`aquawalk.robot`: the sole (ankle point) is at
``hip + L (sin Q, -cos Q)``. Differentiating twice::

    d/dt  (dx, dz) = J [Qd, Ld],                J = [[L c, s], [L s, -c]]
    d2/dt2 (dx, dz) = J [Qdd, Ldd] + 2 Ld Qd (c, s) + L Qd^2 (-s, c)

so the joint rates follow from the sole's motion relative to the hip by solving with ``J``
(``det J = -L``, never singular for L > 0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable
from ..errors import WorkspaceError
from ..params import Params

#: :func:`leg_ik`'s return codes
IK_OK, IK_LENGTH, IK_ANGLE = 0, 1, 2


@jitable
def leg_ik(
    min_length: float, max_length: float, max_angle: float,
    dx: float, dz: float, vx: float, vz: float, ax: float, az: float, out: NDArray[np.float64],
) -> int:  # fmt: skip
    """``(Q, L, Qd, Ld, Qdd, Ldd)`` into ``out`` (6,) for the sole at ``(dx, dz)`` from the hip
    (m), with its velocity ``(vx, vz)`` (m/s) and acceleration ``(ax, az)`` (m/s^2) relative to
    the hip. Returns :data:`IK_OK`, or :data:`IK_LENGTH` / :data:`IK_ANGLE` for a target out of
    the workspace (``out[0]`` then holds the L or Q it would need)."""
    length = math.hypot(dx, dz)
    if not (min_length <= length <= max_length):
        out[0] = length
        return IK_LENGTH
    q = math.atan2(dx, -dz)
    if abs(q) > max_angle:
        out[0] = q
        return IK_ANGLE
    s, c = math.sin(q), math.cos(q)
    # J^-1 = (1/det) [[-c, -s], [-L s, L c]] with det = -L
    qd = (c * vx + s * vz) / length
    ld = s * vx - c * vz
    rx = ax - 2.0 * ld * qd * c + length * qd * qd * s
    rz = az - 2.0 * ld * qd * s - length * qd * qd * c
    out[0], out[1], out[2], out[3] = q, length, qd, ld
    out[4] = (c * rx + s * rz) / length
    out[5] = s * rx - c * rz
    return IK_OK


def workspace_error(
    name: str,
    code: int,
    dx: float,
    dz: float,
    value: float,
    min_length: float,
    max_length: float,
    max_angle: float,
) -> WorkspaceError:
    """The error of a :func:`leg_ik` failure ``code`` for leg ``name``."""
    if code == IK_LENGTH:
        problem = f"needs L = {value:.4f} m, outside [{min_length:g}, {max_length:g}] m"
    else:
        problem = f"needs Q = {value:.4f} rad, outside [-{max_angle:g}, {max_angle:g}] rad"
    return WorkspaceError(name, (dx, dz), problem)


class LegKinematics:
    """IK of one leg in the workspace of ``[robot.leg]`` (:func:`leg_ik`).

    The workspace is ``min_length <= L <= max_length`` and ``|Q| <= max_angle``.
    """

    def __init__(self, params: Params, name: str) -> None:
        leg = params.robot.leg
        self.name = name
        self.min_length = leg.min_length
        self.max_length = leg.max_length
        self.max_angle = leg.max_angle
        self._out = np.zeros(6)

    def solve(
        self, dx: float, dz: float, vx: float, vz: float, ax: float, az: float
    ) -> tuple[float, float, float, float, float, float]:
        """``(Q, L, Qd, Ld, Qdd, Ldd)``, see :func:`leg_ik`. Raises
        :class:`~aquawalk.errors.WorkspaceError` for an unreachable target."""
        out = self._out
        code = leg_ik(self.min_length, self.max_length, self.max_angle, dx, dz, vx, vz, ax, az, out)
        if code != IK_OK:
            raise workspace_error(
                self.name, code, dx, dz, float(out[0]), self.min_length, self.max_length, self.max_angle
            )
        q, ell, qd, ld, qdd, ldd = out.tolist()
        return q, ell, qd, ld, qdd, ldd
