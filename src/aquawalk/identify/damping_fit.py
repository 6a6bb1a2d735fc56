"""Damping coefficients from force-velocity data (paper section 2.5.2, Fig 18; Eq 4).

The force of a flow of speed v on a body at rest (or the force needed to tow the body at -v
through still water), along the flow, is Eq 4's damping::

    force = X_u v + X_u|u| |v| v            X_u >= 0, X_u|u| >= 0

``X_u`` and ``X_u|u|`` are magnitudes, the convention of :mod:`aquawalk.hydro.uip` and of
``[body]``. The fit is a non-negative least-squares problem (:func:`scipy.optimize.nnls`) in the
two coefficients. The 95 % intervals are ``estimate ± t_(0.975, n-2) se`` with the standard errors
from the covariance ``s^2 (A^T A)^-1`` of the unconstrained problem, their lower ends clipped at 0
(the coefficients are non-negative). When a coefficient sits on its bound the interval of the
other is that of the one-coefficient model.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import nnls
from scipy.stats import t as student_t

from ..errors import DataError, ParameterError
from ..files import write_text_atomic
from ..hydro.uip import horizontal_damping
from .io import ForceVelocityRecord

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class DampingFit:
    """X_u (N s/m) and X_u|u| (N s^2/m^2) with their confidence intervals (Eq 4, Fig 18)."""

    linear_damping: float
    quadratic_damping: float
    linear_damping_ci: tuple[float, float]
    quadratic_damping_ci: tuple[float, float]
    linear_damping_stderr: float
    quadratic_damping_stderr: float
    r_squared: float
    residual_std_n: float
    n_points: int
    confidence: float

    def predict(self, v_mps: ArrayLike) -> FloatArray:
        """force = X_u v + X_u|u| |v| v in N at flow speeds ``v_mps``: the damping law of Eq 4
        (:func:`~aquawalk.hydro.uip.horizontal_damping`, the flow along x) with the fitted
        coefficients."""
        v = np.asarray(v_mps, dtype=float)
        xu, xuu = self.linear_damping, self.quadratic_damping
        force, _ = horizontal_damping(v, 0.0 * v, xu, xu, xuu, xuu)
        return np.asarray(force, dtype=float)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "linear_damping": self.linear_damping,
            "quadratic_damping": self.quadratic_damping,
            "linear_damping_ci": list(self.linear_damping_ci),
            "quadratic_damping_ci": list(self.quadratic_damping_ci),
            "r_squared": self.r_squared,
        }

    def to_csv(self, path: str | Path) -> Path:
        """One row per coefficient: estimate, standard error and interval."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        lines = [
            "coefficient,unit,estimate,stderr,ci_low,ci_high",
            f"linear_damping,N s/m,{self.linear_damping:.9g},{self.linear_damping_stderr:.9g},"
            f"{self.linear_damping_ci[0]:.9g},{self.linear_damping_ci[1]:.9g}",
            f"quadratic_damping,N s^2/m^2,{self.quadratic_damping:.9g},{self.quadratic_damping_stderr:.9g},"
            f"{self.quadratic_damping_ci[0]:.9g},{self.quadratic_damping_ci[1]:.9g}",
        ]
        write_text_atomic(p, "\n".join(lines) + "\n")
        return p


def fit_damping(record: ForceVelocityRecord, confidence: float = 0.95) -> DampingFit:
    """Non-negative least squares of force = X_u v + X_u|u| |v| v, with intervals."""
    if not (0.0 < confidence < 1.0):
        raise ParameterError("confidence", confidence, "must be in (0, 1)")
    src = record.source
    v = record.velocity_mps
    f = record.force_n
    speeds = np.unique(np.abs(v[v != 0.0]))
    if speeds.size < 2:
        raise DataError(
            src,
            "needs at least two distinct non-zero speeds |v| to separate X_u from X_u|u| "
            f"(found {speeds.size})",
        )
    with np.errstate(over="ignore"):
        design = np.column_stack([v, np.abs(v) * v])
    if not (np.all(np.isfinite(design)) and np.all(np.abs(design) < 1e150) and np.all(np.abs(f) < 1e150)):
        raise DataError(
            src, "velocities or forces too large to fit (|v| v overflows); check the units (m/s, N)"
        )
    coef, _ = nnls(design, f)
    if not np.any(coef > 0.0):
        raise DataError(
            src,
            "no damping found: the force does not grow along v (best non-negative fit is zero); the force "
            "must be the flow's force on the body along v (positive for v > 0)",
        )
    pred = design @ coef
    resid = f - pred
    n = v.size
    dof = n - 2
    ss_res = float(resid @ resid)
    ss_tot = float(np.sum((f - f.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0.0 else math.nan
    s2 = ss_res / dof if dof > 0 else math.nan
    active = coef > 0.0
    se = np.full(2, math.nan)
    sub = design[:, active] if not np.all(active) else design
    cov = s2 * np.linalg.inv(sub.T @ sub)
    se_sub = np.sqrt(np.diag(cov))
    if np.all(active):
        se[:] = se_sub
    else:
        se[active] = se_sub
        # the bound coefficient: its unconstrained standard error, for an upper limit
        se[~active] = np.sqrt(np.diag(s2 * np.linalg.inv(design.T @ design)))[~active]
    q = float(student_t.ppf(0.5 + confidence / 2.0, dof)) if dof > 0 else math.nan
    ci = [(max(0.0, float(c - q * s)), float(c + q * s)) for c, s in zip(coef, se, strict=True)]
    return DampingFit(
        linear_damping=float(coef[0]),
        quadratic_damping=float(coef[1]),
        linear_damping_ci=ci[0],
        quadratic_damping_ci=ci[1],
        linear_damping_stderr=float(se[0]),
        quadratic_damping_stderr=float(se[1]),
        r_squared=r2,
        residual_std_n=math.sqrt(s2) if math.isfinite(s2) else math.nan,
        n_points=n,
        confidence=confidence,
    )
