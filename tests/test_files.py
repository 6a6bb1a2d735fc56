"""aquawalk.files: the one atomic writer (unique temporaries, umask mode, errors naming the target)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

from aquawalk import files


@pytest.fixture
def umask_022() -> Iterator[None]:
    old = os.umask(0o022)
    try:
        yield
    finally:
        os.umask(old)


def _mode(p: Path) -> int:
    return p.stat().st_mode & 0o777


def test_every_writer_gives_the_umasks_mode(tmp_path: Path, umask_022: None) -> None:
    import pandas as pd
    from matplotlib.figure import Figure

    frame = pd.DataFrame({"t": [0.0, 1.0], "x": [1.5, 2.5]})
    fig = Figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    written = [
        files.write_text_atomic(tmp_path / "a.html", "<p>x</p>"),
        files.write_bytes_atomic(tmp_path / "a.bin", b"\x00\x01"),
        files.write_json(tmp_path / "a.json", {"x": float("nan")}),
        files.write_columns_csv(tmp_path / "a.csv", ["t"], [[0.0, 1.0]]),
        files.write_frame_csv(tmp_path / "b.csv", frame),
        files.write_frame_parquet(tmp_path / "b.parquet", frame),
        files.write_figure(fig, tmp_path / "f.png", dpi=50),
        files.write_figure(fig, tmp_path / "f.svg"),
        files.write_figure(fig, tmp_path / "f.pdf"),
    ]
    assert {p.name: _mode(p) for p in written} == {p.name: 0o644 for p in written}
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "f.svg").read_bytes().lstrip()[:5] == b"<?xml"
    assert (tmp_path / "f.pdf").read_bytes()[:4] == b"%PDF"
    assert (tmp_path / "a.json").read_text() == '{\n  "x": null\n}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)  # no temporaries
    os.umask(0o027)
    assert _mode(files.write_text_atomic(tmp_path / "c.txt", "x")) == 0o640


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = files.write_text_atomic(tmp_path / "summary.json", "old\n")

    def boom(fh: object) -> None:
        raise RuntimeError("writer failed")

    with pytest.raises(RuntimeError, match="writer failed"):
        files.write_with(target, boom)
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_errors_name_the_target_not_the_temporary(tmp_path: Path) -> None:
    target = tmp_path / "log.csv"
    target.mkdir()
    (target / "x").write_text("a folder in the way")
    with pytest.raises(OSError) as info:
        files.write_text_atomic(target, "t\n")
    assert info.value.filename == str(target)
    assert ".tmp-" not in str(info.value)
    assert [p.name for p in tmp_path.iterdir()] == ["log.csv"]


def test_temporaries_are_unique_per_write(tmp_path: Path) -> None:
    names = set()
    for _ in range(20):
        with files.atomic_path(tmp_path / "video.mp4") as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".mp4"
            names.add(tmp.name)
    assert len(names) == 20


def test_stale_temporary_of_a_killed_writer_is_removed_by_the_next_run(tmp_path: Path) -> None:
    code = textwrap.dedent(
        f"""
        import sys, time
        from aquawalk.files import atomic_path
        with atomic_path({str(tmp_path / "log.csv")!r}) as tmp:
            tmp.write_text("partial")
            print("writing", flush=True)
            time.sleep(60)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "writing"
    # another writer's live temporary is not touched ...
    assert len(files.remove_stale_temporaries(tmp_path)) == 0
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".log.csv.tmp-")
    # ... a dead one is removed by the next write into the folder (a fresh process)
    subprocess.run(
        [
            sys.executable,
            "-c",
            f"from aquawalk.files import write_json; write_json({str(tmp_path / 's.json')!r}, 1)",
        ],
        check=True,
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_foreign_files_that_look_temporary_are_kept(tmp_path: Path) -> None:
    other_host = tmp_path / ".log.csv.tmp-00000000-1-abcdef01.csv"  # another host's writer
    mine = tmp_path / ".notes.txt"
    other_host.write_text("x")
    mine.write_text("x")
    files.remove_stale_temporaries(tmp_path)
    assert other_host.exists() and mine.exists()
