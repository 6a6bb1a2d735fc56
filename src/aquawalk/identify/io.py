"""Reading and checking the identification data files.

Two CSV formats, one record per file:

* a free-decay trial: columns ``t,y`` (s, m), the displacement of the body hanging on the spring;
* a force-velocity table: columns ``v,force`` (m/s, N), the force of the flow on the body along
  the flow (a towing test or a CFD sweep; both signs of v allowed).

Every problem is a :class:`~aquawalk.errors.DataError` naming the file and the problem, with the
line number (the header is line 1) where one applies. Extra columns are ignored.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..csvio import read_columns
from ..errors import DataError
from ..files import write_columns_csv

FloatArray = NDArray[np.float64]

#: Fewest samples accepted in a free-decay record.
MIN_DECAY_SAMPLES = 20
#: Fewest rows accepted in a force-velocity table (two coefficients and an interval need three).
MIN_FORCE_ROWS = 3
#: Most data rows accepted in an identification file (decimate longer records).
MAX_ROWS = 1_000_000
#: Largest magnitude of a value in each column (s, m, m/s, N): far beyond any rig or towing tank,
#: and small enough that the fits cannot overflow.
VALUE_BOUNDS: dict[str, float] = {"t": 1e6, "y": 100.0, "v": 100.0, "force": 1e7}
UNITS: dict[str, str] = {"t": "s", "y": "m", "v": "m/s", "force": "N"}


@dataclasses.dataclass(frozen=True)
class DecayRecord:
    """One free-decay trial: time ``t_s`` (s, strictly increasing) and displacement ``y_m`` (m)."""

    source: str
    t_s: FloatArray
    y_m: FloatArray

    def to_csv(self, path: str | Path) -> Path:
        return _write_columns(path, ("t", "y"), (self.t_s, self.y_m))


@dataclasses.dataclass(frozen=True)
class ForceVelocityRecord:
    """A force-velocity table: flow speed ``velocity_mps`` (m/s) and force ``force_n`` (N) along it."""

    source: str
    velocity_mps: FloatArray
    force_n: FloatArray

    def to_csv(self, path: str | Path) -> Path:
        return _write_columns(path, ("v", "force"), (self.velocity_mps, self.force_n))


def decay_record(t: ArrayLike, y: ArrayLike, source: str = "<array>") -> DecayRecord:
    """A checked :class:`DecayRecord` from arrays (finite, same length, time strictly increasing)."""
    t_s = _vector(t, source, "t")
    y_m = _vector(y, source, "y")
    if t_s.size != y_m.size:
        raise DataError(source, f"t has {t_s.size} samples but y has {y_m.size}")
    if t_s.size < MIN_DECAY_SAMPLES:
        raise DataError(
            source, f"only {t_s.size} samples; a free-decay record needs at least {MIN_DECAY_SAMPLES}"
        )
    dt = np.diff(t_s)
    if np.any(dt == 0.0):
        i = int(np.flatnonzero(dt == 0.0)[0]) + 1
        raise DataError(source, f"time t is duplicated at line {i + 2} (t = {float(t_s[i]):g} s)")
    if np.any(dt < 0.0):
        i = int(np.flatnonzero(dt < 0.0)[0]) + 1
        raise DataError(
            source,
            f"time t is not increasing at line {i + 2} "
            f"(t = {float(t_s[i]):g} s after {float(t_s[i - 1]):g} s)",
        )
    return DecayRecord(source, t_s, y_m)


def force_velocity_record(v: ArrayLike, force: ArrayLike, source: str = "<array>") -> ForceVelocityRecord:
    """A checked :class:`ForceVelocityRecord` from arrays."""
    v_mps = _vector(v, source, "v")
    f_n = _vector(force, source, "force")
    if v_mps.size != f_n.size:
        raise DataError(source, f"v has {v_mps.size} values but force has {f_n.size}")
    if v_mps.size < MIN_FORCE_ROWS:
        raise DataError(source, f"only {v_mps.size} rows; the damping fit needs at least {MIN_FORCE_ROWS}")
    return ForceVelocityRecord(source, v_mps, f_n)


def read_decay_csv(path: str | Path) -> DecayRecord:
    """Read and check a free-decay trial (columns ``t,y``)."""
    cols = _read_columns(path, ("t", "y"))
    return decay_record(cols[0], cols[1], str(path))


def read_force_velocity_csv(path: str | Path) -> ForceVelocityRecord:
    """Read and check a force-velocity table (columns ``v,force``)."""
    cols = _read_columns(path, ("v", "force"))
    return force_velocity_record(cols[0], cols[1], str(path))


def _vector(x: ArrayLike, source: str, name: str) -> FloatArray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise DataError(source, f"column {name} is not numeric") from err
    if a.ndim != 1:
        raise DataError(source, f"column {name} must be one-dimensional")
    bad = ~np.isfinite(a)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise DataError(
            source, f"column {name} has {int(bad.sum())} NaN or infinite value(s), first at line {i + 2}"
        )
    lim = VALUE_BOUNDS.get(name)
    if lim is not None and a.size and float(np.max(np.abs(a))) > lim:
        i = int(np.argmax(np.abs(a)))
        raise DataError(
            source,
            f"column {name}, line {i + 2}: {float(a[i]):g} {UNITS[name]} is out of range "
            f"(|{name}| <= {lim:g} {UNITS[name]})",
        )
    return a


def _read_columns(path: str | Path, names: Sequence[str]) -> list[FloatArray]:
    return read_columns(path, names, max_rows=MAX_ROWS, bounds=VALUE_BOUNDS, units=UNITS)


def _write_columns(path: str | Path, names: Sequence[str], columns: Sequence[FloatArray]) -> Path:
    return write_columns_csv(path, names, columns)
