"""What the planar contact QPs (Eq 16-18) share: the wrench objective, the friction cone, daqp.

Both :class:`~aquawalk.control.force_qp.ContactForceQP` (a force per contact point) and
:class:`~aquawalk.control.foot_wrench_qp.FootWrenchQP` (a force and a moment per flat sole)
have, per contact ``i``, ``stride`` variables whose first two are the force ``(f_x, f_z)`` the
ground exerts there. The wrench about the centre of mass is ``G x`` with

    G[0] = sum f_x,    G[1] = sum f_z,    G[2] = sum (r_z f_x - r_x f_z) (+ the contact's own moment)

and the QP is the weighted least squares of Eq 16 with a small regularization::

    min (G x - w)^T W (G x - w) + eps |x|^2,     W = diag(w_f, w_f, w_m)

under the friction cone of Eq 18, exactly ``|f_x| <= mu f_z`` in the sagittal plane (the first
two inequality rows of each contact), and ``f_z >= 0``. The subclasses add their own rows and
bounds. The Hessian's force rows are constant and computed once; daqp is hot-started.
"""

from __future__ import annotations

import daqp
import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError

FloatArray = NDArray[np.float64]

#: lower bound written for the one-sided inequality rows (daqp takes two-sided bounds)
NO_LOWER_BOUND = -1e30


class PlanarWrenchQP:
    """A reusable daqp workspace for ``n`` planar contacts of ``stride`` variables each."""

    def __init__(
        self,
        n: int,
        friction: float,
        *,
        stride: int,
        rows_per_contact: int,
        bound: float,
        force_weight: float,
        moment_weight: float,
        regularization: float,
        count_name: str,
    ) -> None:
        if n < 1:
            raise ParameterError(count_name, n, "must be >= 1")
        if not friction > 0:
            raise ParameterError("body.friction", friction, "must be > 0")
        self.n = n
        self.mu = friction
        self._stride = stride
        nv = stride * n
        self._nv = nv
        # the friction rows of contact i: f_x - mu f_z <= 0 and -f_x - mu f_z <= 0
        self._A = np.zeros((rows_per_contact * n, nv))
        for i in range(n):
            r, c = rows_per_contact * i, stride * i
            self._A[r, c : c + 2] = (1.0, -friction)
            self._A[r + 1, c : c + 2] = (-1.0, -friction)
        # simple bounds first (daqp: the first nv entries of the bounds are bounds on x)
        self._bu = np.concatenate([np.full(nv, bound), np.zeros(rows_per_contact * n)])
        self._bl = np.concatenate([np.full(nv, -bound), np.full(rows_per_contact * n, NO_LOWER_BOUND)])
        self._G = np.zeros((3, nv))
        self._G[0, 0::stride] = 1.0
        self._G[1, 1::stride] = 1.0
        self._g2 = self._G[2]
        self._wf, self._wm = force_weight, moment_weight
        g01 = self._G[:2]
        self._H0 = force_weight * (g01.T @ g01) + regularization * np.eye(nv)
        self._h = np.empty((nv, nv))
        self._f = np.empty(nv)
        self._model = daqp.Model()
        self._setup = False

    def _objective(self, points_rel_com: FloatArray, wrench: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The moment row of ``G`` for the contact points (m, relative to the CoM), and the QP's
        ``H = G^T W G + eps I`` and ``f = -G^T W w``."""
        s = self._stride
        g2 = self._g2
        g2[0::s] = points_rel_com[:, 1]  # r_z f_x
        g2[1::s] = -points_rel_com[:, 0]  # - r_x f_z
        h = self._h
        np.multiply.outer(g2, self._wm * g2, out=h)
        h += self._H0
        f = self._f
        np.multiply(g2, -self._wm * float(wrench[2]), out=f)
        f[0::s] -= self._wf * float(wrench[0])
        f[1::s] -= self._wf * float(wrench[1])
        return h, f

    def _solve_qp(
        self, h: FloatArray, f: FloatArray, *, a_changed: bool = False
    ) -> tuple[FloatArray, int, int]:
        """Solve with daqp (set up on the first call, hot-started after); the variables as
        ``(n, stride)``, the exit flag and the iterations. A failed solve gives no force (always
        feasible) and its exit flag, so that the loop stays alive."""
        if not self._setup:
            self._model.setup(h, f, self._A, self._bu, self._bl)
            self._setup = True
        elif a_changed:
            self._model.update(H=h, f=f, A=self._A, bupper=self._bu, blower=self._bl)
        else:
            self._model.update(H=h, f=f, bupper=self._bu, blower=self._bl)
        x, _fval, exitflag, info = self._model.solve()
        if exitflag < 1:
            x = np.zeros(self._nv)
        return (
            np.asarray(x, dtype=float).reshape(self.n, self._stride).copy(),
            int(exitflag),
            int(info.get("iterations", 0)),
        )

    def _clean(self, x: FloatArray, active: NDArray[np.bool_]) -> None:
        """Make the bounds exact where they hold to the solver's tolerance: inactive contacts carry
        nothing, ``f_z >= 0``, ``|f_x| <= mu f_z``."""
        x[~active] = 0.0
        np.maximum(x[:, 1], 0.0, out=x[:, 1])
        np.clip(x[:, 0], -self.mu * x[:, 1], self.mu * x[:, 1], out=x[:, 0])
