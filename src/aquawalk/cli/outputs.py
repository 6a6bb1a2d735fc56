"""Writing a command's outputs so that an interruption keeps what was computed.

``summary.json`` is written first (with ``"interrupted"`` when the computation was stopped), then
the log, then the figures; a signal while the figures are drawn stops them, and the summary is
written once more, saying so and listing what was written. An error afterwards (a video that
cannot be rendered) leaves the summary in place.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..files import write_json
from . import signals


def write_summary(path: Path, summary: dict[str, Any]) -> None:
    """Write ``summary`` to ``path``; a signal meanwhile waits until the file is complete."""
    with signals.deferred():
        write_json(path, summary)


@contextlib.contextmanager
def keep_summary(path: Path, summary: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """Write ``summary`` now, run the block (which writes the other outputs and may add to
    ``summary``), and write it again at the end, whatever happens in the block."""
    write_summary(path, summary)
    try:
        yield summary
    except KeyboardInterrupt:
        signals.hold()
        summary["interrupted"] = True
        raise
    except Exception as err:
        summary["error"] = str(err)
        raise
    finally:
        write_summary(path, summary)


@contextlib.contextmanager
def interrupted_before_run(path: Path) -> Iterator[None]:
    """Around the set-up and the run: a signal before the first simulated period (the closed
    loop keeps the log of one that comes later) leaves a summary that says so."""
    try:
        yield
    except KeyboardInterrupt:
        signals.hold()
        write_summary(path, {"interrupted": True, "duration_s": 0.0})
        raise


@contextlib.contextmanager
def run_folder(path: str | Path, *, overwrite: bool) -> Iterator[Path]:
    """The run's output folder (``--out``, :func:`~aquawalk.cli.common.ensure_out_dir`), made with
    a signal held until it is ready, and :func:`interrupted_before_run` around the block: a
    signal from the moment the folder is this run's leaves a summary in it; one before (the
    folder not yet checked, perhaps another run's) writes nothing there."""
    from .common import ensure_out_dir

    try:
        with signals.deferred():  # a signal while the folder is made waits until it is ready
            ready = ensure_out_dir(path, overwrite=overwrite)
    except KeyboardInterrupt:
        signals.hold()  # not this run's folder yet: nothing written there
        raise
    with interrupted_before_run(ready / "summary.json"):
        yield ready


@contextlib.contextmanager
def keep_summary_on_signal(path: Path, summary: dict[str, Any]) -> Iterator[None]:
    """A signal inside the block writes ``summary`` with ``"interrupted": true`` before it goes on."""
    try:
        yield
    except KeyboardInterrupt:
        signals.hold()
        summary["interrupted"] = True
        write_summary(path, summary)
        raise
