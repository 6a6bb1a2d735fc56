"""Every writer of a run log fails in one line when the disk is full: exit 2, the file named, no
traceback and no flood of library errors, no partial file left; the summary says why.

A full disk is a 1 MiB tmpfs where the tests may mount one (root); a file-size limit
(``RLIMIT_FSIZE``: writes past it fail with EFBIG, as writes on a full disk fail with ENOSPC)
stands in for it everywhere else.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from aquawalk.files import OUTPUTS_MANIFEST, run_outputs

AQUAWALK = [sys.executable, "-m", "aquawalk.cli.main"]
LIMIT_BYTES = 1 << 20


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A folder on a 1 MiB filesystem (skipped where this process may not mount one)."""
    folder = tmp_path / "small"
    folder.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root (the file-size limit test covers this case)")
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={LIMIT_BYTES}", "tmpfs", str(folder)], capture_output=True
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def _walk(out: Path, fmt: str, limit: int | None = None) -> subprocess.CompletedProcess[str]:
    def limited() -> None:
        if limit is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return subprocess.run(
        [*AQUAWALK, "walk", "--duration", "20", "--log-format", fmt, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=limited,
    )


def _assert_one_line_and_no_partial_file(r: subprocess.CompletedProcess[str], out: Path, fmt: str) -> None:
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2, r.stderr[-2000:]
    assert len(lines) == 1, r.stderr[-2000:]
    assert lines[0].startswith(f"aquawalk walk: error: {out / f'log.{fmt}'}: "), lines[0]
    assert "Traceback" not in r.stderr and "McapError" not in r.stderr
    # no log, no temporary (beside the list of the run's outputs, where the full disk let it be written)
    assert sorted(p.name for p in out.iterdir() if p.name != OUTPUTS_MANIFEST) == ["summary.json"]
    assert [q.name for q in run_outputs(out)] == ["summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert f"log.{fmt}" in summary["error"] and summary["fell"] is False


@pytest.mark.parametrize("fmt", ["csv", "parquet", "mcap"])
def test_a_full_disk_is_one_line_for_every_log_format(small_disk: Path, fmt: str) -> None:
    out = small_disk / "out"
    r = _walk(out, fmt)
    assert "No space left on device" in r.stderr
    _assert_one_line_and_no_partial_file(r, out, fmt)


def test_the_mcap_writer_stops_at_the_first_failed_write(tmp_path: Path) -> None:
    warm = _walk(tmp_path / "warm", "csv")  # anything the first run caches is written without a limit
    assert warm.returncode == 0, warm.stderr
    out = tmp_path / "out"
    r = _walk(out, "mcap", limit=LIMIT_BYTES)
    assert "File too large" in r.stderr
    _assert_one_line_and_no_partial_file(r, out, "mcap")
