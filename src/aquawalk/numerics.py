"""Small arithmetic helpers for compiled kernels, with one meaning in machine code and in Python.

Python's ``min``/``max`` and numba's differ where an argument is NaN; these do not: a NaN goes
through (so that a diverged value is seen as such, never clipped into range).

The rotations' exponential and logarithm (:func:`rotation_exp`, :func:`rotation_log`) are here
for kernels, which cannot call MuJoCo's ``mju_quatIntegrate`` / ``mju_quat2Vel``; they give the
same rotations (the tests hold them to MuJoCo's).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .compiled import jitable


@jitable
def clip(x: float, lo: float, hi: float) -> float:
    """``x`` held in ``[lo, hi]``; a NaN ``x`` stays NaN."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@jitable
def smaller(a: float, b: float) -> float:
    """``b`` if ``b < a`` else ``a`` (Python's ``min(a, b)``)."""
    return b if b < a else a


@jitable
def larger(a: float, b: float) -> float:
    """``b`` if ``b > a`` else ``a`` (Python's ``max(a, b)``)."""
    return b if b > a else a


@jitable
def rotation_exp(v: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """The rotation by the rotation vector ``v`` (3,, rad: axis times angle) as a matrix into
    ``out`` (3 x 3): Rodrigues' ``I + (sin t / t) K + ((1 - cos t) / t^2) K^2``, ``K = [v]x``,
    ``t = |v|`` (the coefficients' Taylor series below 1e-4 rad)."""
    t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if t2 < 1e-8:
        a, b = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0
    else:
        t = math.sqrt(t2)
        a, b = math.sin(t) / t, (1.0 - math.cos(t)) / t2
    x, y, z = v[0], v[1], v[2]
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[2, 2] = 1.0 - b * (x * x + y * y)
    out[0, 1], out[1, 0] = -a * z + b * x * y, a * z + b * x * y
    out[0, 2], out[2, 0] = a * y + b * x * z, -a * y + b * x * z
    out[1, 2], out[2, 1] = -a * x + b * y * z, a * x + b * y * z


@jitable
def rotation_log(m: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """The rotation vector (axis times angle, rad, the angle in [0, pi]) of the rotation matrix
    ``m`` (3 x 3) into ``out`` (3,): its unit quaternion by Shepperd's method (the largest of
    ``w, x, y, z`` first), on the half-sphere ``w >= 0``, then ``2 atan2(|q_v|, w) q_v / |q_v|``."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    k = 2.0 * math.atan2(n, w) / n if n > 1e-15 else 2.0
    out[0], out[1], out[2] = k * x, k * y, k * z


__all__ = ["clip", "larger", "rotation_exp", "rotation_log", "smaller"]
