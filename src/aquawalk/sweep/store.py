"""Where the rows of a sweep live: a Parquet dataset, one file per batch of finished cases.

Layout of the output folder ``DIR``::

    DIR/sweep.json          the sweep (axes, scenario, parameters): a resume must match it
    DIR/sweep.lock          held while a sweep runs on DIR (:mod:`aquawalk.sweep.lock`)
    DIR/rows/NAME.parquet   the rows of one batch of finished cases (a chunk a worker ran);
                            NAME = the first row's case_id, "-", the number of rows
    DIR/rows-unreadable/    row files that could not be read, moved aside by a resume
    DIR/summary.json        written by :mod:`aquawalk.sweep.summary`
    DIR/robustness.png

A row file is written under a temporary name starting with a dot in ``DIR/rows/`` and renamed
into place with :func:`os.replace` (atomic on POSIX), so a reader never sees a partial file,
whenever the writing process is killed (files are not fsync'ed: a power cut is another matter);
Parquet readers skip dot files, and :meth:`RowStore.clean_partial` removes the leftovers of a
killed run. The finished cases are the rows of the ``*.parquet`` files (each case in one file):
resuming skips them. Files of one row named ``CASE_ID.parquet`` (the layout before batches) are
read the same way.

A resume reads every row file once (:meth:`RowStore.load`). A file that cannot be read as rows of
:data:`ROW_SCHEMA` (truncated, empty, another table) is moved to ``DIR/rows-unreadable/`` and
its cases, no longer finished, run again. New rows are kept in memory as they are written, so the
summary at the end reads nothing back.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..errors import DataError
from ..files import dumps, write_bytes_atomic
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
        ("fell", pa.bool_()),
        ("fall_reason", pa.string()),
        ("recovered_at_s", pa.float64()),
        ("step_back_m", pa.float64()),
        ("max_uzmp_error_m", pa.float64()),
        ("max_slip_m", pa.float64()),
        ("wall_time_s", pa.float64()),
        ("trunk_speed_mps", pa.float64()),
        ("error", pa.string()),
    ]
)
COLUMNS: tuple[str, ...] = tuple(ROW_SCHEMA.names)
assert COLUMNS[1 : 1 + len(INPUT_COLUMNS)] == INPUT_COLUMNS


#: files and folders a sweep keeps in its output folder (anything else: not a sweep folder)
SWEEP_ENTRIES = frozenset(
    {"sweep.json", "sweep.lock", "rows", "rows-unreadable", "summary.json", "robustness.png"}
)
UNREADABLE_DIR = "rows-unreadable"


class RowStore:
    """The output folder of one sweep."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out_dir = Path(out_dir)
        self.rows_dir = self.out_dir / "rows"
        self.unreadable_dir = self.out_dir / UNREADABLE_DIR
        self.meta_path = self.out_dir / "sweep.json"
        self._tables: list[pa.Table] = []
        self._ids: set[str] = set()
        self._loaded = False

    def is_empty(self) -> bool:
        """True when the folder does not exist or holds nothing (a lock file and an empty rows/ aside)."""
        return not self._entries()

    def _entries(self) -> set[str]:
        if not self.out_dir.is_dir():
            return set()
        entries = {p.name for p in self.out_dir.iterdir()} - {"sweep.lock"}  # the lock decides who runs
        if "rows" in entries and self.rows_dir.is_dir() and not any(self.rows_dir.iterdir()):
            entries.discard("rows")
        return entries

    def check_folder(self, resume: bool) -> None:
        """Refuse a folder that is a file, holds something that is not a sweep, or (without
        ``resume``) holds a sweep already."""
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise DataError(str(self.out_dir), "is not a folder")
        entries = self._entries()
        if entries and ("sweep.json" not in entries or not entries <= SWEEP_ENTRIES):
            foreign = sorted(entries - SWEEP_ENTRIES) or ["no sweep.json"]
            raise DataError(
                str(self.out_dir),
                f"is not a sweep folder (it holds {', '.join(foreign[:3])}): choose a new or empty folder",
            )
        if not resume and entries:
            raise DataError(
                str(self.out_dir),
                "is not empty: pass --resume to finish the sweep stored there, or choose a new folder",
            )

    def prepare(self, sweep: Mapping[str, Any], resume: bool) -> None:
        """Create the folder for a new sweep, or check that a resumed one is the same sweep.

        Without ``resume`` a non-empty folder is refused (rows of two sweeps never mix), and so is
        a folder that holds anything but a sweep; with it, ``DIR/sweep.json`` must describe the
        same sweep.
        """
        self.check_folder(resume)
        wanted = json.loads(dumps(sweep))
        if self.meta_path.exists():
            try:
                stored = json.loads(self.meta_path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as err:
                raise DataError(str(self.meta_path), f"cannot read the stored sweep ({err})") from err
            if not isinstance(stored, dict) or _comparable(stored) != _comparable(wanted):
                raise DataError(
                    str(self.meta_path),
                    "describes a different sweep (axes, scenario or parameters differ): "
                    "resume with the same sweep file, or choose a new folder",
                )
        self.rows_dir.mkdir(parents=True, exist_ok=True)
        if not self.meta_path.exists():
            _write_atomic(self.meta_path, (dumps(sweep) + "\n").encode())
        self.clean_partial()

    def clean_partial(self) -> None:
        """Remove temporary files left by a killed run (never read as data)."""
        if self.rows_dir.exists():
            for p in self.rows_dir.glob(".*"):
                p.unlink(missing_ok=True)

    def row_files(self) -> list[Path]:
        """The row files, sorted by name (dot files are temporary and skipped)."""
        if not self.rows_dir.exists():
            return []
        return sorted(p for p in self.rows_dir.glob("*.parquet") if not p.name.startswith("."))

    def load(self) -> list[tuple[Path, Path]]:
        """Read every row file once; move the unreadable ones aside. Return ``(from, to)`` per move.

        A case found in two files (which a sweep never writes) counts once, from the first file.
        """
        self._tables, self._ids, moved = [], set(), []
        for f in self.row_files():
            try:
                table = _read_row_file(f)
            except DataError:
                moved.append((f, self._move_aside(f)))
                continue
            ids = table.column("case_id").to_pylist()
            if self._ids.isdisjoint(ids) and len(set(ids)) == len(ids):
                self._ids.update(ids)
                self._tables.append(table)
                continue
            keep = [i for i, cid in enumerate(ids) if cid not in self._ids and cid not in ids[:i]]
            table = table.take(keep)
            self._ids.update(table.column("case_id").to_pylist())
            self._tables.append(table)
        self._loaded = True
        return moved

    def _move_aside(self, f: Path) -> Path:
        self.unreadable_dir.mkdir(parents=True, exist_ok=True)
        target = self.unreadable_dir / f.name
        k = 1
        while target.exists():
            target = self.unreadable_dir / f"{f.name}.{k}"
            k += 1
        os.replace(f, target)
        return target

    def finished_ids(self) -> set[str]:
        """case_ids of the finished cases (the rows stored; read once, see :meth:`load`)."""
        if not self._loaded:
            self.load()
        return set(self._ids)

    def write_rows(self, rows: Sequence[Mapping[str, Any]]) -> Path:
        """Write a batch of rows atomically as one file ``rows/<first case_id>-<n>.parquet``."""
        if not rows:
            raise DataError("rows", "a batch needs at least one row")
        for row in rows:
            missing = [c for c in COLUMNS if c not in row]
            extra = [c for c in row if c not in ROW_SCHEMA.names]
            if missing or extra:
                raise DataError("row", f"missing columns {missing}, unknown columns {extra}")
        table = pa.Table.from_pylist([{c: row[c] for c in COLUMNS} for row in rows], schema=ROW_SCHEMA)
        path = self.rows_dir / f"{rows[0]['case_id']}-{len(rows)}.parquet"
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        _write_atomic(path, sink.getvalue().to_pybytes())
        if self._loaded:
            self._tables.append(table)
            self._ids.update(str(row["case_id"]) for row in rows)
        return path

    def write_row(self, row: Mapping[str, Any]) -> Path:
        """Write one row (a batch of one)."""
        return self.write_rows([row])

    def rows(self) -> pd.DataFrame:
        """Every row loaded or written by this store, as :meth:`read_rows` gives them."""
        if not self._loaded:
            self.load()
        return _frame(self._tables)

    def read_rows(self) -> pd.DataFrame:
        """Every row on disk as one DataFrame (columns :data:`COLUMNS`, sorted by case_id).

        An unreadable file raises :class:`DataError` naming it (nothing is moved).
        """
        return read_row_files(self.row_files())


def _read_row_file(f: Path) -> pa.Table:
    """The rows of one file, checked against :data:`ROW_SCHEMA`; :class:`DataError` if unreadable."""
    try:
        table = pq.read_table(f)
    except (OSError, pa.ArrowException) as err:
        raise DataError(str(f), f"unreadable row file ({err})") from err
    if table.schema.names != list(COLUMNS):
        raise DataError(str(f), "unreadable row file (not the columns of a sweep row)")
    try:
        table = table.cast(ROW_SCHEMA)
    except (pa.ArrowException, ValueError) as err:
        raise DataError(str(f), f"unreadable row file ({err})") from err
    if table.num_rows == 0 or table.column("case_id").null_count:
        raise DataError(str(f), "unreadable row file (no rows, or a row without case_id)")
    return table


def read_row_files(files: Iterable[Path]) -> pd.DataFrame:
    return _frame([_read_row_file(f) for f in files])


def _frame(tables: Sequence[pa.Table]) -> pd.DataFrame:
    table = pa.concat_tables(tables) if tables else ROW_SCHEMA.empty_table()
    frame: pd.DataFrame = table.to_pandas()
    return frame.sort_values("case_id", kind="stable").reset_index(drop=True)


def _comparable(meta: Mapping[str, Any]) -> dict[str, Any]:
    """The parts of sweep.json that define the cases (the parameter file's path may move)."""
    return {k: v for k, v in meta.items() if k != "params_path"}


def _write_atomic(path: Path, data: bytes) -> None:
    write_bytes_atomic(path, data)
