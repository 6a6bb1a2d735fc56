"""Contact wrenches of flat soles (Eq 16-18) with the sole moments as variables, solved with daqp.

Planar robot (x forward, z up). Each foot ``i`` in contact carries a force ``(f_x, f_z)`` at its
ankle point ``a_i`` (on the sole) and a moment ``m_i = f_z (p_i - a_{i,x})``: the normal force
times the offset of the foot's own centre of pressure ``p_i`` from the ankle. The sole can carry
only a centre of pressure between its rearmost and foremost loaded points, so

    r_i f_z <= m_i <= t_i f_z,           (r_i <= 0 <= t_i: the loaded sole's extent from the ankle)

and the friction cone of Eq 18 (``|f_x| <= mu f_z``, exact in the sagittal plane; see
:mod:`~aquawalk.control.force_qp` for the paper's misprint). The feet must produce the wrench
``w = [F_x, F_z, M_y]`` the ground exerts on the robot about the centre of mass ``c`` (Eq 16)::

    sum f_x = F_x,    sum f_z = F_z,    sum ((a_z - c_z) f_x - (a_x - c_x) f_z - m_i) = M_y

The QP minimizes the weighted wrench error plus a small regularization::

    min (G x - w)^T W (G x - w) + eps |x|^2,     x = (f_x, f_z, m) per foot

The moment row's weight is as large as the force rows' (the moment is enforced, not traded
away): when the wrench asks for a centre of pressure outside the loaded soles the QP returns the
nearest feasible one and the residual (``wrench_error``), and the robot, on the plant, rolls on
its sole's edge — a fall the experiments detect, never hidden by the solver.
"""

from __future__ import annotations

import dataclasses
import math

import daqp
import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError

FloatArray = NDArray[np.float64]

#: bound on every variable, N or N m (far above what the robot's 40 N of net weight can need)
MAX_WRENCH = 1e4


@dataclasses.dataclass(frozen=True)
class FootWrenchSolution:
    """Per foot ``[f_x, f_z, m]`` (N, N, N m), the achieved wrench, its error, solver status."""

    wrenches: FloatArray  # (n_feet, 3)
    wrench: FloatArray  # (3,) achieved [F_x, F_z, M_y]
    wrench_error: FloatArray  # (3,) achieved - desired
    exitflag: int

    def cop_x(self, ankle_x: FloatArray) -> float:
        """Centre of pressure of all feet, m (NaN when no normal force)."""
        fz = self.wrenches[:, 1]
        total = float(fz.sum())
        if total <= 0.0:
            return math.nan
        return float((fz * np.asarray(ankle_x) + self.wrenches[:, 2]).sum() / total)


class FootWrenchQP:
    """A reusable daqp workspace for ``n_feet`` flat soles."""

    def __init__(
        self,
        n_feet: int,
        friction: float,
        *,
        force_weight: float = 1.0,
        moment_weight: float = 100.0,
        regularization: float = 1e-4,
    ) -> None:
        if n_feet < 1:
            raise ParameterError("n_feet", n_feet, "must be >= 1")
        if not friction > 0:
            raise ParameterError("body.friction", friction, "must be > 0")
        self.n = n_feet
        self.mu = friction
        nv = 3 * n_feet
        self._wf, self._wm = force_weight, moment_weight
        self._eps = regularization
        # rows per foot: f_x - mu f_z <= 0, -f_x - mu f_z <= 0, m - t f_z <= 0, -m + r f_z <= 0
        self._A = np.zeros((4 * n_feet, nv))
        for i in range(n_feet):
            a = self._A[4 * i : 4 * i + 4, 3 * i : 3 * i + 3]
            a[0, 0:2] = (1.0, -friction)
            a[1, 0:2] = (-1.0, -friction)
            a[2, 2] = 1.0
            a[3, 2] = -1.0
        self._bu = np.concatenate([np.full(nv, MAX_WRENCH), np.zeros(4 * n_feet)])
        self._bl = np.concatenate([np.full(nv, -MAX_WRENCH), np.full(4 * n_feet, -1e30)])
        self._G = np.zeros((3, nv))
        self._G[0, 0::3] = 1.0
        self._G[1, 1::3] = 1.0
        self._G[2, 2::3] = -1.0
        self._g2 = self._G[2]
        g01 = self._G[:2]
        self._H0 = force_weight * (g01.T @ g01) + regularization * np.eye(nv)
        self._h = np.empty((nv, nv))
        self._f = np.empty(nv)
        self._model = daqp.Model()
        self._setup = False

    def solve(
        self,
        ankle_rel_com: FloatArray,
        extent: FloatArray,
        active: NDArray[np.bool_],
        wrench: FloatArray,
    ) -> FootWrenchSolution:
        """Distribute ``wrench`` ([F_x, F_z, M_y]: N, N, N m) over the active feet.

        ``ankle_rel_com``: (n_feet, 2) ankle points relative to the centre of mass (m);
        ``extent``: (n_feet, 2) rows ``(r_i, t_i)``, the loaded sole's rear and front edge from the
        ankle along x (m, ``r <= t``); ``active``: which feet bear load. Inactive feet carry nothing.
        """
        pts = np.asarray(ankle_rel_com, dtype=float).reshape(self.n, 2)
        ext = np.asarray(extent, dtype=float).reshape(self.n, 2)
        act = np.asarray(active, dtype=bool).reshape(self.n)
        w = np.asarray(wrench, dtype=float).reshape(3)
        if not (math.isfinite(float(pts.sum() + ext.sum())) and math.isfinite(float(w.sum()))):
            raise ParameterError("wrench", w.tolist(), "must be finite (ankle points, soles and wrench)")
        g = self._G
        g2 = self._g2
        g2[0::3] = pts[:, 1]  # r_z f_x
        g2[1::3] = -pts[:, 0]  # - r_x f_z
        # H = G^T W G + eps I, f = -G^T W w with W = diag(w_f, w_f, w_m); the force rows are constant
        h = self._h
        np.multiply.outer(g2, self._wm * g2, out=h)
        h += self._H0
        f = self._f
        np.multiply(g2, -self._wm * float(w[2]), out=f)
        f[0::3] -= self._wf * float(w[0])
        f[1::3] -= self._wf * float(w[1])
        a = self._A
        changed = False
        for i in range(self.n):
            r, t = float(ext[i, 0]), float(ext[i, 1])
            if a[4 * i + 2, 3 * i + 1] != -t or a[4 * i + 3, 3 * i + 1] != r:
                a[4 * i + 2, 3 * i + 1] = -t
                a[4 * i + 3, 3 * i + 1] = r
                changed = True
        nv = 3 * self.n
        bu, bl = self._bu, self._bl
        for i in range(self.n):
            big = MAX_WRENCH if act[i] else 0.0
            bu[3 * i], bu[3 * i + 1], bu[3 * i + 2] = big, big, big
            bl[3 * i], bl[3 * i + 1], bl[3 * i + 2] = -big, 0.0, -big
        if not self._setup:
            self._model.setup(h, f, a, bu, bl)
            self._setup = True
        else:
            if changed:
                self._model.update(H=h, f=f, A=a, bupper=bu, blower=bl)
            else:
                self._model.update(H=h, f=f, bupper=bu, blower=bl)
        x, _fval, exitflag, _info = self._model.solve()
        if exitflag < 1:
            x = np.zeros(nv)
        x = np.asarray(x, dtype=float).reshape(self.n, 3).copy()
        x[~act] = 0.0
        # remove violations at the level of the solver's tolerance
        np.maximum(x[:, 1], 0.0, out=x[:, 1])
        np.clip(x[:, 0], -self.mu * x[:, 1], self.mu * x[:, 1], out=x[:, 0])
        np.clip(x[:, 2], ext[:, 0] * x[:, 1], ext[:, 1] * x[:, 1], out=x[:, 2])
        achieved = g @ x.reshape(-1)
        return FootWrenchSolution(
            wrenches=x, wrench=achieved, wrench_error=achieved - w, exitflag=int(exitflag)
        )
