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
import contextlib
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


def _init_worker(main_pid: int, pids: Any) -> None:
    """Worker start-up: say its process id (``pids``, a queue: the pool stops its workers by
    them), ignore Ctrl-C (the main process decides) and die with the main process.

    A worker whose main process was killed outright (``kill -9``) would otherwise wait for work
    forever (and keep the forkserver alive): a daemon thread exits the process when it is gone.
    """
    pids.put(os.getpid())
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while _alive(main_pid):
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="aquawalk-parent-watch", daemon=True).start()


def _start_method() -> str:
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


class LocalPoolEngine(Engine):
    """A local pool of ``workers`` processes (default: all cores, at most :data:`MAX_WORKERS`).

    At most ``workers`` chunks are handed to the pool at a time, the next one when one ends: a
    pool queues the work it is given ahead of its workers, and a queued chunk can no longer be
    cancelled, so that a stop would otherwise run several chunks more than the running ones."""

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        n = min(default_workers(), MAX_WORKERS) if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_WORKERS:
            raise ParameterError("--workers", workers, f"must be an integer in [1, {MAX_WORKERS}]")
        self._workers = n
        self._pool: cf.ProcessPoolExecutor | None = None
        self._futures: list[cf.Future[Rows]] = []
        self._lock = threading.Lock()
        self._waiting: list[Chunk] = []
        self._stopping = False
        self._pids: Any = None
        self._fn: ChunkFn | None = None
        self._on_done: DoneCallback | None = None

    @property
    def workers(self) -> int:
        return self._workers

    def start(self, fn: ChunkFn, chunks: Sequence[Chunk], on_done: DoneCallback) -> None:
        if not chunks:
            return
        ctx = multiprocessing.get_context(_start_method())
        self._pids = ctx.SimpleQueue()
        n = min(self._workers, len(chunks))
        self._pool = cf.ProcessPoolExecutor(
            max_workers=n, mp_context=ctx, initializer=_init_worker, initargs=(os.getpid(), self._pids)
        )
        self._fn, self._on_done = fn, on_done
        with self._lock:
            self._waiting = list(reversed(chunks))  # the next chunk at the end
            for _ in range(n):
                self._submit_next()

    def _submit_next(self) -> None:
        """Hand the next waiting chunk to the pool (the lock held)."""
        if not self._waiting or self._pool is None or self._fn is None:
            return
        chunk = self._waiting.pop()
        fut = self._pool.submit(self._fn, chunk)
        self._futures.append(fut)
        fut.add_done_callback(partial(self._ended, chunk))

    def _ended(self, chunk: Chunk, fut: cf.Future[Rows]) -> None:
        with self._lock:
            if not self._stopping:
                self._submit_next()
        assert self._on_done is not None
        _report_local(chunk, self._on_done, fut)

    def cancel(self) -> None:
        with self._lock:
            self._stopping = True
            never, self._waiting = self._waiting, []
            for fut in self._futures:
                fut.cancel()
        for chunk in reversed(never):  # the chunks never handed to the pool: reported cancelled
            assert self._on_done is not None
            self._on_done(chunk, None, cf.CancelledError())

    def _worker_pids(self) -> list[int]:
        pids: list[int] = []
        while self._pids is not None and not self._pids.empty():
            pids.append(int(self._pids.get()))
        return pids

    def abort(self) -> None:
        if self._pool is None:
            return
        with self._lock:
            self._stopping = True
            self._waiting = []
        self._pool.shutdown(wait=False, cancel_futures=True)
        pids = self._worker_pids()
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)
        deadline = time.monotonic() + 5.0
        while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
            time.sleep(0.02)
        self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            with self._lock:
                self._stopping = True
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
