"""Reading numeric CSV inputs: one streaming reader with limits, for every CSV a user gives.

The identification data (``t,y``, ``v,force``) and the planner's inputs (``--zmp-ref``,
``--fluid-velocity-csv``) are read by :func:`read_columns`. It reads the file line by line into
arrays, so memory stays bounded by the limits below, and refuses in one line, naming the file:

- a path that is not a regular file (a folder, ``/dev/zero``, a FIFO): refused before it is opened;
- a file that is not UTF-8 text (a UTF-8 byte-order mark is accepted);
- a header without a needed column, or with a column name twice;
- a line longer than :data:`MAX_LINE_CHARS`, a field longer than :data:`MAX_FIELD_CHARS` (128 KiB);
- more data rows than the caller's ``max_rows``;
- a cell that is not a finite number, or whose magnitude exceeds the caller's bound for its column.

Extra columns are ignored, and so are blank lines.
"""

from __future__ import annotations

import csv
import math
import os
import stat
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from .errors import DataError

FloatArray = NDArray[np.float64]

#: longest field of a CSV input, characters (the csv module's own default limit, 128 KiB)
MAX_FIELD_CHARS = 128 * 1024
#: longest physical line of a CSV input, characters
MAX_LINE_CHARS = 1024 * 1024
#: values are gathered in blocks of this many rows (memory grows with the rows read, not the file)
_BLOCK_ROWS = 65536


def check_regular_file(path: str | Path, what: str = "CSV file") -> Path:
    """``path`` if it is a regular file; a :class:`DataError` naming it otherwise (before opening:
    opening a FIFO would wait for a writer, and ``/dev/zero`` never ends)."""
    p = Path(path)
    try:
        info = os.stat(p)
    except FileNotFoundError as err:
        raise DataError(str(p), "cannot read file (file not found)") from err
    except OSError as err:
        raise DataError(str(p), f"cannot read file ({err.strerror})") from err
    if stat.S_ISDIR(info.st_mode):
        raise DataError(str(p), f"is a folder, not a {what}")
    if not stat.S_ISREG(info.st_mode):
        raise DataError(str(p), f"not a regular file (a device, FIFO or socket): give a {what}")
    return p


def _lines(fh: IO[str], source: str) -> Iterator[str]:
    n = 0
    while True:
        line = fh.readline(MAX_LINE_CHARS + 1)
        if not line:
            return
        n += 1
        if len(line) > MAX_LINE_CHARS:
            raise DataError(source, f"line {n} is longer than {MAX_LINE_CHARS} characters")
        yield line


def _plain(x: float) -> str:
    return f"{x:g}"


def read_columns(
    path: str | Path,
    names: Sequence[str],
    *,
    max_rows: int,
    bounds: Mapping[str, float] | None = None,
    units: Mapping[str, str] | None = None,
) -> list[FloatArray]:
    """The columns ``names`` of the CSV file ``path`` (header on line 1), as float arrays.

    ``max_rows``: most data rows accepted. ``bounds``: per column, the largest magnitude a value
    may have (``units`` names its unit in the message). Raises :class:`DataError` naming the file,
    the line and the column.
    """
    source = str(path)
    p = check_regular_file(path)
    limits = dict(bounds or {})
    unit = dict(units or {})
    try:
        with open(p, encoding="utf-8-sig", newline="") as fh:
            reader = csv.reader(_lines(fh, source))
            try:
                header_row = next(reader, None)
                if header_row is None:
                    raise DataError(source, f"empty file; expected a header {','.join(names)}")
                header = [h.strip() for h in header_row]
                index = _header_index(source, header, names)
                return _body(source, reader, names, index, max_rows, limits, unit)
            except csv.Error as err:
                raise DataError(source, f"line {reader.line_num}: not a readable CSV line ({err})") from err
    except UnicodeDecodeError as err:
        raise DataError(source, "not a text (UTF-8) CSV file") from err
    except OSError as err:
        raise DataError(source, f"cannot read file ({err.strerror})") from err


def _header_index(source: str, header: list[str], names: Sequence[str]) -> list[int]:
    seen: set[str] = set()
    for h in header:
        if h and h in seen:
            raise DataError(source, f"column {h!r} appears twice in the header")
        seen.add(h)
    missing = [n for n in names if n not in header]
    if missing:
        found = ",".join(header)[:80] if any(header) else "nothing"
        raise DataError(
            source, f"missing column(s) {', '.join(missing)} (header has {found}; expected {','.join(names)})"
        )
    return [header.index(n) for n in names]


def _body(
    source: str,
    reader: Any,
    names: Sequence[str],
    index: list[int],
    max_rows: int,
    limits: dict[str, float],
    unit: dict[str, str],
) -> list[FloatArray]:
    blocks: list[list[FloatArray]] = [[] for _ in names]
    cur = [np.empty(_BLOCK_ROWS) for _ in names]
    k = 0  # rows in the current block
    n = 0  # data rows so far
    for row in reader:
        line = reader.line_num
        if not any(c.strip() for c in row):
            continue  # blank lines are skipped
        if n >= max_rows:
            raise DataError(
                source, f"more than {max_rows:,} data rows (at most {max_rows:,}); split or decimate the file"
            )
        for j, (name, i) in enumerate(zip(names, index, strict=True)):
            text = row[i].strip() if i < len(row) else ""
            try:
                value = float(text)
            except ValueError:
                shown = text if len(text) <= 40 else text[:40] + "…"
                what = "empty" if not text else f"{shown!r} is not a number"
                raise DataError(source, f"column {name}, line {line}: {what}") from None
            if not math.isfinite(value):
                raise DataError(
                    source,
                    f"column {name}, line {line}: {text[:40]} is not a finite number (NaN or infinity)",
                )
            lim = limits.get(name)
            if lim is not None and abs(value) > lim:
                u = f" {unit[name]}" if name in unit else ""
                raise DataError(
                    source,
                    f"column {name}, line {line}: {_plain(value)}{u} is out of range "
                    f"(|{name}| <= {_plain(lim)}{u})",
                )
            cur[j][k] = value
        k += 1
        n += 1
        if k == _BLOCK_ROWS:
            for j in range(len(names)):
                blocks[j].append(cur[j])
            cur = [np.empty(_BLOCK_ROWS) for _ in names]
            k = 0
    return [np.concatenate([*blocks[j], cur[j][:k]]) for j in range(len(names))]
