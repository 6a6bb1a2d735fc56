"""The thrusters of ``[robot.thrusters]`` as both the twin and the controller see them.

Directions in the sagittal plane, the allocation of a total thrust to the thrusters, the range
of the total thrust and the electrical power curve (see :mod:`aquawalk.params.thrust`). Pure
functions of the parameters: the MJCF and the simulator's thrusters are in
:mod:`aquawalk.sim.thrusters`, the controller's use in :mod:`aquawalk.control.thrust`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import Params, ThrustersParams

FloatArray = NDArray[np.float64]


def direction_vectors(th: ThrustersParams) -> FloatArray:
    """Unit thrust directions ``(n, 2)`` (x, z) in the trunk frame."""
    a = np.radians(np.asarray(th.direction, dtype=float))
    d = np.stack([np.cos(a), np.sin(a)], axis=1)
    d[np.abs(d) < 1e-12] = 0.0  # cos(90 deg) is 6e-17 in floating point: an axis is an axis
    return d


def electrical_power_w(params: Params, thrust_n: ArrayLike) -> float:
    """Electrical power (W) of the thrusters at thrusts ``thrust_n`` (one per thruster, N)."""
    th = params.robot.thrusters
    t = np.abs(np.asarray(thrust_n, dtype=float))
    return float(np.dot(np.asarray(th.power_coefficient), t**th.power_exponent))


def allocate(params: Params, force_xz: ArrayLike) -> FloatArray:
    """Thruster commands (N) that give the total thrust ``force_xz`` (N, trunk frame), clamped.

    The least-norm solution of ``sum_i T_i d_i = F`` (with one thruster along x and one along z:
    each takes its own axis), clamped to each thruster's limits.
    """
    th = params.robot.thrusters
    d = direction_vectors(th)
    f = np.asarray(force_xz, dtype=float).reshape(2)
    t = np.linalg.lstsq(d.T, f, rcond=None)[0]
    return np.asarray(np.clip(t, -np.asarray(th.max_reverse_n), np.asarray(th.max_forward_n)), dtype=float)


def thrust_box(params: Params) -> tuple[tuple[float, float], tuple[float, float]]:
    """Bounds ``((x_min, x_max), (z_min, z_max))`` of the total thrust the thrusters can give, N.

    Exact for thrusters along the axes (the default); for oblique ones, each thruster adds its
    range projected on each axis (a box around the true polygon).
    """
    th = params.robot.thrusters
    d = direction_vectors(th)
    lo = -np.asarray(th.max_reverse_n)
    hi = np.asarray(th.max_forward_n)
    out = []
    for k in range(2):
        a, b = d[:, k] * lo, d[:, k] * hi
        lo_k = float(np.sum(np.minimum(a, b)))
        hi_k = float(np.sum(np.maximum(a, b)))
        out.append((lo_k if math.isfinite(lo_k) else 0.0, hi_k if math.isfinite(hi_k) else 0.0))
    return (out[0], out[1])


__all__ = ["allocate", "direction_vectors", "electrical_power_w", "thrust_box"]
