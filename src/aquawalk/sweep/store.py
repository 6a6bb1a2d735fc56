"""Where the rows of a sweep live: a Parquet dataset, one file per finished case.

Layout of the output folder ``DIR``::

    DIR/sweep.json        the sweep (axes, scenario, parameters): a resume must match it
    DIR/rows/ID.parquet   one row per finished case, ID = case_id
    DIR/summary.json      written by :mod:`aquawalk.sweep.summary`
    DIR/robustness.png

A row file is written under a temporary name starting with a dot in ``DIR/rows/`` and renamed
into place with :func:`os.replace` (atomic on POSIX), so a reader never sees a partial file,
whenever the writing process is killed (files are not fsync'ed: a power cut is another matter);
Parquet readers skip dot files, and :meth:`RowStore.clean_partial` removes the leftovers of a
killed run. The finished cases are the ``*.parquet`` files: resuming skips them.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..errors import DataError
from ..files import dumps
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
        ("seed", pa.int64()),
        ("duration_after_s", pa.float64()),
        ("params_digest", pa.string()),
        ("strategy", pa.string()),
        ("fell", pa.bool_()),
        ("fall_reason", pa.string()),
        ("recovered_at_s", pa.float64()),
        ("step_back_m", pa.float64()),
        ("max_uzmp_error_m", pa.float64()),
        ("max_slip_m", pa.float64()),
        ("wall_time_s", pa.float64()),
        ("error", pa.string()),
    ]
)
COLUMNS: tuple[str, ...] = tuple(ROW_SCHEMA.names)
assert COLUMNS[1 : 1 + len(INPUT_COLUMNS)] == INPUT_COLUMNS


class RowStore:
    """The output folder of one sweep."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out_dir = Path(out_dir)
        self.rows_dir = self.out_dir / "rows"
        self.meta_path = self.out_dir / "sweep.json"

    def is_empty(self) -> bool:
        """True when the folder does not exist or holds nothing."""
        return not self.out_dir.exists() or not any(self.out_dir.iterdir())

    def prepare(self, sweep: Mapping[str, Any], resume: bool) -> None:
        """Create the folder for a new sweep, or check that a resumed one is the same sweep.

        Without ``resume`` a non-empty folder is refused (rows of two sweeps never mix);
        with it, ``DIR/sweep.json`` must describe the same sweep.
        """
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise DataError(str(self.out_dir), "is not a folder")
        if not resume and not self.is_empty():
            raise DataError(
                str(self.out_dir),
                "is not empty: pass --resume to finish the sweep stored there, or choose a new folder",
            )
        wanted = json.loads(dumps(sweep))
        if self.meta_path.exists():
            try:
                stored = json.loads(self.meta_path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as err:
                raise DataError(str(self.meta_path), f"cannot read the stored sweep ({err})") from err
            if _comparable(stored) != _comparable(wanted):
                raise DataError(
                    str(self.meta_path),
                    "describes a different sweep (axes, scenario or parameters differ): "
                    "resume with the same sweep file, or choose a new folder",
                )
        elif resume and self.rows_dir.exists() and any(self.rows_dir.glob("*.parquet")):
            raise DataError(str(self.out_dir), "holds rows but no sweep.json: not a sweep folder")
        self.rows_dir.mkdir(parents=True, exist_ok=True)
        if not self.meta_path.exists():
            _write_atomic(self.meta_path, (dumps(sweep) + "\n").encode())
        self.clean_partial()

    def clean_partial(self) -> None:
        """Remove temporary files left by a killed run (never read as data)."""
        if self.rows_dir.exists():
            for p in self.rows_dir.glob(".*"):
                p.unlink(missing_ok=True)

    def finished_ids(self) -> set[str]:
        """case_ids of the finished cases (those with a row file)."""
        if not self.rows_dir.exists():
            return set()
        return {p.stem for p in self.rows_dir.glob("*.parquet") if not p.name.startswith(".")}

    def write_row(self, row: Mapping[str, Any]) -> Path:
        """Write one row atomically as ``rows/<case_id>.parquet``."""
        missing = [c for c in COLUMNS if c not in row]
        extra = [c for c in row if c not in ROW_SCHEMA.names]
        if missing or extra:
            raise DataError("row", f"missing columns {missing}, unknown columns {extra}")
        table = pa.Table.from_pylist([{c: row[c] for c in COLUMNS}], schema=ROW_SCHEMA)
        path = self.rows_dir / f"{row['case_id']}.parquet"
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        _write_atomic(path, sink.getvalue().to_pybytes())
        return path

    def read_rows(self) -> pd.DataFrame:
        """Every finished row as one DataFrame (columns :data:`COLUMNS`, sorted by case_id)."""
        files = sorted(p for p in self.rows_dir.glob("*.parquet") if not p.name.startswith("."))
        return read_row_files(files)


def read_row_files(files: Iterable[Path]) -> pd.DataFrame:
    tables = []
    for f in files:
        try:
            tables.append(pq.read_table(f, schema=ROW_SCHEMA))
        except (OSError, pa.ArrowInvalid) as err:
            raise DataError(str(f), f"unreadable row file ({err})") from err
    table = pa.concat_tables(tables) if tables else ROW_SCHEMA.empty_table()
    frame: pd.DataFrame = table.to_pandas()
    return frame.sort_values("case_id", kind="stable").reset_index(drop=True)


def _comparable(meta: Mapping[str, Any]) -> dict[str, Any]:
    """The parts of sweep.json that define the cases (the parameter file's path may move)."""
    return {k: v for k, v in meta.items() if k != "params_path"}


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
