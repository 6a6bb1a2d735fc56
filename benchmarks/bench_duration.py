"""Cost against the simulated duration: the gait grid's build time and a walk's memory, 54 to 1200 s.

Method: for walks of ``DURATIONS_S`` (the default gait, as many swings as fit), (a) the build of
the controller's ``GaitGrid`` (every ``control.period_s``, the controller's margin), best of 3,
timed with ``perf_counter``, and the same grid the way it was built before (``Gait.sample`` on
every grid time: swings x samples) once, in the same process; both per simulated second, and
their ratio; (b) the peak resident memory (RSS, polled every 50 ms with psutil) of a child
process running ``aquawalk walk --duration D`` (the closed loop, the log CSV, the figures and
the summary), less the RSS of the same child after its imports; per simulated second, and
against the size of the log itself (rows x columns x 8 bytes). The machine may be shared: the
times per simulated second matter as ratios across durations measured in one run.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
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
import sys, time, psutil
from aquawalk.cli.main import main
import aquawalk.experiments.walk, aquawalk.cli.experiments  # the imports, before the baseline
print(psutil.Process().memory_info().rss, flush=True)
sys.stdin.readline()
sys.exit(main(["walk", "--duration", sys.argv[1], "--out", sys.argv[2]]))
"""


def _sampled_build(gait: Any, dt: float, margin: float) -> None:
    n = int(np.ceil((gait.duration_s + margin) / dt)) + 3
    s = gait.sample(np.arange(n) * dt)
    fx = np.vstack([s.foot_left_x, s.foot_right_x])
    np.gradient(np.gradient(fx, dt, axis=1), dt, axis=1)


def _peak_rss(duration_s: float) -> tuple[float, float, float]:
    """(peak RSS, RSS after the imports, wall time) of ``aquawalk walk`` in a child, bytes and s."""
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD, repr(duration_s), str(Path(tmp) / "walk")],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        assert proc.stdout is not None and proc.stdin is not None
        base = float(proc.stdout.readline())
        watch = psutil.Process(proc.pid)
        proc.stdin.write("\n")
        proc.stdin.flush()
        start = time.perf_counter()
        peak = base
        while proc.poll() is None:
            try:
                peak = max(peak, float(watch.memory_info().rss))
            except psutil.NoSuchProcess:
                break
            time.sleep(0.05)
        wall = time.perf_counter() - start
        if proc.wait() != 0:
            raise RuntimeError(f"aquawalk walk --duration {duration_s} exited {proc.returncode}")
    return peak, base, wall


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
    for dur in DURATIONS_S:
        key = f"{dur:g}s"
        peak, base, wall = _peak_rss(dur)
        log_bytes = row_bytes * (round(dur / dt) + 1)
        out[f"walk_rss_growth_kib_per_sim_s_{key}"] = (peak - base) / 1024 / dur
        out[f"walk_rss_growth_over_log_size_{key}"] = (peak - base) / log_bytes
        out[f"walk_peak_rss_mib_{key}"] = peak / 2**20
        out[f"walk_wall_s_{key}"] = wall
    return out
