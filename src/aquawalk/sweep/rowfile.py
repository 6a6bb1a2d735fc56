"""One row file of a sweep: its schema, how it is written, and how it is checked when read back.

A row file is Parquet with two guards against a file that changed on disk after it was written:

- **page checksums** (Parquet's CRC-32 of every data page, written by pyarrow with
  ``write_page_checksum`` and verified on read with ``page_checksum_verification``): a flipped
  bit in a page fails the read;
- a **row digest** column, ``row_digest``: the first 32 hex digits of the SHA-256 of the compact
  JSON array ``[k, n, value, ...]`` (the row's place ``k`` among the file's ``n`` rows, then its
  value in every column of :data:`ROW_SCHEMA`, in order), recomputed from what is read back. It
  covers what the page checksums do not (the page headers, the file's footer: a changed type,
  count or offset that still decodes; a row lost or moved).

:func:`read_row_file` raises :class:`~aquawalk.errors.DataError` for a file that fails either
check, or is not a row file at all (truncated, empty, another table); the store then moves it
aside and its cases run again.

A file written before a column was added (:data:`LATER_COLUMNS`, in the order they were added:
the columns of one of :data:`FILE_SCHEMAS`, its digests over them) is checked as it was written
and read with the columns it lacks at their defaults, so that a sweep stored then resumes without
running its cases again.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from ..errors import DataError
from .cases import INPUT_COLUMNS

#: Arrow type of every column of a row, in table order.
ROW_SCHEMA = pa.schema(
    [
        ("case_id", pa.string()),
        ("scenario", pa.string()),
        ("peak_velocity_mps", pa.float64()),
        ("duration_s", pa.float64()),
        ("added_mass_scale", pa.float64()),
        ("damping_scale", pa.float64()),
        ("buoyancy_scale", pa.float64()),
        ("reaction", pa.bool_()),
        ("mount", pa.string()),
        ("planner_model", pa.string()),
        ("seed", pa.int64()),
        ("duration_after_s", pa.float64()),
        ("params_digest", pa.string()),
        ("strategy", pa.string()),
        ("walk_speed_mps", pa.float64()),
        ("thrust", pa.bool_()),
        ("current_heading_deg", pa.float64()),
        ("fell", pa.bool_()),
        ("fall_reason", pa.string()),
        ("recovered_at_s", pa.float64()),
        ("step_back_m", pa.float64()),
        ("max_uzmp_error_m", pa.float64()),
        ("max_slip_m", pa.float64()),
        ("wall_time_s", pa.float64()),
        ("trunk_speed_mps", pa.float64()),
        ("max_com_plan_error_m", pa.float64()),
        ("error", pa.string()),
    ]
)
COLUMNS: tuple[str, ...] = tuple(ROW_SCHEMA.names)
assert COLUMNS[1 : 1 + len(INPUT_COLUMNS)] == INPUT_COLUMNS

#: Columns added after row files were stored, in the order they were added, with the value an
#: older file's rows read as.
LATER_COLUMNS: dict[str, Any] = {"current_heading_deg": 0.0, "max_com_plan_error_m": None}
#: The row of files written before :data:`LATER_COLUMNS` were added (the oldest).
LEGACY_ROW_SCHEMA = pa.schema([f for f in ROW_SCHEMA if f.name not in LATER_COLUMNS])

DIGEST_COLUMN = "row_digest"
#: the columns of a row file: a row's, then its digest
FILE_SCHEMA = ROW_SCHEMA.append(pa.field(DIGEST_COLUMN, pa.string()))
#: the file schemas of every generation, newest first: each lacks the later columns added after it
_LATER = tuple(LATER_COLUMNS)
FILE_SCHEMAS: tuple[pa.Schema, ...] = tuple(
    pa.schema([f for f in FILE_SCHEMA if f.name not in _LATER[k:]]) for k in range(len(_LATER), -1, -1)
)
#: the oldest generation's
LEGACY_FILE_SCHEMA = FILE_SCHEMAS[-1]


def row_digest(row: Mapping[str, Any], index: int, count: int, columns: Sequence[str] = COLUMNS) -> str:
    """The digest of a row's values, row ``index`` of ``count`` in its file (module docstring);
    ``columns``: those of the file's schema."""
    text = json.dumps([index, count, *(row[c] for c in columns)], separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def row_table(rows: Sequence[Mapping[str, Any]]) -> pa.Table:
    """The rows as a table of :data:`ROW_SCHEMA`; :class:`DataError` for a row without a column
    of the schema, or with one it does not have."""
    for row in rows:
        missing = [c for c in COLUMNS if c not in row]
        extra = [c for c in row if c not in ROW_SCHEMA.names]
        if missing or extra:
            raise DataError("row", f"missing columns {missing}, unknown columns {extra}")
    return pa.Table.from_pylist([{c: row[c] for c in COLUMNS} for row in rows], schema=ROW_SCHEMA)


def encode_row_file(table: pa.Table) -> bytes:
    """The bytes of a row file holding ``table`` (rows of :data:`ROW_SCHEMA`): each row's digest
    added, every data page with its checksum."""
    n = table.num_rows
    digests = [row_digest(row, k, n) for k, row in enumerate(table.to_pylist())]
    stored = table.append_column(FILE_SCHEMA.field(DIGEST_COLUMN), pa.array(digests, pa.string()))
    sink = pa.BufferOutputStream()
    pq.write_table(stored, sink, write_page_checksum=True)
    data: bytes = sink.getvalue().to_pybytes()
    return data


def read_row_file(path: Path) -> pa.Table:
    """The rows of one file (:data:`ROW_SCHEMA`), checked; :class:`DataError` if it fails a check."""
    try:
        return _checked_rows(path)
    except Exception as err:  # a corrupt file fails in any layer of the reader (Thrift, Arrow, UTF-8)
        why = str(err) if isinstance(err, _Unfit) else f"{type(err).__name__}: {err}"
        raise DataError(str(path), f"unreadable row file ({why})") from err


class _Unfit(Exception):
    """A file that reads, but is not what a row file holds."""


def _checked_rows(path: Path) -> pa.Table:
    table = pq.read_table(path, page_checksum_verification=True)
    for schema in FILE_SCHEMAS:
        if table.schema.names == schema.names:
            break
    else:
        raise _Unfit("not the columns of a sweep row")
    table = table.cast(schema)
    if table.num_rows == 0 or table.column("case_id").null_count:
        raise _Unfit("no rows, or a row without case_id")
    digests = table.column(DIGEST_COLUMN).to_pylist()
    rows = table.drop_columns([DIGEST_COLUMN])
    n = rows.num_rows
    for k, row in enumerate(rows.to_pylist()):
        if digests[k] != row_digest(row, k, n, rows.schema.names):
            raise _Unfit(f"row {k} ({row['case_id']}) does not match its digest: the file changed")
    for name, value in LATER_COLUMNS.items():
        if name not in rows.schema.names:
            field = ROW_SCHEMA.field(name)
            rows = rows.add_column(ROW_SCHEMA.get_field_index(name), field, pa.array([value] * n, field.type))
    return rows


__all__ = [
    "COLUMNS",
    "DIGEST_COLUMN",
    "FILE_SCHEMA",
    "FILE_SCHEMAS",
    "LATER_COLUMNS",
    "LEGACY_FILE_SCHEMA",
    "LEGACY_ROW_SCHEMA",
    "ROW_SCHEMA",
    "encode_row_file",
    "read_row_file",
    "row_digest",
    "row_table",
]
