"""Contact-force distribution (Eq 16-18) as a small QP solved with daqp.

Planar robot (x forward, z up). Each contact point i of a foot in contact carries a force
``f_i = (f_x, f_z)``. The forces must produce the wrench ``w = [F_x, F_z, M_y]`` that the ground
has to exert on the robot about its centre of mass (Eq 16)::

    sum_i f_i = [F_x, F_z],      sum_i (r_z,i f_x,i - r_x,i f_z,i) = M_y,     r_i = p_i - c

and stay in the friction cone (Eq 18). The paper prints Eq 18 as ``sqrt(f_x + f_y) <= mu f_z``;
the Euclidean cone is ``sqrt(f_x^2 + f_y^2) <= mu f_z``. In the sagittal plane (``f_y = 0``) it is
exactly the pair of linear inequalities ``|f_x| <= mu f_z``, so the QP below is exact, not a
pyramid approximation. Each contact also has ``f_z >= 0`` (the ground only pushes).

Because several contacts share the load (Eq 16 has many solutions in double support) the QP
minimizes the weighted wrench error plus a small regularization of the forces::

    min_f  (G f - w)^T W (G f - w) + eps |f|^2    s.t.  |f_x,i| <= mu f_z,i,  0 <= f_z,i <= f_max

The wrench is a soft target: a wrench outside the cone gives the nearest feasible forces and
the residual is reported (``wrench_error``), never an exception in the loop.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from .wrench_qp import PlanarWrenchQP

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class ForceSolution:
    """Forces per contact point (N, rows ``[f_x, f_z]``), their wrench error and solver status."""

    forces: FloatArray  # (n_points, 2)
    wrench: FloatArray  # (3,) achieved [F_x, F_z, M_y]
    wrench_error: FloatArray  # (3,) achieved - desired
    exitflag: int
    iterations: int


class ContactForceQP(PlanarWrenchQP):
    """A reusable daqp workspace for up to ``n_points`` planar contact points."""

    def __init__(
        self,
        n_points: int,
        friction: float,
        *,
        force_weight: float = 1.0,
        moment_weight: float = 10.0,
        regularization: float = 1e-4,
        max_normal_force_n: float = 1e4,
    ) -> None:
        super().__init__(
            n_points,
            friction,
            stride=2,
            rows_per_contact=2,
            bound=max_normal_force_n,
            force_weight=force_weight,
            moment_weight=moment_weight,
            regularization=regularization,
            count_name="n_points",
        )
        self.W = np.diag([force_weight, force_weight, moment_weight])
        self.eps = regularization
        self.fmax = max_normal_force_n
        self._on = np.zeros(2 * n_points, dtype=bool)

    def solve(
        self, points_rel_com: FloatArray, active: NDArray[np.bool_], wrench: FloatArray
    ) -> ForceSolution:
        """Distribute ``wrench`` ([F_x, F_z, M_y] in N, N, N m) over the active contact points.

        ``points_rel_com``: (n_points, 2) contact positions relative to the centre of mass (m).
        Inactive points carry no force.
        """
        pts = np.asarray(points_rel_com, dtype=float).reshape(self.n, 2)
        act = np.asarray(active, dtype=bool).reshape(self.n)
        w = np.asarray(wrench, dtype=float).reshape(3)
        if not (math.isfinite(float(pts.sum())) and math.isfinite(float(w.sum()))):
            raise ParameterError("wrench", w.tolist(), "must be finite (contact points and wrench)")
        h, f = self._objective(pts, w)
        on = self._on
        on[0::2] = act
        on[1::2] = act
        bu, bl = self._bu, self._bl
        nv = 2 * self.n
        np.multiply(on, self.fmax, out=bu[:nv])
        bl[0:nv:2] = -bu[0:nv:2]
        bl[1:nv:2] = 0.0
        forces, exitflag, iterations = self._solve_qp(h, f)
        self._clean(forces, act)
        achieved = self._G @ forces.reshape(-1)
        return ForceSolution(
            forces=forces,
            wrench=achieved,
            wrench_error=achieved - w,
            exitflag=exitflag,
            iterations=iterations,
        )
