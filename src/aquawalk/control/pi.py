"""Per-actuator position control: PI plus dynamic compensation (Fig 6).

For each actuator j (order Q1, Q2, L1, L2, then the free mount's ankles) the valve command is::

    u_j = sat( kp_j e_j + ki_j int e_j dt + kv_j qdot_ref,j + kc_j F_id,j ),   e_j = q_ref,j - q_j

where ``F_id`` is the actuator force from the inverse dynamics (Eq 15) and ``kc`` the
"dynamic compensation" gain of Fig 6 (the paper's ``kp`` of Table 2). ``kv`` is a reference-
velocity feed-forward, beyond the paper (zero recovers Fig 6 exactly). The integrator stops
integrating while the command is saturated in the direction of the error (anti-windup by
conditional integration); ``leak`` (1/s) lets an integrator decay where holding it would make
two loops fight. :func:`pi_law` is the law; :class:`PiCompensator` runs it from Python.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import jitable
from ..errors import ParameterError
from ..numerics import clip

FloatArray = NDArray[np.float64]


@jitable
def pi_law(
    n: int, kp: FloatArray, ki: FloatArray, kc: FloatArray, kv: FloatArray, integral: FloatArray,
    leak: FloatArray, q_ref: FloatArray, q: FloatArray, qd_ref: FloatArray, force_id: FloatArray,
    dt: float, u_limit: float, u: FloatArray,
) -> None:  # fmt: skip
    """The first ``n`` actuators' commands into ``u`` (see the module docstring); the integrators
    advance by ``dt`` s."""
    for a in range(n):
        e = q_ref[a] - q[a]
        ua = kp[a] * e + ki[a] * integral[a] + kv[a] * qd_ref[a] + kc[a] * force_id[a]
        sat = (ua > u_limit and e > 0) or (ua < -u_limit and e < 0)
        integral[a] = integral[a] + ((0.0 if sat else e * dt) - leak[a] * integral[a] * dt)
        u[a] = clip(ua, -u_limit, u_limit)


class PiCompensator:
    """:func:`pi_law` for ``n`` actuators, sample time ``dt`` (s)."""

    def __init__(
        self,
        kp: ArrayLike,
        ki: ArrayLike,
        kc: ArrayLike,
        kv: ArrayLike,
        dt: float,
        u_limit: float = 1.0,
    ) -> None:
        self.kp, self.ki, self.kc, self.kv = (np.asarray(a, dtype=float).copy() for a in (kp, ki, kc, kv))
        n = self.kp.size
        if any(a.shape != (n,) for a in (self.ki, self.kc, self.kv)):
            raise ParameterError("control gains", n, "kp, ki, kc and kv must have the same length")
        if not dt > 0:
            raise ParameterError("dt", dt, "must be > 0")
        self.dt = dt
        self.u_limit = u_limit
        self.integral = np.zeros(n)
        #: per-actuator leak rate of the integrator (1/s); 0: a pure integrator
        self.leak = np.zeros(n)
        self._u = np.zeros(n)

    def reset(self) -> None:
        self.integral[:] = 0.0

    def __call__(self, q_ref: ArrayLike, q: ArrayLike, qd_ref: ArrayLike, force_id: ArrayLike) -> FloatArray:
        """Valve commands in [-u_limit, u_limit] for references, measurements and ID forces."""
        n = self.kp.size

        def vec(a: ArrayLike) -> FloatArray:
            return np.asarray(a, dtype=float).reshape(n)

        pi_law(
            n, self.kp, self.ki, self.kc, self.kv, self.integral, self.leak, vec(q_ref), vec(q), vec(qd_ref),
            vec(force_id), self.dt, self.u_limit, self._u,
        )  # fmt: skip
        return self._u
