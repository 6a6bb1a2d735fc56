"""Cost against the simulated duration: the gait grid's build time and a walk's memory, 54 to 1200 s.

Method: for walks of ``DURATIONS_S`` (the default gait, as many swings as fit), (a) the build of
the controller's ``GaitGrid`` (every ``control.period_s``, the controller's margin), best of 3,
timed with ``perf_counter``, and the same grid the way it was built before (``Gait.sample`` on
every grid time: swings x samples) once, in the same process; both per simulated second, and
their ratio; (b) the peak resident memory (RSS, polled every 50 ms with psutil) of a child
process running ``aquawalk walk --duration D`` (the closed loop, the log CSV, the figures and
the summary), less the RSS of the same child after its imports (``walk_rss_growth_*``); per
simulated second, and against the size of the log itself (rows x columns x 8 bytes). The child
then runs a second walk of D s; its peak over the RSS before it (``walk_rss_second_*``) leaves
out what a walk costs once whatever its duration (the imports the command makes itself, the
models compiled, matplotlib's fonts and canvases: ``walk_fixed_rss_mib`` is the first walk's
peak less the second's): the memory a simulated second costs. ``walk_rss_marginal_*``: the
difference of two durations' peaks per simulated second between them. The machine may be
shared: the times per simulated second matter as ratios across durations measured in one run.
"""

from __future__ import annotations

import itertools
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import psutil

from aquawalk.control.controller import REFERENCE_COLUMNS
from aquawalk.control.reference import GaitGrid
from aquawalk.experiments.runner import TRUTH_COLUMNS
from aquawalk.experiments.walk import walking_gait
from aquawalk.params import Params
from aquawalk.planning.factory import make_planner, method_dt

DURATIONS_S = (54.0, 600.0, 1200.0)

_CHILD = """
import contextlib, os, sys, time, psutil
from aquawalk.cli.main import main
import aquawalk.experiments.walk, aquawalk.cli.experiments  # the imports, before the baseline
for k in range(2):  # the walk, then the same walk again
    print(psutil.Process().memory_info().rss, flush=True)
    sys.stdin.readline()
    with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):  # stdout: these lines
        code = main(["walk", "--duration", sys.argv[1], "--out", sys.argv[2] + str(k)])
    if code != 0:
        sys.exit(1)
    print("done", flush=True)
"""


def _sampled_build(gait: Any, dt: float, margin: float) -> None:
    n = int(np.ceil((gait.duration_s + margin) / dt)) + 3
    s = gait.sample(np.arange(n) * dt)
    fx = np.vstack([s.foot_left_x, s.foot_right_x])
    np.gradient(np.gradient(fx, dt, axis=1), dt, axis=1)


def _watch(proc: subprocess.Popen[str], base: float) -> tuple[float, float]:
    """Start the child's next walk; (its peak RSS, its wall time) once it reports done."""
    assert proc.stdout is not None and proc.stdin is not None
    watch = psutil.Process(proc.pid)
    proc.stdin.write("\n")
    proc.stdin.flush()
    start = time.perf_counter()
    peak = base
    done: list[str] = []
    reader = threading.Thread(target=lambda: done.append(proc.stdout.readline() if proc.stdout else ""))
    reader.start()
    while reader.is_alive():
        try:
            peak = max(peak, float(watch.memory_info().rss))
        except psutil.NoSuchProcess:
            break
        time.sleep(0.05)
    reader.join()
    if not done or not done[0].startswith("done"):
        raise RuntimeError("aquawalk walk failed in the benchmark's child")
    return peak, time.perf_counter() - start


def _peak_rss(duration_s: float) -> tuple[float, float, float, float, float]:
    """(peak RSS, RSS after the imports, wall time) of ``aquawalk walk`` in a child, then (peak,
    RSS before it) of the same walk again in the same child; bytes and s."""
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD, repr(duration_s), str(Path(tmp) / "walk")],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        assert proc.stdout is not None
        base = float(proc.stdout.readline())
        peak, wall = _watch(proc, base)
        base2 = float(proc.stdout.readline())
        peak2, _ = _watch(proc, base2)
        if proc.wait() != 0:
            raise RuntimeError(f"aquawalk walk --duration {duration_s} exited {proc.returncode}")
    return peak, base, wall, peak2, base2


def run() -> dict[str, Any]:
    params = Params()
    dt = params.control.period_s
    planner = make_planner(params, "mpc", "full")
    margin = planner.window_length * method_dt(params, "mpc") + 1.0
    row_bytes = 8 * (len(TRUTH_COLUMNS) + len(REFERENCE_COLUMNS))
    out: dict[str, Any] = {"method": __doc__.split("\n\n")[1].replace("\n", " ") if __doc__ else ""}
    for dur in DURATIONS_S:
        key = f"{dur:g}s"
        gait = walking_gait(params, dur)
        best = np.inf
        for _ in range(3):
            start = time.perf_counter()
            GaitGrid(gait, dt, margin)
            best = min(best, time.perf_counter() - start)
        start = time.perf_counter()
        _sampled_build(gait, dt, margin)
        before = time.perf_counter() - start
        out[f"gait_grid_build_ms_per_sim_s_{key}"] = 1000 * best / dur
        out[f"gait_grid_sampled_build_ms_per_sim_s_{key}"] = 1000 * before / dur
        out[f"gait_grid_speedup_over_sampled_{key}"] = before / best
    peaks: dict[float, float] = {}
    for dur in DURATIONS_S:
        key = f"{dur:g}s"
        peak, base, wall, peak2, base2 = _peak_rss(dur)
        log_bytes = row_bytes * (round(dur / dt) + 1)
        out[f"walk_rss_growth_kib_per_sim_s_{key}"] = (peak - base) / 1024 / dur
        out[f"walk_rss_growth_over_log_size_{key}"] = (peak - base) / log_bytes
        out[f"walk_rss_second_kib_per_sim_s_{key}"] = (peak2 - base2) / 1024 / dur
        out[f"walk_rss_second_over_log_size_{key}"] = (peak2 - base2) / log_bytes
        out[f"walk_fixed_rss_mib_{key}"] = ((peak - base) - (peak2 - base2)) / 2**20
        out[f"walk_peak_rss_mib_{key}"] = peak / 2**20
        out[f"walk_wall_s_{key}"] = wall
        peaks[dur] = peak
    for a, b in itertools.pairwise(DURATIONS_S):
        key = f"{a:g}_{b:g}s"
        out[f"walk_rss_marginal_kib_per_sim_s_{key}"] = (peaks[b] - peaks[a]) / 1024 / (b - a)
        out[f"walk_rss_marginal_over_log_size_{key}"] = (peaks[b] - peaks[a]) / (row_bytes * (b - a) / dt)
    return out
