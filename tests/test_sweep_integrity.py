"""Sweep rows that cannot silently change: duplicated and foreign rows are dropped and counted, a
row file changed on disk is detected and its cases run again (never read back with other values)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aquawalk.sweep import LocalPoolEngine, RowStore, build_cases, config_from_mapping, run_sweep
from aquawalk.sweep.rowfile import DIGEST_COLUMN, read_row_file

SWEEP: dict[str, Any] = {
    "scenario": "pendulum",
    "peak_velocity_mps": [-0.05, -0.1, -0.2],
    "duration_s": [0.5, 1.0],
    "reaction": [True, False],
    "duration_after_s": 2.0,
}


def _run(out: Path, *, resume: bool = False, **axes: Any) -> Any:
    config = config_from_mapping({"sweep": {**SWEEP, **axes}})
    return run_sweep(config, out, LocalPoolEngine(1), resume=resume, chunk=4)


def _ids(**axes: Any) -> list[str]:
    return sorted(c.case_id for c in build_cases(config_from_mapping({"sweep": {**SWEEP, **axes}})))


def _frame(out: Path) -> pd.DataFrame:
    """The rows as any Parquet reader sees the folder (the digest column left out)."""
    rows = pd.read_parquet(out / "rows").drop(columns=[DIGEST_COLUMN])
    return rows.sort_values("case_id").reset_index(drop=True)


def test_a_duplicated_row_file_is_dropped_and_counted(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _run(out)
    before = _frame(out)
    files = sorted((out / "rows").glob("*.parquet"))
    copy = out / "rows" / f"{files[0].stem}-copy.parquet"
    shutil.copy(files[0], copy)  # every row of this file twice on disk
    n_copied = pq.read_metadata(copy).num_rows
    assert len(pd.read_parquet(out / "rows")) == len(before) + n_copied

    again = _run(out, resume=True)
    assert again.cases_run == 0 and again.cases_skipped == 12
    assert again.summary["rows_dropped"] == {"duplicate": n_copied, "foreign": 0}
    assert again.summary["cases_done"] == 12
    after = _frame(out)  # each case once on disk again, with its values
    pd.testing.assert_frame_equal(after, before)
    (aside,) = (out / "rows-dropped").iterdir()  # one of the two copies
    assert aside.name in (copy.name, files[0].name)
    assert json.loads((out / "summary.json").read_text())["rows_dropped"]["duplicate"] == n_copied


def test_foreign_rows_are_dropped_and_a_mixed_file_keeps_its_own_rows(tmp_path: Path) -> None:
    out, other = tmp_path / "out", tmp_path / "other"
    _run(out)
    before = _frame(out)
    _run(other, seeds=2)  # another sweep: its seed-1 cases are not cases of ``out``
    mine = set(_ids())
    foreign = [f for f in sorted((other / "rows").glob("*.parquet"))]
    theirs = pd.concat([read_row_file(f).to_pandas() for f in foreign])
    n_foreign = int((~theirs["case_id"].isin(mine)).sum())
    assert 0 < n_foreign < len(theirs)  # some files mix rows of both sweeps' cases
    for f in foreign:
        shutil.copy(f, out / "rows" / f"x{f.name}")

    again = _run(out, resume=True)
    assert again.summary["rows_dropped"] == {"duplicate": len(theirs) - n_foreign, "foreign": n_foreign}
    assert again.cases_run == 0 and again.summary["cases_done"] == 12
    pd.testing.assert_frame_equal(_frame(out), before)


def test_a_duplicated_row_file_resumes_from_the_command_line(tmp_path: Path) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(
        '[sweep]\nscenario = "pendulum"\npeak_velocity_mps = [-0.05, -0.1]\nduration_s = [0.5]\n'
        "duration_after_s = 2.0\n"
    )
    out = tmp_path / "out"
    cli = [sys.executable, "-m", "aquawalk.cli.main", "sweep", "--config", str(config), "--out", str(out)]
    first = subprocess.run([*cli, "--workers", "1"], capture_output=True, text=True, timeout=120)
    assert first.returncode == 0, first.stderr
    f = sorted((out / "rows").glob("*.parquet"))[0]
    n = pq.read_metadata(f).num_rows
    shutil.copy(f, out / "rows" / "copy.parquet")
    again = subprocess.run([*cli, "--workers", "1", "--resume"], capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert "Traceback" not in again.stderr
    (line,) = [ln for ln in again.stderr.splitlines() if "dropped" in ln]
    assert f"copy.parquet: {n} duplicate row(s) dropped" in line
    assert json.loads((out / "summary.json").read_text())["rows_dropped"] == {"duplicate": n, "foreign": 0}


def _flip(path: Path, bit: int) -> None:
    data = bytearray(path.read_bytes())
    data[bit // 8] ^= 1 << (bit % 8)
    path.write_bytes(bytes(data))


def _first_silent_change(path: Path) -> int:
    """The first bit of ``path`` whose flip a plain Parquet read (no checks) returns as changed rows."""
    data = path.read_bytes()
    original = pq.read_table(pa.BufferReader(data)).to_pandas()
    for bit in range(0, 8 * len(data), 8):
        trial = bytearray(data)
        trial[bit // 8] ^= 1
        try:
            plain = pq.read_table(pa.BufferReader(bytes(trial))).to_pandas()
        except Exception:  # a flip the reader refuses anyway
            continue
        if plain.shape == original.shape and not plain.equals(original):
            return bit
    raise AssertionError("no flip changes a value silently")


def test_a_changed_value_is_detected_and_its_cases_run_again(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _run(out)
    before = _frame(out)
    f = sorted((out / "rows").glob("*.parquet"))[0]
    n = pq.read_metadata(f).num_rows
    _flip(f, _first_silent_change(f))
    again = _run(out, resume=True)
    assert again.summary["row_files_unreadable"] == 1 and again.cases_run == n
    assert (out / "rows-unreadable" / f.name).exists()
    after = _frame(out)  # the cases ran again, to the same values
    pd.testing.assert_frame_equal(after.drop(columns="wall_time_s"), before.drop(columns="wall_time_s"))


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    """A finished sweep's folder and its rows, to copy for each flip."""
    out = tmp_path_factory.mktemp("pristine") / "out"
    _run(out)
    return out, _frame(out)


@settings(
    derandomize=True,
    deadline=None,
    database=None,
    max_examples=150,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(where=st.floats(0.0, 1.0, exclude_max=True))
def test_a_single_bit_flip_is_never_read_back_as_changed_rows(
    pristine: tuple[Path, pd.DataFrame], tmp_path_factory: pytest.TempPathFactory, where: float
) -> None:
    src, rows = pristine
    out = tmp_path_factory.mktemp("flip") / "out"
    shutil.copytree(src, out)
    files = sorted((out / "rows").glob("*.parquet"))
    bit = int(where * 8 * sum(f.stat().st_size for f in files))  # a bit of any of the files
    for f in files:
        if bit < 8 * f.stat().st_size:
            break
        bit -= 8 * f.stat().st_size
    _flip(f, bit)
    store = RowStore(out)
    store.load(set(_ids()))
    got = store.rows()
    if store.unreadable:  # detected: the file is aside, its cases are no longer finished
        assert store.unreadable == 1 and not f.exists()
        assert set(got["case_id"]) < set(rows["case_id"])
        kept = rows[rows["case_id"].isin(got["case_id"])].reset_index(drop=True)
        pd.testing.assert_frame_equal(got, kept)
    else:  # the flip changed nothing the rows hold (metadata, statistics)
        pd.testing.assert_frame_equal(got, rows)
