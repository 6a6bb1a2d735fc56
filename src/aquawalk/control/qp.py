"""A small dense QP solver for compiled kernels: the dual active-set method of Goldfarb and Idnani.

Solves, for a symmetric positive definite ``H`` (n x n) and the problem layout daqp takes
(simple bounds on the first ``n`` entries of ``bu``/``bl``, then one two-sided row of ``A`` per
further entry)::

    min 1/2 x^T H x + f^T x    s.t.   bl[:n] <= x <= bu[:n],   bl[n:] <= A x <= bu[n:]

Bounds of ``+-1e29`` or beyond are absent; a variable whose two bounds are equal is fixed and
taken out of the problem. The method (Goldfarb & Idnani, Math. Programming 27, 1983) starts from
the unconstrained minimum ``-H^-1 f`` and adds the most violated constraint at each step, moving
in the primal space along ``z = H_A n`` and in the dual space along ``r = N_A^* n`` (``H_A``, the
inverse Hessian reduced to the active set's null space, and ``N_A^*``, its pseudo-inverse, are
formed densely: the problems here have a few to a few tens of variables), dropping a constraint
whose multiplier reaches zero: every step keeps the active set's multipliers nonnegative, and the
solution is optimal once no constraint is violated. The sole-wrench QP of Eq 16-18
(:mod:`~aquawalk.control.sole_qp`) runs it inside the controller's compiled tick; the tests hold
it to daqp's Python API on random and recorded problems.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable

FloatArray = NDArray[np.float64]

#: a bound at or beyond this magnitude is no bound
NO_BOUND = 1e29
#: :func:`qp_solve`'s exit flags (daqp's meaning: 1 optimal, below 1 a failure)
QP_OPTIMAL, QP_INFEASIBLE, QP_ITERATIONS = 1, -1, -2
#: feasibility tolerance of a constraint (in its own units)
QP_TOLERANCE = 1e-10


@jitable
def _constraints(
    a: FloatArray, bu: FloatArray, bl: FloatArray, free: NDArray[np.int64], nf: int, fixed_x: FloatArray,
    c: FloatArray, b: FloatArray,
) -> int:  # fmt: skip
    """The constraints as rows ``c[k] . x_free >= b[k]`` over the free variables (the fixed ones'
    share moved into ``b``); their number."""
    n = fixed_x.size
    m = 0
    for jf in range(nf):
        j = free[jf]
        if bl[j] > -NO_BOUND:
            c[m, :nf] = 0.0
            c[m, jf] = 1.0
            b[m] = bl[j]
            m += 1
        if bu[j] < NO_BOUND:
            c[m, :nf] = 0.0
            c[m, jf] = -1.0
            b[m] = -bu[j]
            m += 1
    for i in range(a.shape[0]):
        fixed = 0.0
        for j in range(n):
            fixed += a[i, j] * fixed_x[j]
        for sign in (1.0, -1.0):
            bound = bl[n + i] if sign > 0 else bu[n + i]
            if (sign > 0 and bound <= -NO_BOUND) or (sign < 0 and bound >= NO_BOUND):
                continue
            for jf in range(nf):
                c[m, jf] = sign * a[i, free[jf]]
            b[m] = sign * (bound - fixed)
            m += 1
    return m


@jitable
def cholesky(mat: FloatArray, q: int, low: FloatArray) -> bool:
    """``mat[:q, :q] = L L^T`` into ``low`` (``mat`` symmetric positive definite), in loops (the
    systems here are a few rows: a library call would cost more than the arithmetic); False when
    ``mat`` is not positive definite to working precision."""
    for i in range(q):
        for k in range(i + 1):
            s = mat[i, k]
            for j in range(k):
                s -= low[i, j] * low[k, j]
            if i == k:
                if s <= 0.0:
                    return False
                low[i, i] = np.sqrt(s)
            else:
                low[i, k] = s / low[k, k]
    return True


@jitable
def cholesky_solve(low: FloatArray, q: int, rhs: FloatArray, out: FloatArray) -> None:
    """``out = (L L^T)^-1 rhs`` for the factor ``low`` of :func:`cholesky`."""
    for i in range(q):  # L y = rhs
        s = rhs[i]
        for j in range(i):
            s -= low[i, j] * out[j]
        out[i] = s / low[i, i]
    for i in range(q - 1, -1, -1):  # L^T out = y
        s = out[i]
        for j in range(i + 1, q):
            s -= low[j, i] * out[j]
        out[i] = s / low[i, i]


@jitable
def _directions(
    low_g: FloatArray, c: FloatArray, active: NDArray[np.int64], q: int, p: int, z: FloatArray, r: FloatArray,
    work: FloatArray,
) -> bool:  # fmt: skip
    """``z = H_A n`` (primal) and ``r = N_A^* n`` (dual) for the normal ``n = c[p]`` and the active
    set's ``q`` rows: ``r = (N^T G^-1 N)^-1 N^T G^-1 n``, ``z = G^-1 (n - N r)`` (``G = L L^T``,
    ``low_g``); False when the active set's normals are dependent to working precision."""
    nf = z.size
    gn = work[0, :nf]
    cholesky_solve(low_g, nf, c[p], gn)
    if q == 0:
        z[:] = gn
        return True
    gnm = work[1 : 1 + q, :nf]  # (G^-1 N)^T: row k is G^-1 c[active[k]]
    for kk in range(q):
        cholesky_solve(low_g, nf, c[active[kk]], gnm[kk])
    m = work[1 + nf : 1 + nf + q, :q]
    rhs = work[1 + 2 * nf, :q]
    for a_ in range(q):
        ra = c[active[a_]]
        s = 0.0
        for k in range(nf):
            s += ra[k] * gn[k]
        rhs[a_] = s
        for b_ in range(q):
            s = 0.0
            for k in range(nf):
                s += ra[k] * gnm[b_, k]
            m[a_, b_] = s
    low = work[2 + 2 * nf : 2 + 2 * nf + q, :q]
    if not cholesky(m, q, low):
        return False
    cholesky_solve(low, q, rhs, r)
    for i in range(nf):
        s = gn[i]
        for kk in range(q):
            s -= gnm[kk, i] * r[kk]
        z[i] = s
    return True


@jitable
def qp_solve(
    h: FloatArray, f: FloatArray, a: FloatArray, bu: FloatArray, bl: FloatArray, x: FloatArray,
    max_iterations: int,
) -> int:  # fmt: skip
    """The QP of the module docstring into ``x``; its exit flag (:data:`QP_OPTIMAL`, or
    :data:`QP_INFEASIBLE` / :data:`QP_ITERATIONS` with ``x`` the last iterate)."""
    n = f.size
    free = np.empty(n, dtype=np.int64)
    fixed_x = np.zeros(n)
    nf = 0
    for j in range(n):
        if bl[j] == bu[j]:
            fixed_x[j] = bl[j]
        else:
            free[nf] = j
            nf += 1
    for j in range(n):
        x[j] = fixed_x[j]
    if nf == 0:
        return QP_OPTIMAL
    g = np.empty((nf, nf))
    lin = np.empty(nf)
    for i in range(nf):
        lin[i] = f[free[i]]
        for k in range(n):
            lin[i] += h[free[i], k] * fixed_x[k]
        for k in range(nf):
            g[i, k] = h[free[i], free[k]]
    low_g = np.empty((nf, nf))
    if not cholesky(g, nf, low_g):
        return QP_INFEASIBLE
    c = np.empty((2 * nf + 2 * a.shape[0], nf))
    b = np.empty(2 * nf + 2 * a.shape[0])
    m = _constraints(a, bu, bl, free, nf, fixed_x, c, b)
    xf = np.empty(nf)
    cholesky_solve(low_g, nf, lin, xf)
    for i in range(nf):
        xf[i] = -xf[i]
    work = np.empty((3 + 3 * nf + nf, max(nf, 1)))
    active = np.empty(nf + 1, dtype=np.int64)
    u = np.zeros(nf + 1)
    is_active = np.zeros(m, dtype=np.bool_)
    z, r = np.empty(nf), np.empty(nf + 1)
    q = 0
    flag = QP_ITERATIONS
    for _ in range(max_iterations):
        p, worst = -1, -QP_TOLERANCE
        for i in range(m):
            if not is_active[i]:
                s = -b[i]
                for k in range(nf):
                    s += c[i, k] * xf[k]
                if s < worst:
                    p, worst = i, s
        if p < 0:
            flag = QP_OPTIMAL
            break
        up = 0.0
        added = False
        while not added:
            if not _directions(low_g, c, active, q, p, z, r, work):
                flag = QP_INFEASIBLE
                break
            t1, drop = np.inf, -1
            for k in range(q):
                if r[k] > QP_TOLERANCE and u[k] / r[k] < t1:
                    t1, drop = u[k] / r[k], k
            zn, sp = 0.0, -b[p]
            for k in range(nf):
                zn += z[k] * c[p, k]
                sp += c[p, k] * xf[k]
            t2 = -sp / zn if zn > QP_TOLERANCE * QP_TOLERANCE else np.inf
            t = min(t1, t2)
            if t == np.inf:
                flag = QP_INFEASIBLE
                break
            if t2 < np.inf:
                for k in range(nf):
                    xf[k] += t * z[k]
            for k in range(q):
                u[k] -= t * r[k]
            up += t
            if t2 <= t1:
                active[q], u[q] = p, up
                is_active[p] = True
                q += 1
                added = True
            else:  # a multiplier reached zero: that constraint leaves the active set
                is_active[active[drop]] = False
                for k in range(drop, q - 1):
                    active[k], u[k] = active[k + 1], u[k + 1]
                q -= 1
        if flag == QP_INFEASIBLE:
            break
        if q > nf:  # cannot happen with independent constraints; guards the arrays
            flag = QP_INFEASIBLE
            break
    for jf in range(nf):
        x[free[jf]] = xf[jf]
    return flag


__all__ = ["NO_BOUND", "QP_INFEASIBLE", "QP_ITERATIONS", "QP_OPTIMAL", "QP_TOLERANCE", "qp_solve"]
