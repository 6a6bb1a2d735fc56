"""A sweep heals its own unreadable rows, holds its folder's lock, and refuses bad folders and bounds."""

from __future__ import annotations

import dataclasses
import json
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from aquawalk.params import Params
from aquawalk.sweep import (
    Case,
    LocalPoolEngine,
    RowStore,
    build_cases,
    config_from_mapping,
    engines,
    execute_case,
    load_sweep_config,
    run_pendulum_case,
    run_sweep,
)
from aquawalk.sweep.engines import MAX_WORKERS
from aquawalk.sweep.runner import execute_chunk, make_chunks
from aquawalk.sweep.scenarios import run_recover

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

SWEEP = """\
[sweep]
scenario = "pendulum"
peak_velocity_mps = [-0.05, -0.1, -0.2]
duration_s = [0.5, 1.0]
reaction = [true, false]
duration_after_s = 2.0
"""


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-c", "import sys; from aquawalk.cli.main import main; sys.exit(main())", *args]


def _sweep(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(_cli("sweep", *args), capture_output=True, text=True, timeout=120)


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


def _assert_every_case_once(config: Path, out: Path) -> None:
    ids = sorted(c.case_id for c in build_cases(load_sweep_config(config)))
    rows = RowStore(out).read_rows()
    assert sorted(rows["case_id"]) == ids and rows["case_id"].is_unique


def test_unreadable_row_files_are_moved_aside_and_their_cases_run_again(tmp_path: Path) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(SWEEP)
    out = tmp_path / "out"
    first = run_sweep(load_sweep_config(config), out, LocalPoolEngine(1), chunk=2)
    assert first.cases_run == 12 and first.chunk_size == 2
    files = sorted((out / "rows").glob("*.parquet"))
    assert len(files) == 6  # batches of two rows
    lost = {f.name: set(pq.read_table(f).column("case_id").to_pylist()) for f in files[:3]}
    files[0].write_bytes(files[0].read_bytes()[:40])  # truncated
    files[1].write_bytes(b"")  # empty
    pq.write_table(pa.table({"t": [0.0, 1.0]}), files[2])  # a Parquet file of another table

    resumed = _sweep("--config", str(config), "--out", str(out), "--workers", "1", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert "(6 now, 6 before)" in resumed.stdout
    notices = [ln for ln in resumed.stderr.splitlines() if "unreadable row file" in ln]
    assert len(notices) == 3
    for f in files[:3]:
        moved = out / "rows-unreadable" / f.name
        assert moved.exists()
        assert any(str(f) in ln and f"moved to {moved}" in ln for ln in notices)
    _assert_every_case_once(config, out)
    now = RowStore(out).read_rows()
    assert set().union(*lost.values()) <= set(now["case_id"])
    assert json.loads((out / "summary.json").read_text())["cases_done"] == 12


_HOLD = """
import sys, time
from aquawalk.sweep.lock import SweepLock

lock = SweepLock(sys.argv[1]); lock.acquire(); print("held", flush=True); time.sleep(60)
"""


def test_a_second_sweep_on_a_locked_folder_is_refused_and_a_stale_lock_taken_over(tmp_path: Path) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(SWEEP)
    out = tmp_path / "out"
    first = _sweep("--config", str(config), "--out", str(out), "--workers", "1")
    assert first.returncode == 0, first.stderr
    mtime = (out / "summary.json").stat().st_mtime_ns
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        busy = _sweep("--config", str(config), "--out", str(out), "--workers", "1", "--resume")
        assert busy.returncode == 2
        line = _one_line(busy.stderr)
        assert "another sweep is running on this folder" in line and f"pid {holder.pid} on host" in line
        assert (out / "summary.json").stat().st_mtime_ns == mtime  # nothing was touched
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=10)
    # the holder died with the lock file naming it: the next resume takes the lock over and says so
    assert json.loads((out / "sweep.lock").read_text())["pid"] == holder.pid
    again = _sweep("--config", str(config), "--out", str(out), "--workers", "1", "--resume")
    assert again.returncode == 0, again.stderr
    assert (
        f"took over the stale lock {out / 'sweep.lock'} of pid {holder.pid} (no longer running)"
        in again.stderr
    )
    assert (out / "sweep.lock").read_text() == ""  # released cleanly
    _assert_every_case_once(config, out)


def test_a_folder_that_is_not_a_sweep_is_refused_and_left_alone(tmp_path: Path) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(SWEEP)
    walk = tmp_path / "walk"
    walk.mkdir()
    (walk / "summary.json").write_text('{"fell": false}\n')
    (walk / "log.csv").write_text("t,x\n0,0\n")
    before = sorted(p.name for p in walk.iterdir())
    for extra in ((), ("--resume",)):
        res = _sweep("--config", str(config), "--out", str(walk), "--workers", "1", *extra)
        assert res.returncode == 2
        assert "is not a sweep folder" in _one_line(res.stderr) and "log.csv" in res.stderr
    assert sorted(p.name for p in walk.iterdir()) == before
    assert (walk / "summary.json").read_text() == '{"fell": false}\n'


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (("--workers", "1000"), f"--workers = 1000: must be an integer in [1, {MAX_WORKERS}]"),
        (("--workers", "0"), "--workers = 0: must be an integer in [1, "),
        (("--scheduler", ""), "--scheduler = '': must be a Dask scheduler address"),
        (("--scheduler", "  "), "--scheduler = '  ': must be a Dask scheduler address"),
    ],
)
def test_workers_and_scheduler_out_of_range_are_refused(
    tmp_path: Path, args: tuple[str, ...], name: str
) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(SWEEP)
    res = _sweep("--config", str(config), "--out", str(tmp_path / "out"), *args)
    assert res.returncode == 2 and name in _one_line(res.stderr)
    assert not (tmp_path / "out").exists()


def test_the_default_pool_on_a_machine_of_many_cores_is_the_largest_allowed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Without --workers the pool takes every core, at most MAX_WORKERS: more cores than that are
    no error of the user's."""
    monkeypatch.setattr(engines, "default_workers", lambda: 4 * MAX_WORKERS)
    assert LocalPoolEngine().workers == MAX_WORKERS


def test_the_pool_never_starts_more_processes_than_chunks(tmp_path: Path) -> None:
    cfg = config_from_mapping({"sweep": {"scenario": "pendulum", "peak_velocity_mps": [-0.1, -0.2],
                                         "duration_s": [0.5], "duration_after_s": 1.0}})  # fmt: skip
    engine = LocalPoolEngine(8)
    chunks = make_chunks(build_cases(cfg), 1)
    done: list[object] = []
    engine.start(partial(execute_chunk, run_pendulum_case, cfg.params), chunks, lambda *i: done.append(i))
    try:
        pool = engine._pool
        assert pool is not None and pool._max_workers == 2
        deadline = time.monotonic() + 60
        while len(done) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(done) == 2
    finally:
        engine.close()


def test_a_parameter_file_that_must_fail_every_case_is_refused_before_the_sweep(tmp_path: Path) -> None:
    params = tmp_path / "robot.toml"
    params.write_text("[robot]\nheight = 0.6\n")  # under the centre of mass (0.7 m)
    config = tmp_path / "sweep.toml"
    config.write_text('[sweep]\nscenario = "recover"\nparams = "robot.toml"\npeak_velocity_mps = [-0.1]\n')
    start = time.monotonic()
    res = _sweep("--config", str(config), "--out", str(tmp_path / "out"), "--workers", "1")
    assert res.returncode == 2 and "robot.height = 0.6" in _one_line(res.stderr)
    assert not (tmp_path / "out").exists()
    assert time.monotonic() - start < 60  # no case ran (each would take seconds)


def test_a_believed_model_without_added_mass_or_damping_runs() -> None:
    params = Params()
    case = Case("recover", -0.1, 0.5, 0.0, 0.0, 1.0, True, 0, 0.5, "test")
    cfg = dataclasses.replace(
        config_from_mapping({"sweep": {"scenario": "recover"}}), added_mass_scale=(0.0,), damping_scale=(0.0,)
    )
    from aquawalk.experiments.recover import check_recover_sweep
    from aquawalk.sweep.pendulum import check_pendulum_sweep

    check_recover_sweep(cfg)
    check_pendulum_sweep(cfg)
    for scenario, fn in (("recover", run_recover), ("pendulum", run_pendulum_case)):
        row = execute_case(fn, params, dataclasses.replace(case, scenario=scenario))
        assert row["error"] is None, row["error"]
        assert row["fell"] is False and row["max_uzmp_error_m"] > 0


def test_a_chunk_runs_its_cases_in_order_as_one_by_one() -> None:
    cfg = config_from_mapping({"sweep": {"scenario": "pendulum", "peak_velocity_mps": [-0.1, -0.3],
                                         "duration_s": [0.5], "reaction": [True, False], "seeds": 2,
                                         "duration_after_s": 1.0}})  # fmt: skip
    cases = build_cases(cfg)
    rows = execute_chunk(run_pendulum_case, cfg.params, tuple(cases))
    single = [execute_case(run_pendulum_case, cfg.params, c) for c in cases]
    assert [r["case_id"] for r in rows] == [c.case_id for c in cases]
    drop = ("wall_time_s",)
    assert [{k: v for k, v in r.items() if k not in drop} for r in rows] == [
        {k: v for k, v in r.items() if k not in drop} for r in single
    ]
