"""Engines that run the cases of a sweep: a local process pool or a Dask distributed cluster.

Both run the same picklable function ``fn(chunk) -> rows`` on every chunk (a tuple of cases a
worker runs in one go, see :func:`aquawalk.sweep.runner.make_chunks`) and report each chunk when it
ends through ``on_done(chunk, rows, exception)`` (called from a background thread): ``rows`` on
success, or the exception of the *infrastructure* (a cancelled chunk, a worker that died) — a
scenario's own exceptions never get here, they are error rows made inside ``fn``.

* :class:`LocalPoolEngine`: :class:`concurrent.futures.ProcessPoolExecutor` with ``workers``
  processes (1 to :data:`MAX_WORKERS`; never more than there are chunks to run) started by
  ``forkserver`` (``spawn`` where that is missing), which ignore SIGINT so that Ctrl-C reaches
  only the main process, which decides how to stop, and exit by themselves when the main process
  is killed.
* :class:`DaskEngine`: ``distributed.Client(address)`` on an existing scheduler; each chunk is a
  task keyed by the ``case_id`` of its first case. The workers must be able to import aquawalk.
"""

from __future__ import annotations

import abc
import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

from ..errors import AquawalkError, ParameterError
from .cases import Case

Chunk = tuple[Case, ...]
Rows = list[dict[str, Any]]
ChunkFn = Callable[[Chunk], Rows]
DoneCallback = Callable[[Chunk, Rows | None, BaseException | None], None]

#: most local worker processes a sweep may ask for (``--workers``)
MAX_WORKERS = 64


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


class Engine(abc.ABC):
    """Runs cases somewhere and reports each one when it ends."""

    name: str = ""

    @abc.abstractmethod
    def start(self, fn: ChunkFn, chunks: Sequence[Chunk], on_done: DoneCallback) -> None:
        """Submit every chunk; ``on_done`` is called once per chunk."""

    @abc.abstractmethod
    def cancel(self) -> None:
        """Cancel the chunks that have not started (running ones may still finish)."""

    @abc.abstractmethod
    def abort(self) -> None:
        """Stop at once, abandoning running cases."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the engine (waits for nothing that was cancelled)."""

    @property
    @abc.abstractmethod
    def workers(self) -> int:
        """Number of workers the cases run on."""


def _alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (a zombie, dead but not yet reaped, counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _init_worker(main_pid: int) -> None:
    """Worker start-up: ignore Ctrl-C (the main process decides) and die with the main process.

    A worker whose main process was killed outright (``kill -9``) would otherwise wait for work
    forever (and keep the forkserver alive): a daemon thread exits the process when it is gone.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while _alive(main_pid):
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="aquawalk-parent-watch", daemon=True).start()


def _start_method() -> str:
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


class LocalPoolEngine(Engine):
    """A local pool of ``workers`` processes (default: all cores, at most :data:`MAX_WORKERS`)."""

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        n = min(default_workers(), MAX_WORKERS) if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_WORKERS:
            raise ParameterError("--workers", workers, f"must be an integer in [1, {MAX_WORKERS}]")
        self._workers = n
        self._pool: cf.ProcessPoolExecutor | None = None
        self._futures: list[cf.Future[Rows]] = []

    @property
    def workers(self) -> int:
        return self._workers

    def start(self, fn: ChunkFn, chunks: Sequence[Chunk], on_done: DoneCallback) -> None:
        if not chunks:
            return
        ctx = multiprocessing.get_context(_start_method())
        self._pool = cf.ProcessPoolExecutor(
            max_workers=min(self._workers, len(chunks)),
            mp_context=ctx,
            initializer=_init_worker,
            initargs=(os.getpid(),),
        )
        for chunk in chunks:
            fut = self._pool.submit(fn, chunk)
            fut.add_done_callback(partial(_report_local, chunk, on_done))
            self._futures.append(fut)

    def cancel(self) -> None:
        for fut in self._futures:
            fut.cancel()

    def abort(self) -> None:
        if self._pool is None:
            return
        processes = dict(getattr(self._pool, "_processes", None) or {})
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes.values():
            if proc.is_alive():
                proc.terminate()
        for proc in processes.values():
            proc.join(timeout=5)
        self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _report_local(chunk: Chunk, on_done: DoneCallback, fut: cf.Future[Rows]) -> None:
    if fut.cancelled():
        on_done(chunk, None, cf.CancelledError())
        return
    exc = fut.exception()
    on_done(chunk, None if exc is not None else fut.result(), exc)


class DaskEngine(Engine):
    """The cases as tasks on an existing Dask distributed scheduler at ``address``."""

    name = "dask"

    def __init__(self, address: str, timeout_s: float = 10.0) -> None:
        try:
            from distributed import Client  # type: ignore[import-untyped,unused-ignore]
        except ImportError as err:  # pragma: no cover - the dask extra is installed everywhere we test
            raise AquawalkError("--scheduler needs dask[distributed] (pip install 'aquawalk[dask]')") from err
        try:
            self._client: Any = Client(address, timeout=f"{timeout_s}s")  # type: ignore[no-untyped-call]
        except (OSError, TimeoutError, ValueError) as err:
            raise AquawalkError(f"cannot connect to the Dask scheduler at {address!r}: {err}") from err
        self.address = address
        self._futures: list[Any] = []

    @property
    def workers(self) -> int:
        return len(self._client.scheduler_info().get("workers", {}))

    def start(self, fn: ChunkFn, chunks: Sequence[Chunk], on_done: DoneCallback) -> None:
        if not chunks:
            return
        keys = [f"aquawalk-chunk-{c[0].case_id}-{len(c)}" for c in chunks]
        self._futures = list(self._client.map(fn, chunks, key=keys, pure=False))
        for chunk, fut in zip(chunks, self._futures, strict=True):
            fut.add_done_callback(partial(_report_dask, chunk, on_done))

    def cancel(self) -> None:
        pending = [f for f in self._futures if not f.done()]
        if pending:
            self._client.cancel(pending)

    def abort(self) -> None:
        self.cancel()
        self.close()

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None


def _report_dask(chunk: Chunk, on_done: DoneCallback, fut: Any) -> None:
    status = fut.status
    if status == "finished":
        try:
            rows = fut.result()
        except Exception as err:  # the result could not be fetched (connection lost)
            on_done(chunk, None, err)
            return
        on_done(chunk, rows, None)
    elif status == "cancelled":
        on_done(chunk, None, cf.CancelledError())
    else:
        try:
            exc = fut.exception()
        except Exception as err:  # pragma: no cover - defensive
            exc = err
        on_done(chunk, None, exc if exc is not None else RuntimeError(f"task ended with status {status}"))
