"""Contact wrenches of flat soles (Eq 16-18), the sole moments as variables, solved with daqp.

Planar robot (x forward, z up). Each foot ``i`` in contact carries a force ``(f_x, f_z)`` at its
ankle point ``a_i`` (on the sole) and a moment ``m_i = f_z (p_i - a_{i,x})``: the normal force
times the offset of the foot's own centre of pressure ``p_i`` from the ankle. The sole can carry
only a centre of pressure between its rearmost and foremost loaded points, so

    r_i f_z <= m_i <= t_i f_z,           (r_i <= 0 <= t_i: the loaded sole's extent from the ankle)

and the friction cone of Eq 18, ``|f_x| <= mu f_z`` (exact in the sagittal plane; the paper's
printed form of Eq 18 is a misprint, see docs/control.md), ``f_z >= 0``. The feet must produce
the wrench ``w = [F_x, F_z, M_y]`` the ground exerts on the robot about the centre of mass ``c``
(Eq 16)::

    sum f_x = F_x,    sum f_z = F_z,    sum ((a_z - c_z) f_x - (a_x - c_x) f_z - m_i) = M_y

The QP minimizes the weighted wrench error plus a small regularization::

    min (G x - w)^T W (G x - w) + eps |x|^2,     x = (f_x, f_z, m) per foot,  W = diag(w_f, w_f, w_m)

The moment row's weight is as large as the force rows' (the moment is enforced, not traded
away): when the wrench asks for a centre of pressure outside the loaded soles the QP returns the
nearest feasible one and the residual (``wrench_error``), and the robot, on the plant, rolls on
its sole's edge — a fall the experiments detect, never hidden by the solver.

The law is :func:`sole_qp` (the objective, the sole rows and bounds, the solve by the small
dual active-set solver of :mod:`~aquawalk.control.qp`, the clean-up), which the controller's
compiled tick runs; :class:`FootWrenchQP` runs the same from Python (a kernel of its own).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable, kernel
from ..errors import ParameterError
from ..numerics import clip, larger
from .qp import QP_OPTIMAL, qp_solve

FloatArray = NDArray[np.float64]

#: bound on every variable, N or N m (far above what the robot's 40 N of net weight can need)
MAX_WRENCH = 1e4
#: lower bound written for the one-sided inequality rows (daqp takes two-sided bounds)
NO_LOWER_BOUND = -1e30
#: variables per foot (f_x, f_z, m) and inequality rows per foot (the cone's two, the sole's two)
STRIDE, ROWS = 3, 4


@jitable
def sole_qp_objective(
    g: FloatArray, h0: FloatArray, wf: float, wm: float, rel: FloatArray, w: FloatArray, h: FloatArray,
    f: FloatArray,
) -> None:  # fmt: skip
    """The moment row of ``G`` for the ankle points ``rel`` (n, 2: x, z relative to the CoM, m),
    ``H = G^T W G + eps I`` (``h0`` holds the force rows' part and ``eps I``) and ``f = -G^T W w``
    for the wrench ``w`` (3,)."""
    n = rel.shape[0]
    g2 = g[2]
    for i in range(n):
        g2[STRIDE * i] = rel[i, 1]  # r_z f_x
        g2[STRIDE * i + 1] = -rel[i, 0]  # - r_x f_z
    nx = STRIDE * n
    for a in range(nx):
        for b in range(nx):
            h[a, b] = g2[a] * (wm * g2[b]) + h0[a, b]
    wm2 = -wm * w[2]
    for a in range(nx):
        f[a] = g2[a] * wm2
    for i in range(n):
        f[STRIDE * i] -= wf * w[0]
        f[STRIDE * i + 1] -= wf * w[1]


@jitable
def sole_qp_bounds(
    a: FloatArray, bu: FloatArray, bl: FloatArray, extent: FloatArray, on: FloatArray, bound: float
) -> bool:
    """The sole rows of ``A`` for the loaded extents ``extent`` (n, 2: rear, front from the ankle,
    m) and the variables' bounds (``on`` (n,): 1 for a loaded foot, else its variables are held
    at 0); True when ``A`` changed."""
    n = extent.shape[0]
    changed = False
    for i in range(n):
        r_e, t_e = extent[i, 0], extent[i, 1]
        c = STRIDE * i + 1
        if a[ROWS * i + 2, c] != -t_e or a[ROWS * i + 3, c] != r_e:
            a[ROWS * i + 2, c] = -t_e
            a[ROWS * i + 3, c] = r_e
            changed = True
    for i in range(n):
        big = bound if on[i] != 0.0 else 0.0
        for k in range(STRIDE):
            bu[STRIDE * i + k] = big
        bl[STRIDE * i], bl[STRIDE * i + 1], bl[STRIDE * i + 2] = -big, 0.0, -big
    return changed


@jitable
def sole_qp_clean(x: FloatArray, on: FloatArray, extent: FloatArray, mu: float) -> None:
    """Make the bounds exact where they hold to the solver's tolerance: a foot not loaded carries
    nothing, ``f_z >= 0``, ``|f_x| <= mu f_z``, the moment inside the loaded sole."""
    n = extent.shape[0]
    for i in range(n):
        j = STRIDE * i
        if on[i] == 0.0:
            x[j], x[j + 1], x[j + 2] = 0.0, 0.0, 0.0
        x[j + 1] = larger(x[j + 1], 0.0) if not math.isnan(x[j + 1]) else x[j + 1]
        x[j] = clip(x[j], -mu * x[j + 1], mu * x[j + 1])
        x[j + 2] = clip(x[j + 2], extent[i, 0] * x[j + 1], extent[i, 1] * x[j + 1])


#: the most iterations of the solver (each adds or drops one constraint; a solve takes a few)
QP_MAX_ITERATIONS = 100


@jitable
def sole_qp(
    g: FloatArray, h0: FloatArray, h: FloatArray, f: FloatArray, a: FloatArray, bu: FloatArray,
    bl: FloatArray, wf: float, wm: float, mu: float, rel: FloatArray, extent: FloatArray, on: FloatArray,
    w: FloatArray, x: FloatArray,
) -> int:  # fmt: skip
    """The sole wrenches of the module docstring into ``x`` (f_x, f_z, m per foot) for the ankle
    points ``rel`` (n, 2; m, from the CoM), the loaded extents (n, 2), the loaded feet ``on`` (n,)
    and the wrench ``w`` (3,); the solver's exit flag (a failed solve gives no force)."""
    sole_qp_objective(g, h0, wf, wm, rel, w, h, f)
    sole_qp_bounds(a, bu, bl, extent, on, MAX_WRENCH)
    flag = qp_solve(h, f, a, bu, bl, x, QP_MAX_ITERATIONS)
    if flag < QP_OPTIMAL:
        for k in range(x.size):
            x[k] = 0.0
    sole_qp_clean(x, on, extent, mu)
    return flag


@kernel
def solve_sole_qp(
    g: FloatArray, h0: FloatArray, h: FloatArray, f: FloatArray, a: FloatArray, bu: FloatArray,
    bl: FloatArray, weights: FloatArray, rel: FloatArray, extent: FloatArray, on: FloatArray,
    w: FloatArray, x: FloatArray,
) -> int:  # fmt: skip
    """:func:`sole_qp` as a kernel of its own (``weights``: w_f, w_m, mu)."""
    return sole_qp(g, h0, h, f, a, bu, bl, weights[0], weights[1], weights[2], rel, extent, on, w, x)


def sole_qp_matrices(
    n_feet: int, friction: float, force_weight: float, moment_weight: float, regularization: float
) -> dict[str, FloatArray]:
    """The QP's arrays for ``n_feet`` soles: ``a`` (the rows), ``bu``, ``bl`` (simple bounds first,
    as daqp takes them), ``g`` (the wrench map, its moment row filled per solve), ``h0``."""
    if n_feet < 1:
        raise ParameterError("n_feet", n_feet, "must be >= 1")
    if not friction > 0:
        raise ParameterError("body.friction", friction, "must be > 0")
    nv = STRIDE * n_feet
    a = np.zeros((ROWS * n_feet, nv))
    for i in range(n_feet):
        r, c = ROWS * i, STRIDE * i
        a[r, c : c + 2] = (1.0, -friction)  # f_x - mu f_z <= 0
        a[r + 1, c : c + 2] = (-1.0, -friction)  # -f_x - mu f_z <= 0
        a[r + 2, c + 2] = 1.0  # m - t f_z <= 0
        a[r + 3, c + 2] = -1.0  # -m + r f_z <= 0
    bu = np.concatenate([np.full(nv, MAX_WRENCH), np.zeros(ROWS * n_feet)])
    bl = np.concatenate([np.full(nv, -MAX_WRENCH), np.full(ROWS * n_feet, NO_LOWER_BOUND)])
    g = np.zeros((3, nv))
    g[0, 0::STRIDE] = 1.0
    g[1, 1::STRIDE] = 1.0
    g[2, 2::STRIDE] = -1.0  # the sole's own moment
    g01 = g[:2]
    h0 = force_weight * (g01.T @ g01) + regularization * np.eye(nv)
    return {"a": a, "bu": bu, "bl": bl, "g": g, "h0": h0, "h": np.zeros((nv, nv)), "f": np.zeros(nv)}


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
    """The QP of the module docstring for ``n_feet`` flat soles: its arrays and :func:`sole_qp`."""

    def __init__(
        self,
        n_feet: int,
        friction: float,
        *,
        force_weight: float = 1.0,
        moment_weight: float = 100.0,
        regularization: float = 1e-4,
    ) -> None:
        self.n = n_feet
        self.mu = friction
        self.force_weight, self.moment_weight = force_weight, moment_weight
        arrays = sole_qp_matrices(n_feet, friction, force_weight, moment_weight, regularization)
        self.a, self.bu, self.bl = arrays["a"], arrays["bu"], arrays["bl"]
        self.g, self.h0, self.h, self.f = arrays["g"], arrays["h0"], arrays["h"], arrays["f"]
        self._weights = np.array([force_weight, moment_weight, friction])
        #: the last solution, flat: (f_x, f_z, m) per foot
        self.x = np.zeros(STRIDE * n_feet)

    def solve(
        self, ankle_rel_com: FloatArray, extent: FloatArray, active: NDArray[np.bool_], wrench: FloatArray
    ) -> FootWrenchSolution:
        """Distribute ``wrench`` ([F_x, F_z, M_y]: N, N, N m) over the active feet.

        ``ankle_rel_com``: (n_feet, 2) ankle points relative to the centre of mass (m);
        ``extent``: (n_feet, 2) rows ``(r_i, t_i)``, the loaded sole's rear and front edge from the
        ankle along x (m, ``r <= t``); ``active``: which feet bear load. Inactive feet carry nothing.
        """
        pts = np.ascontiguousarray(ankle_rel_com, dtype=float).reshape(self.n, 2)
        ext = np.ascontiguousarray(extent, dtype=float).reshape(self.n, 2)
        on = np.asarray(active, dtype=bool).reshape(self.n).astype(float)
        w = np.ascontiguousarray(wrench, dtype=float).reshape(3)
        if not (math.isfinite(float(pts.sum() + ext.sum())) and math.isfinite(float(w.sum()))):
            raise ParameterError("wrench", w.tolist(), "must be finite (ankle points, soles and wrench)")
        exitflag = solve_sole_qp(
            self.g, self.h0, self.h, self.f, self.a, self.bu, self.bl, self._weights, pts, ext, on, w, self.x
        )
        x = self.x.reshape(self.n, STRIDE).copy()
        achieved = self.g @ self.x
        return FootWrenchSolution(
            wrenches=x, wrench=achieved, wrench_error=achieved - w, exitflag=int(exitflag)
        )


__all__ = [
    "MAX_WRENCH",
    "QP_MAX_ITERATIONS",
    "FootWrenchQP",
    "FootWrenchSolution",
    "sole_qp",
    "sole_qp_bounds",
    "sole_qp_clean",
    "sole_qp_matrices",
    "sole_qp_objective",
    "solve_sole_qp",
]
