"""Contact wrenches of flat soles (Eq 16-18) with the sole moments as variables, solved with daqp.

Planar robot (x forward, z up). Each foot ``i`` in contact carries a force ``(f_x, f_z)`` at its
ankle point ``a_i`` (on the sole) and a moment ``m_i = f_z (p_i - a_{i,x})``: the normal force
times the offset of the foot's own centre of pressure ``p_i`` from the ankle. The sole can carry
only a centre of pressure between its rearmost and foremost loaded points, so

    r_i f_z <= m_i <= t_i f_z,           (r_i <= 0 <= t_i: the loaded sole's extent from the ankle)

and the friction cone of Eq 18 (``|f_x| <= mu f_z``, exact in the sagittal plane; see
:mod:`~aquawalk.control.force_qp` for the paper's misprint; the set-up shared with it is
:mod:`~aquawalk.control.wrench_qp`). The feet must produce the wrench ``w = [F_x, F_z, M_y]``
the ground exerts on the robot about the centre of mass ``c`` (Eq 16)::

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

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from .wrench_qp import PlanarWrenchQP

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


class FootWrenchQP(PlanarWrenchQP):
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
        # rows per foot: the friction cone's two, then m - t f_z <= 0 and -m + r f_z <= 0
        super().__init__(
            n_feet,
            friction,
            stride=3,
            rows_per_contact=4,
            bound=MAX_WRENCH,
            force_weight=force_weight,
            moment_weight=moment_weight,
            regularization=regularization,
            count_name="n_feet",
        )
        for i in range(n_feet):
            self._A[4 * i + 2, 3 * i + 2] = 1.0
            self._A[4 * i + 3, 3 * i + 2] = -1.0
        self._G[2, 2::3] = -1.0  # the sole's own moment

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
        h, f = self._objective(pts, w)
        a = self._A
        changed = False
        for i in range(self.n):
            r, t = float(ext[i, 0]), float(ext[i, 1])
            if a[4 * i + 2, 3 * i + 1] != -t or a[4 * i + 3, 3 * i + 1] != r:
                a[4 * i + 2, 3 * i + 1] = -t
                a[4 * i + 3, 3 * i + 1] = r
                changed = True
        bu, bl = self._bu, self._bl
        for i in range(self.n):
            big = MAX_WRENCH if act[i] else 0.0
            bu[3 * i], bu[3 * i + 1], bu[3 * i + 2] = big, big, big
            bl[3 * i], bl[3 * i + 1], bl[3 * i + 2] = -big, 0.0, -big
        x, exitflag, _iterations = self._solve_qp(h, f, a_changed=changed)
        self._clean(x, act)
        np.clip(x[:, 2], ext[:, 0] * x[:, 1], ext[:, 1] * x[:, 1], out=x[:, 2])
        achieved = self._G @ x.reshape(-1)
        return FootWrenchSolution(wrenches=x, wrench=achieved, wrench_error=achieved - w, exitflag=exitflag)
