"""Small arithmetic helpers for compiled kernels, with one meaning in machine code and in Python.

Python's ``min``/``max`` and numba's differ where an argument is NaN; these do not: a NaN goes
through (so that a diverged value is seen as such, never clipped into range).
"""

from __future__ import annotations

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


__all__ = ["clip", "larger", "smaller"]
