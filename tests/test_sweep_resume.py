"""Kill a real sweep process with a real signal, resume it, and find every case exactly once.

The cases run in chunks (30 here: 240 cases on two workers, a fraction of a second of work each)
and each chunk's rows are one file: the signal comes once two batches are stored, while the
workers are in the middle of others, with six chunks still to run. A clean stop (SIGTERM) finishes
the running chunks only: the pool is handed one chunk a worker at a time, none queued ahead.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from aquawalk.sweep import RowStore, build_cases, load_sweep_config

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

# 240 cases of about 30 ms each (the compiled pendulum, 600 s simulated): a few seconds on two workers.
SWEEP = """\
[sweep]
scenario = "pendulum"
peak_velocity_mps = [-0.05, -0.1, -0.15, -0.2, -0.3]
duration_s = [0.5, 1.0, 2.0]
damping_scale = [1.0, 0.5]
reaction = [true, false]
seeds = 4
duration_after_s = 600.0
"""


def _cli(*args: str) -> list[str]:
    return [
        sys.executable,
        "-c",
        "import sys; from aquawalk.cli.main import main; sys.exit(main())",
        "sweep",
        *args,
    ]


def _descendants(pid: int) -> list[int]:
    """Process ids of every descendant of ``pid`` (from /proc)."""
    out: list[int] = []
    stack = [pid]
    while stack:
        p = stack.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = [int(k) for k in (task / "children").read_text().split()]
            except OSError:
                continue
            out.extend(kids)
            stack.extend(kids)
    return out


def _wait_gone(pids: list[int], timeout_s: float = 10.0) -> list[int]:
    """Wait for the given processes to exit; kill by id those that do not and return them."""
    deadline = time.monotonic() + timeout_s
    alive = list(pids)
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if Path(f"/proc/{p}").exists() and "zombie" not in _state(p)]
        time.sleep(0.1)
    for p in alive:
        try:
            os.kill(p, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return alive


def _n_rows(out: Path) -> int:
    """Rows stored in the row files of ``out``."""
    return sum(pq.read_metadata(f).num_rows for f in (out / "rows").glob("*.parquet"))


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/status").read_text().split("State:")[1].splitlines()[0].lower()
    except (OSError, IndexError):
        return "zombie"


def _start_and_signal(config: Path, out: Path, sig: signal.Signals) -> tuple[int, int, str, list[int], int]:
    """Start the CLI, signal it once rows exist; return its exit code, the row count, its stderr,
    the worker processes that outlived it and the chunks stored when it was signalled."""
    log = out.parent / f"stderr-{sig.name}.txt"
    with log.open("w") as err_file:
        proc = subprocess.Popen(_cli("--config", str(config), "--out", str(out), "--workers", "2"),
                                stdout=subprocess.DEVNULL, stderr=err_file)  # fmt: skip
    rows = out / "rows"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if rows.exists() and len(list(rows.glob("*.parquet"))) >= 2:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be signalled"
    workers = _descendants(proc.pid)
    assert workers, "no worker process found"
    stored = len(list(rows.glob("*.parquet")))
    proc.send_signal(sig)
    code = proc.wait(timeout=60)
    outlived = _wait_gone(workers)
    return code, _n_rows(out), log.read_text(), outlived, stored


def _assert_every_case_once(config: Path, out: Path) -> None:
    cases = build_cases(load_sweep_config(config))
    rows = RowStore(out).read_rows()
    assert len(rows) == len(cases)
    assert sorted(rows["case_id"]) == sorted(c.case_id for c in cases)
    assert rows["case_id"].is_unique
    assert not list((out / "rows").glob(".*"))  # no temporary file left
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases_done"] == summary["cases_total"] == len(cases) and summary["cases_pending"] == 0


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_killed_sweep_resumes_with_every_case_once(tmp_path: Path, sig: signal.Signals) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(SWEEP)
    out = tmp_path / "out"
    total = len(build_cases(load_sweep_config(config)))

    code, n_rows, err, outlived, stored = _start_and_signal(config, out, sig)
    assert 2 <= n_rows < total
    assert outlived == [], "worker processes outlived the sweep"
    if sig == signal.SIGKILL:
        assert code == -signal.SIGKILL
    else:  # a clean stop: exit 128 + 15, the finished rows and a partial summary kept
        assert code == 128 + signal.SIGTERM, err
        assert "stopping after the running cases" in err
        # only the chunks running then finish (one a worker; none queued ahead of the workers):
        # the two running, and one that may have finished as the row files were counted, its
        # rows not yet written (it then freed its worker for one of the two)
        chunk = max(pq.read_metadata(f).num_rows for f in (out / "rows").glob("*.parquet"))
        assert n_rows <= (stored + 3) * chunk
        partial = json.loads((out / "summary.json").read_text())
        assert partial["cases_done"] == n_rows and partial["cases_pending"] == total - n_rows

    # Without --resume the folder is refused, and nothing is touched.
    again = subprocess.run(_cli("--config", str(config), "--out", str(out), "--workers", "2"),
                           capture_output=True, text=True)  # fmt: skip
    assert again.returncode == 2 and "is not empty: pass --resume" in again.stderr
    assert _n_rows(out) == n_rows

    resumed = subprocess.run(_cli("--config", str(config), "--out", str(out), "--workers", "2", "--resume"),
                             capture_output=True, text=True, timeout=120)  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    assert f"({total - n_rows} now, {n_rows} before)" in resumed.stdout
    _assert_every_case_once(config, out)


def test_resume_with_a_different_sweep_is_refused(tmp_path: Path) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text('[sweep]\nscenario = "pendulum"\npeak_velocity_mps = [-0.1]\nduration_s = [0.5]\n')
    out = tmp_path / "out"
    first = subprocess.run(_cli("--config", str(config), "--out", str(out), "--workers", "1"),
                           capture_output=True, text=True)  # fmt: skip
    assert first.returncode == 0, first.stderr
    config.write_text('[sweep]\nscenario = "pendulum"\npeak_velocity_mps = [-0.2]\nduration_s = [0.5]\n')
    second = subprocess.run(_cli("--config", str(config), "--out", str(out), "--resume"),
                            capture_output=True, text=True)  # fmt: skip
    assert second.returncode == 2 and "describes a different sweep" in second.stderr
