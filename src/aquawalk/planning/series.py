"""Reading time series from CSV files (``t`` plus named columns), with clear errors.

The planner's inputs (``aquawalk plan --zmp-ref`` and ``--fluid-velocity-csv``) are read by the
streaming reader of :mod:`aquawalk.csvio`, within these limits (one-line errors beyond them):

- at most :data:`MAX_ROWS` rows and a time span of at most :data:`MAX_SPAN_S` (a day);
- |t| <= :data:`MAX_TIME_S`; a Uzmp reference within |uzmp_ref| <= :data:`VALUE_BOUNDS` ``["uzmp_ref"]``
  (1 km from the start); a fluid velocity within |v| <= ``VALUE_BOUNDS["v"]`` (5 m/s, the sweep's
  bound on a push and about 15 times the slip limit of Eq 24 with Table 2).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..csvio import read_columns
from ..errors import DataError
from .planner import FloatArray

#: most rows of a planner input (a day at 100 Hz is 8.64 million)
MAX_ROWS = 10_000_000
#: longest time span of a planner input, s (a day)
MAX_SPAN_S = 86_400.0
#: largest |t| of a planner input, s
MAX_TIME_S = 1e7
#: largest magnitude of a value per column (m, m/s)
VALUE_BOUNDS: dict[str, float] = {"t": MAX_TIME_S, "uzmp_ref": 1000.0, "v": 5.0}
UNITS: dict[str, str] = {"t": "s", "uzmp_ref": "m", "v": "m/s"}


def read_series(
    path: str | Path,
    columns: tuple[str, ...],
    dt: float | None = None,
    bounds: Mapping[str, float] | None = None,
) -> dict[str, FloatArray]:
    """Read the columns ``columns`` (the first one is time, s) of a CSV file with a header row.

    Checks: the file is a readable regular file, every column is present (once) and numeric, no
    NaN or infinity, values within ``bounds`` (default :data:`VALUE_BOUNDS`), at least 2 rows,
    time strictly increasing over at most :data:`MAX_SPAN_S` and, when ``dt`` is given, uniformly
    spaced by ``dt``. Raises :class:`DataError` naming the file, the column and the line.
    """
    src = str(path)
    limits = dict(VALUE_BOUNDS if bounds is None else bounds)
    values = read_columns(path, columns, max_rows=MAX_ROWS, bounds=limits, units=UNITS)
    out: dict[str, FloatArray] = dict(zip(columns, values, strict=True))
    t = out[columns[0]]
    if t.size < 2:
        raise DataError(src, f"needs at least 2 rows, found {t.size}")
    step = np.diff(t)
    if np.any(step <= 0):
        i = int(np.flatnonzero(step <= 0)[0])
        raise DataError(
            src,
            f"column {columns[0]} must be strictly increasing: "
            f"{float(t[i]):g} then {float(t[i + 1]):g} on line {i + 3}",
        )
    span = float(t[-1] - t[0])
    if span > MAX_SPAN_S:
        raise DataError(
            src, f"column {columns[0]} spans {span:g} s; at most {MAX_SPAN_S:g} s (a day) can be planned"
        )
    if dt is not None:
        tol = 1e-6 * dt + 1e-9
        off = np.flatnonzero(np.abs(step - dt) > tol)
        if off.size:
            i = int(off[0])
            raise DataError(
                src,
                f"column {columns[0]} must be sampled every {dt:g} s (the method's dt); "
                f"step {float(step[i]):g} s between lines {i + 2} and {i + 3}",
            )
    return out
