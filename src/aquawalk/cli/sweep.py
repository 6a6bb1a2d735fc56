"""``aquawalk sweep``: a Monte Carlo sweep of pushes and model errors, resumable.

Runs every case of the grid in ``--config`` on a local process pool (``--workers``, default all
cores) or on a Dask scheduler (``--scheduler ADDRESS``), storing one Parquet row per case under
``--out DIR/rows/`` as it finishes. SIGINT (Ctrl-C) or SIGTERM stops cleanly: cases not started
are cancelled, running ones finish and are stored (a second signal abandons them). ``--resume``
finishes a stopped or killed sweep; without it a non-empty DIR is refused (``--overwrite``
removes the sweep stored there and starts again), and a DIR that holds anything but a sweep
always is. One sweep at a time per DIR: a second one (or a second resume)
is refused while the first runs (``DIR/sweep.lock``). A row file a resume cannot read is moved to
``DIR/rows-unreadable/`` (one line on stderr says so) and its cases run again.
``--workers`` is 1 to 64 (never more processes than there are cases to run).
Exit codes: 0 done; 2 bad input; 1 some cases were lost by the engine; 128 + signal when stopped.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Never

from tqdm import tqdm

from ..errors import ParameterError
from ..sweep import DaskEngine, Engine, LocalPoolEngine, StopRequest, load_sweep_config, run_sweep
from ..sweep.engines import MAX_WORKERS
from . import signals
from .common import dumps


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("sweep", help="Monte Carlo sweep of pushes and model errors (resumable)")
    p.add_argument("--config", required=True, metavar="SWEEP.toml", help="sweep file with a [sweep] table")
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output folder (rows/, summary.json, robustness.png; envelope.png for scenario "
        "quadruped-current)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help=f"local worker processes, 1 to {MAX_WORKERS} (default: all cores)",
    )
    where.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask scheduler, e.g. tcp://host:8786")
    again = p.add_mutually_exclusive_group()
    again.add_argument(
        "--resume", action="store_true", help="finish the sweep stored in DIR, skipping finished cases"
    )
    again.add_argument(
        "--overwrite",
        action="store_true",
        help="DIR may hold another sweep: remove it first and start again (a DIR that holds anything "
        "but a sweep is still refused)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


@contextmanager
def _stop_on_signals(stop: StopRequest) -> Iterator[list[int]]:
    received: list[int] = []

    def handler(signum: int, _frame: FrameType | None) -> None:  # only flags: no I/O in a handler
        received.append(signum)
        stop.request()

    # a signal ignored by whoever started the sweep (nohup ignores SIGHUP) stays ignored
    old = {s: signal.signal(s, handler) for s in signals.HANDLED if signal.getsignal(s) != signal.SIG_IGN}
    try:
        yield received
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def run(args: argparse.Namespace) -> int:
    if args.scheduler is not None and not args.scheduler.strip():
        raise ParameterError(
            "--scheduler", args.scheduler, "must be a Dask scheduler address, e.g. tcp://host:8786"
        )
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise ParameterError("--workers", args.workers, f"must be an integer in [1, {MAX_WORKERS}]")
    config = load_sweep_config(args.config)
    engine: Engine = (
        DaskEngine(args.scheduler) if args.scheduler is not None else LocalPoolEngine(args.workers)
    )
    stop = StopRequest()
    bar: tqdm[Never] | None = None

    def on_start(total: int, skipped: int) -> None:
        nonlocal bar
        bar = tqdm(total=total, initial=skipped, unit="case", desc=f"sweep ({engine.name})", file=sys.stderr)

    def progress(n: int) -> None:
        if bar is not None:
            bar.update(n)

    def on_stop(count: int) -> None:
        what = (
            "stopping after the running cases (signal again to abandon them)" if count == 1 else "abandoning"
        )
        message = f"aquawalk sweep: {signal.Signals(received[0]).name}: {what}" if received else what
        tqdm.write(message, file=sys.stderr)

    def on_notice(line: str) -> None:
        tqdm.write(f"aquawalk sweep: {line}", file=sys.stderr)

    try:
        with _stop_on_signals(stop) as received:
            result = run_sweep(
                config,
                args.out,
                engine,
                resume=args.resume,
                overwrite=args.overwrite,
                stop=stop,
                progress=progress,
                on_start=on_start,
                on_stop=on_stop,
                on_notice=on_notice,
            )
    finally:
        if bar is not None:
            bar.close()
    s = result.summary
    if args.json:
        print(dumps(s))
    else:
        rate = "—" if s["success_rate"] is None else f"{100 * s['success_rate']:.1f} %"
        print(
            f"{s['cases_done']}/{s['cases_total']} cases done ({result.cases_run} now, "
            f"{result.cases_skipped} before), {s['cases_failed']} failed, success {rate}; "
            f"{args.out}/summary.json, {args.out}/robustness.png"
            + (f", {args.out}/envelope.png" if "envelope" in s else "")
        )
    for line in result.lost_errors[:5]:
        print(f"aquawalk sweep: lost (rerun with --resume): {line}", file=sys.stderr)
    if received:
        return 128 + received[0]
    if s["cases_done"] and s["cases_failed"] == s["cases_done"]:
        print(
            f"aquawalk sweep: every case raised an error; see the error column of {args.out}/rows",
            file=sys.stderr,
        )
        return 1
    return 1 if result.cases_lost else 0
