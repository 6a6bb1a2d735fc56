"""Run a sweep: the cases not yet finished, in chunks on an engine, each chunk's rows stored as one
batch as soon as the chunk ends.

:func:`execute_case` is what runs on a worker: it calls the scenario, checks what it returned
against the contract of :mod:`aquawalk.sweep.scenarios` and turns any exception into an error
row (outcome columns null, ``error`` = the exception's type and message), so one bad case never
stops the sweep. A worker runs a chunk of cases at a time (:func:`execute_chunk`): chunks hold
about :data:`CHUNK_TARGET_S` of work by the scenario's own estimate, and at least four per worker
when there are enough cases (:func:`chunk_size`), so a ``kill -9`` loses at most the running
chunks. :func:`run_sweep` holds the folder's lock (:mod:`aquawalk.sweep.lock`), runs the
scenario's check of the sweep, reads the stored rows once, skips the cases already in the
folder (resume), writes each chunk's rows as one file as it arrives and stops cleanly when asked
(:class:`StopRequest`): the first request cancels the chunks not started and waits for the
running ones, a second one abandons those too. The summary is computed from the rows in memory.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
import queue
import time
from collections.abc import Callable, Mapping
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import DataError
from ..params import Params
from .cases import Case, build_cases
from .config import SweepConfig
from .engines import Chunk, Engine, Rows
from .lock import SweepLock
from .scenarios import OPTIONAL_OUTCOME_COLUMNS, OUTCOME_COLUMNS, ScenarioFn, scenario_info

if TYPE_CHECKING:
    from .store import Moved, RowStore

#: work (s, by the scenario's estimate) a worker gets in one chunk: what ``kill -9`` may lose
CHUNK_TARGET_S = 1.0
#: most cases in one chunk
MAX_CHUNK = 256

_FLOAT_OUTCOMES = ("step_back_m", "max_uzmp_error_m", "max_slip_m")


def check_outcome(result: Any) -> dict[str, Any]:
    """Validate a scenario's result against the contract; ``wall_time_s`` may be missing (None)."""
    if not isinstance(result, Mapping):
        raise DataError("scenario result", f"must be a dict of outcome columns, got {type(result).__name__}")
    keys = set(result)
    required = set(OUTCOME_COLUMNS) - {"wall_time_s"}
    known = set(OUTCOME_COLUMNS) | set(OPTIONAL_OUTCOME_COLUMNS)
    if not required <= keys or not keys <= known:
        unknown = sorted(keys - known)
        raise DataError(
            "scenario result", f"missing columns {sorted(required - keys)}, unknown columns {unknown}"
        )
    out: dict[str, Any] = {}
    fell = result["fell"]
    if not isinstance(fell, bool) and type(fell).__name__ != "bool_":
        raise DataError("scenario result", f"fell = {fell!r} must be a bool")
    out["fell"] = bool(fell)
    reason = result["fall_reason"]
    if reason is not None and not isinstance(reason, str):
        raise DataError("scenario result", f"fall_reason = {reason!r} must be a string or None")
    out["fall_reason"] = reason
    for name in ("recovered_at_s", "wall_time_s", *_FLOAT_OUTCOMES, *OPTIONAL_OUTCOME_COLUMNS):
        value = result.get(name)
        if value is None and name in ("recovered_at_s", "wall_time_s", *OPTIONAL_OUTCOME_COLUMNS):
            out[name] = None
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
            raise DataError("scenario result", f"{name} = {value!r} must be a finite number")
        out[name] = float(value)
    return out


def execute_case(scenario: ScenarioFn, params: Params, case: Case) -> dict[str, Any]:
    """Run one case and return its full row (inputs, outcome, ``error``); never raises for the case."""
    start = time.perf_counter()
    row: dict[str, Any] = {"case_id": case.case_id, **case.inputs()}
    try:
        outcome = check_outcome(scenario(case, params))
        if outcome["wall_time_s"] is None:
            outcome["wall_time_s"] = time.perf_counter() - start
        row.update(outcome)
        row["error"] = None
    except Exception as err:
        row.update(dict.fromkeys(OUTCOME_COLUMNS + OPTIONAL_OUTCOME_COLUMNS))
        row["wall_time_s"] = time.perf_counter() - start
        row["error"] = f"{type(err).__name__}: {err}"
    return row


def execute_chunk(scenario: ScenarioFn, params: Params, chunk: Chunk) -> Rows:
    """Run the cases of ``chunk`` one after the other; their rows in the same order."""
    return [execute_case(scenario, params, case) for case in chunk]


def chunk_size(n_cases: int, workers: int, seconds_per_case: float) -> int:
    """Cases per chunk: about :data:`CHUNK_TARGET_S` of work, at least 4 chunks per worker when
    there are cases enough, at most :data:`MAX_CHUNK`."""
    by_time = max(1, int(CHUNK_TARGET_S / max(seconds_per_case, 1e-9)))
    by_balance = max(1, math.ceil(n_cases / (4 * max(workers, 1))))
    return min(by_time, by_balance, MAX_CHUNK)


def make_chunks(cases: list[Case], size: int) -> list[Chunk]:
    """``cases`` cut in order into tuples of ``size`` (the last one may be shorter)."""
    return [tuple(cases[i : i + size]) for i in range(0, len(cases), size)]


class StopRequest:
    """A counter of requests to stop a running sweep (safe to bump from a signal handler)."""

    def __init__(self) -> None:
        self._count = 0

    def request(self) -> None:
        self._count += 1  # a plain int store: safe from a signal handler

    @property
    def count(self) -> int:
        return self._count


@dataclasses.dataclass(frozen=True)
class SweepRun:
    """What one invocation of :func:`run_sweep` did."""

    cases_total: int
    cases_skipped: int
    cases_run: int
    cases_lost: int
    interrupted: bool
    lost_errors: tuple[str, ...]
    summary: dict[str, Any]
    #: row files moved aside at the start, ``(from, to)``: unreadable ones (their cases ran again)
    #: and those that held duplicate or foreign rows (their other rows written again)
    moved_aside: tuple[tuple[str, str], ...] = ()
    #: cases per chunk sent to the workers
    chunk_size: int = 1


ProgressFn = Callable[[int], None]


def run_sweep(
    config: SweepConfig,
    out_dir: str | Path,
    engine: Engine,
    *,
    resume: bool = False,
    overwrite: bool = False,
    stop: StopRequest | None = None,
    progress: ProgressFn | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_stop: Callable[[int], None] | None = None,
    on_notice: Callable[[str], None] | None = None,
    chunk: int | None = None,
) -> SweepRun:
    """Run every unfinished case of ``config`` on ``engine`` and store the rows under ``out_dir``.

    ``progress(n)`` is called with the number of rows just stored; ``on_start(total, skipped)``
    once before the first case; ``on_stop(n)`` when the loop acts on the n-th stop request
    (1: cancel the chunks not started, 2: abandon the running ones); ``on_notice(line)`` for what
    the user should know (a stale lock taken over, an unreadable row file moved aside).
    ``chunk``: cases per chunk (default :func:`chunk_size`). The summary and the robustness map
    are written at the end, also after a stop. ``engine`` is closed on return.

    Raises :class:`~aquawalk.errors.AquawalkError` before any case runs for a folder that is not
    a sweep's, one another process is running a sweep on, or parameters that must fail (the
    scenario's check).
    """
    try:
        return _run_sweep(
            config, out_dir, engine, resume, overwrite, stop, progress, on_start, on_stop, on_notice, chunk
        )
    except BaseException:
        engine.close()
        raise


def _run_sweep(
    config: SweepConfig,
    out_dir: str | Path,
    engine: Engine,
    resume: bool,
    overwrite: bool,
    stop: StopRequest | None,
    progress: ProgressFn | None,
    on_start: Callable[[int, int], None] | None,
    on_stop: Callable[[int], None] | None,
    on_notice: Callable[[str], None] | None,
    chunk: int | None,
) -> SweepRun:
    def notice(line: str) -> None:
        if on_notice is not None:
            on_notice(line)

    info = scenario_info(config.scenario)
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise DataError("chunk", f"{chunk!r} must be an integer >= 1")
    from .store import RowStore  # (here: a worker, which imports this module, never writes rows)

    store = RowStore(out_dir)
    store.check_folder(resume, overwrite)
    if info.check is not None:
        info.check(config)
    store.out_dir.mkdir(parents=True, exist_ok=True)
    with SweepLock(store.out_dir) as lock:
        if lock.notice:
            notice(lock.notice)
        if overwrite:
            store.check_folder(resume, overwrite)  # again, now that no other sweep runs here
            store.remove_sweep()
        store.prepare(config.to_dict(), resume=resume)
        cases = build_cases(config)
        moved = store.load({c.case_id for c in cases}) if resume else []
        for m in moved:
            notice(_moved_notice(m))
        finished = store.finished_ids()
        todo = [c for c in cases if c.case_id not in finished]
        skipped = len(cases) - len(todo)
        size = chunk if chunk is not None else chunk_size(len(todo), engine.workers, info.seconds_per_case)
        chunks = make_chunks(todo, size)
        stop = stop if stop is not None else StopRequest()
        if on_start is not None:
            on_start(len(cases), skipped)
        ran, lost_errors, interrupted = _drive(
            engine, info.fn, config.params, chunks, store, stop, progress, on_stop
        )
        from .summary import write_summary

        summary = write_summary(store, config, cases)
    return SweepRun(
        cases_total=len(cases),
        cases_skipped=skipped,
        cases_run=ran,
        cases_lost=sum(n for n, _ in lost_errors),
        interrupted=interrupted or stop.count > 0,
        lost_errors=tuple(line for _, line in lost_errors),
        summary=summary,
        moved_aside=tuple((str(m.source), str(m.target)) for m in moved),
        chunk_size=size,
    )


def _moved_notice(m: Moved) -> str:
    """The line that tells what a resume did with a row file it moved aside."""
    if m.dropped is None:
        return f"unreadable row file {m.source} moved to {m.target}; its cases run again"
    why = " and ".join(f"{n} {reason}" for reason, n in m.dropped.items() if n)
    kept = f"; its other rows are in {m.rewritten}" if m.rewritten is not None else ""
    return f"row file {m.source}: {why} row(s) dropped (moved to {m.target}){kept}"


def _drive(
    engine: Engine,
    scenario: ScenarioFn,
    params: Params,
    chunks: list[Chunk],
    store: RowStore,
    stop: StopRequest,
    progress: ProgressFn | None,
    on_stop: Callable[[int], None] | None,
) -> tuple[int, list[tuple[int, str]], bool]:
    """Run ``chunks`` on ``engine``, storing each one's rows as a batch; (rows run, lost, aborted)."""
    done_q: queue.Queue[tuple[Chunk, Rows | None, BaseException | None]] = queue.Queue()
    ran, lost_errors = 0, []
    remaining = len(chunks)
    cancelled = aborted = False
    try:
        if chunks:
            engine.start(partial(execute_chunk, scenario, params), chunks, lambda *item: done_q.put(item))
        while remaining > 0:
            if stop.count >= 1 and not cancelled:
                if on_stop is not None:
                    on_stop(1)
                engine.cancel()
                cancelled = True
            if stop.count >= 2:
                if on_stop is not None:
                    on_stop(2)
                engine.abort()
                aborted = True
                break
            try:
                chunk, rows, exc = done_q.get(timeout=0.2)
            except queue.Empty:
                continue
            remaining -= 1
            if rows is not None:
                store.write_rows(rows)
                ran += len(rows)
                if progress is not None:
                    progress(len(rows))
            elif not isinstance(exc, cf.CancelledError):
                first = chunk[0].case_id
                what = f"{first}" if len(chunk) == 1 else f"{len(chunk)} cases from {first}"
                lost_errors.append((len(chunk), f"{what}: {type(exc).__name__}: {exc}"))
    finally:
        if not aborted:
            engine.close()
    return ran, lost_errors, aborted
