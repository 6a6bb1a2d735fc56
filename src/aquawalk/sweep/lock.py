"""One sweep at a time per output folder: ``DIR/sweep.lock``, an OS file lock holding pid and host.

The lock is :class:`filelock.FileLock` (``flock(2)`` on Linux): the kernel releases it when the
holding process ends, however it ends (``kill -9`` included), so a lock is never left held by a
dead process. While held, the file names its holder (``{"pid": ..., "host": ...}``), which is what
a second sweep or resume on the same folder reports when it is refused; a clean release empties
it. A file that still names a holder when the lock is free was left by a holder that died (a
stale lock): it is taken over and said so.
"""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path
from types import TracebackType
from typing import Any

import filelock

from ..errors import AquawalkError

LOCK_NAME = "sweep.lock"


class SweepBusyError(AquawalkError):
    """Another process holds the sweep folder's lock."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read_holder(path: Path) -> dict[str, Any] | None:
    try:
        text = path.read_text(encoding="utf-8")
        holder = json.loads(text) if text.strip() else None
    except (OSError, ValueError):
        return None
    return holder if isinstance(holder, dict) else None


class SweepLock:
    """The lock of the sweep folder ``out_dir`` (a context manager; not re-entrant)."""

    def __init__(self, out_dir: str | Path) -> None:
        self.path = Path(out_dir) / LOCK_NAME
        self._lock = filelock.FileLock(str(self.path), timeout=0)
        #: what :meth:`acquire` found: a stale lock it took over (one line), else None
        self.notice: str | None = None

    def acquire(self) -> str | None:
        """Take the lock or raise :class:`SweepBusyError` naming its holder; return a notice
        (one line) when a stale lock was taken over."""
        try:
            self._lock.acquire()
        except filelock.Timeout:
            holder = _read_holder(self.path) or {}
            who = (
                f"pid {holder.get('pid')} on host {holder.get('host')}"
                if holder
                else "another process (its pid is not written yet)"
            )
            raise SweepBusyError(
                f"{self.path.parent}: another sweep is running on this folder ({who}; lock {self.path}): "
                "wait for it to end, or stop it"
            ) from None
        previous = _read_holder(self.path)
        self.notice = None
        if previous is not None:
            pid, host = previous.get("pid"), previous.get("host")
            here = host == socket.gethostname()
            if isinstance(pid, int) and here and not _alive(pid):
                self.notice = f"took over the stale lock {self.path} of pid {pid} (no longer running)"
            else:
                self.notice = f"took over the stale lock {self.path} of pid {pid} on host {host} (released)"
        holder = {"pid": os.getpid(), "host": socket.gethostname()}
        with open(self.path, "r+", encoding="utf-8") as fh:
            fh.truncate()
            fh.write(json.dumps(holder) + "\n")
        return self.notice

    def release(self) -> None:
        """Empty the file (a clean end) and release the lock."""
        if not self._lock.is_locked:
            return
        try:
            with open(self.path, "r+", encoding="utf-8") as fh:
                fh.truncate()
        except OSError:
            pass
        self._lock.release()

    def __enter__(self) -> SweepLock:
        self.acquire()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.release()
