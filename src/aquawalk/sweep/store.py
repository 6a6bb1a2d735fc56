"""Where the rows of a sweep live: a Parquet dataset, one file per batch of finished cases.

Layout of the output folder ``DIR``::

    DIR/sweep.json          the sweep (axes, scenario, parameters): a resume must match it
    DIR/sweep.lock          held while a sweep runs on DIR (:mod:`aquawalk.sweep.lock`)
    DIR/rows/NAME.parquet   the rows of one batch of finished cases (a chunk a worker ran);
                            NAME = the first row's case_id, "-", the number of rows
    DIR/rows-unreadable/    row files that could not be read, moved aside by a resume
    DIR/rows-dropped/       row files holding rows a resume dropped (their other rows rewritten)
    DIR/summary.json        written by :mod:`aquawalk.sweep.summary`
    DIR/robustness.png
    DIR/envelope.png        scenario ``quadruped-current``: the operating envelope

A row file is written under a temporary name starting with a dot in ``DIR/rows/`` and renamed
into place with :func:`os.replace` (atomic on POSIX), so a reader never sees a partial file,
whenever the writing process is killed (files are not fsync'ed: a power cut is another matter);
Parquet readers skip dot files, and :meth:`RowStore.clean_partial` removes the leftovers of a
killed run. The finished cases are the rows of the ``*.parquet`` files (each case in one file):
resuming skips them. Files written before the rows had digests are not trusted: a resume moves
them aside as unreadable and runs their cases again.

Every row file carries Parquet page checksums and a digest per row (:mod:`aquawalk.sweep.rowfile`).
A resume reads every row file once (:meth:`RowStore.load`). A file that cannot be read as rows of
:data:`ROW_SCHEMA` (truncated, empty, another table) or fails a check (a bit changed on disk) is
moved to ``DIR/rows-unreadable/`` and its cases, no longer finished, run again. A row of a case
already read from another file (a copied file) is dropped as a ``duplicate``, and one of a case
that is not in the sweep as ``foreign``: the file is moved to ``DIR/rows-dropped/`` and the rows
it had left are written again as a file of their own, so that ``DIR/rows`` holds every case
once (:attr:`RowStore.dropped` counts them; the summary reports them). New rows are kept in
memory as they are written, so the summary at the end reads nothing back.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Collection, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa

from ..errors import DataError
from ..files import dumps, write_bytes_atomic
from .rowfile import COLUMNS, ROW_SCHEMA, encode_row_file, read_row_file, row_table

#: files and folders a sweep keeps in its output folder (anything else: not a sweep folder)
UNREADABLE_DIR = "rows-unreadable"
DROPPED_DIR = "rows-dropped"
SWEEP_ENTRIES = frozenset(
    {
        "sweep.json",
        "sweep.lock",
        "rows",
        UNREADABLE_DIR,
        DROPPED_DIR,
        "summary.json",
        "robustness.png",
        "envelope.png",
    }
)
#: why a resume drops a row
DROP_REASONS = ("duplicate", "foreign")


@dataclasses.dataclass(frozen=True)
class Moved:
    """A row file a resume moved aside: to ``DIR/rows-unreadable/`` (``dropped`` None), or to
    ``DIR/rows-dropped/`` with the rows dropped by reason and the file its other rows went to."""

    source: Path
    target: Path
    dropped: Mapping[str, int] | None = None
    rewritten: Path | None = None


class RowStore:
    """The output folder of one sweep."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out_dir = Path(out_dir)
        self.rows_dir = self.out_dir / "rows"
        self.unreadable_dir = self.out_dir / UNREADABLE_DIR
        self.dropped_dir = self.out_dir / DROPPED_DIR
        self.meta_path = self.out_dir / "sweep.json"
        self._tables: list[pa.Table] = []
        self._ids: set[str] = set()
        self._loaded = False
        #: rows the last :meth:`load` dropped, by reason (:data:`DROP_REASONS`)
        self.dropped: dict[str, int] = dict.fromkeys(DROP_REASONS, 0)
        #: row files the last :meth:`load` moved aside as unreadable
        self.unreadable = 0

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

    def check_folder(self, resume: bool, overwrite: bool = False) -> None:
        """Refuse a folder that is a file, holds something that is not a sweep, or (without
        ``resume`` or ``overwrite``) holds a sweep already."""
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise DataError(str(self.out_dir), "is not a folder")
        entries = self._entries()
        if entries and ("sweep.json" not in entries or not entries <= SWEEP_ENTRIES):
            foreign = sorted(entries - SWEEP_ENTRIES) or ["no sweep.json"]
            raise DataError(
                str(self.out_dir),
                f"is not a sweep folder (it holds {', '.join(foreign[:3])}): choose a new or empty folder",
            )
        if not resume and not overwrite and entries:
            raise DataError(
                f"--out {self.out_dir}",
                "is not empty: pass --resume to finish the sweep stored there, --overwrite to remove it "
                "and start again, or choose a new folder",
            )

    def remove_sweep(self) -> list[Path]:
        """Remove the sweep stored in the folder (what :data:`SWEEP_ENTRIES` names, but the lock,
        which the caller holds), after :meth:`check_folder` found nothing else there."""
        import shutil

        removed = []
        for name in sorted(SWEEP_ENTRIES - {"sweep.lock"}):
            p = self.out_dir / name
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            elif p.exists() or p.is_symlink():
                p.unlink()
            else:
                continue
            removed.append(p)
        return removed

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

    def load(self, expected: Collection[str] | None = None) -> list[Moved]:
        """Read every row file once; move the unreadable ones aside, drop the rows of a case read
        already (``duplicate``) or not in ``expected`` (``foreign``; None: every case belongs).
        Returns what was moved, one :class:`Moved` per file.
        """
        self._tables, self._ids, moved = [], set(), []
        self.dropped, self.unreadable = dict.fromkeys(DROP_REASONS, 0), 0
        for f in self.row_files():
            try:
                table = read_row_file(f)
            except DataError:
                moved.append(Moved(f, self._move_aside(f, self.unreadable_dir)))
                self.unreadable += 1
                continue
            ids = table.column("case_id").to_pylist()
            keep, dropped = [], dict.fromkeys(DROP_REASONS, 0)
            for i, cid in enumerate(ids):
                if expected is not None and cid not in expected:
                    dropped["foreign"] += 1
                elif cid in self._ids:
                    dropped["duplicate"] += 1
                else:
                    keep.append(i)
                    self._ids.add(cid)
            if len(keep) < len(ids):
                for reason, n in dropped.items():
                    self.dropped[reason] += n
                rewritten = self._write_table(table.take(keep)) if keep else None
                moved.append(Moved(f, self._move_aside(f, self.dropped_dir), dropped, rewritten))
                if not keep:
                    continue
                table = table.take(keep)
            self._tables.append(table)
        self._loaded = True
        return moved

    def _move_aside(self, f: Path, folder: Path) -> Path:
        folder.mkdir(parents=True, exist_ok=True)
        target = folder / f.name
        k = 1
        while target.exists():
            target = folder / f"{f.name}.{k}"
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
        table = row_table(rows)
        path = self._write_table(table)
        if self._loaded:
            self._tables.append(table)
            self._ids.update(str(row["case_id"]) for row in rows)
        return path

    def _write_table(self, table: pa.Table) -> Path:
        """Write ``table`` as ``rows/<first case_id>-<n>.parquet`` (``-<n>.<k>.parquet`` when that
        name is taken: never over another file)."""
        stem = f"{table.column('case_id')[0].as_py()}-{table.num_rows}"
        path, k = self.rows_dir / f"{stem}.parquet", 1
        while path.exists():
            path, k = self.rows_dir / f"{stem}.{k}.parquet", k + 1
        _write_atomic(path, encode_row_file(table))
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


def read_row_files(files: Iterable[Path]) -> pd.DataFrame:
    return _frame([read_row_file(f) for f in files])


def _frame(tables: Sequence[pa.Table]) -> pd.DataFrame:
    table = pa.concat_tables(tables) if tables else ROW_SCHEMA.empty_table()
    frame: pd.DataFrame = table.to_pandas()
    return frame.sort_values("case_id", kind="stable").reset_index(drop=True)


def _comparable(meta: Mapping[str, Any]) -> dict[str, Any]:
    """The parts of sweep.json that define the cases (the parameter file's path may move)."""
    return {k: v for k, v in meta.items() if k != "params_path"}


def _write_atomic(path: Path, data: bytes) -> None:
    write_bytes_atomic(path, data)


__all__ = [
    "COLUMNS",
    "DROPPED_DIR",
    "DROP_REASONS",
    "ROW_SCHEMA",
    "SWEEP_ENTRIES",
    "UNREADABLE_DIR",
    "Moved",
    "RowStore",
    "read_row_files",
]
