"""Sweep throughput: pendulum and closed-loop cases per second on a local pool of 1 and 2 workers.

Method: a fixed grid of 96 pendulum cases (8 pushes x 3 durations x reaction on/off x 2 seeds, 8 s
after each push) run end to end by ``run_sweep`` into a fresh folder (pool start-up, the chunks, one
Parquet file per chunk, the summary and the robustness map included), timed with ``perf_counter``;
the same grid with 20 seeds (960 cases) on one worker, where the fixed costs (pool start-up, the
map: about 1 s) weigh less; plus the bare cost of one case in this process (its kernel loaded first)
and the ratio of the sweep's rate to it. The closed loop (``recover`` scenario): a grid of 6 cases
(3 pushes x reaction on/off, 1 s push, 4 s after it), the same way, and one case in this process
cold (its models compiled) and warm (the compiled models kept), and warm again with the controller's
Python tick (``[control] compiled = false``, which also runs the simulator's Python step and the
run loop's kernels as Python). The pendulum's loop is a numba kernel
(``aquawalk.compiled``): its first call in a fresh process with an empty cache (compiled) and with
the cache filled (loaded) is timed in a subprocess, and eight cases with the kernel's Python source
instead (``py_func``) give the compiled kernel's speed-up. The machine may be shared: compare the
ratios, measured in one run, more than the rates.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from aquawalk.experiments.recover import run_recover_case
from aquawalk.params import Params
from aquawalk.sim import model as sim_model
from aquawalk.sweep import (
    LocalPoolEngine,
    build_cases,
    config_from_mapping,
    pendulum,
    run_pendulum_case,
    run_sweep,
)

GRID = {
    "scenario": "pendulum",
    "peak_velocity_mps": [-0.05, -0.1, -0.15, -0.2, -0.25, -0.3, -0.35, -0.4],
    "duration_s": [0.5, 1.0, 2.0],
    "reaction": [True, False],
    "seeds": 2,
    "duration_after_s": 8.0,
}
LARGE_GRID = {**GRID, "seeds": 20}

RECOVER_GRID = {
    "scenario": "recover",
    "peak_velocity_mps": [-0.1, -0.2, -0.3],
    "duration_s": [1.0],
    "reaction": [True, False],
    "seeds": 1,
    "duration_after_s": 4.0,
}


def _rate(grid: dict[str, Any], workers: int) -> tuple[float, int]:
    cfg = config_from_mapping({"sweep": grid})
    n = len(build_cases(cfg))
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        result = run_sweep(cfg, Path(tmp) / "sweep", LocalPoolEngine(workers))
        elapsed = time.perf_counter() - start
    assert result.cases_run == n
    return n / elapsed, result.chunk_size


_FIRST_CALL = (
    "from aquawalk.compiled import compile_seconds; from aquawalk.params import Params; "
    "from aquawalk.sweep import Case, simulate_push; "
    "simulate_push(Case('pendulum', -0.1, 1.0, 1.0, 1.0, 1.0, True, 0, 1.0, ''), Params()); "
    "print(compile_seconds()['_push_loop'])"
)


def _first_call_s(cache_dir: str) -> float:
    """The pendulum kernel's first call (s) in a fresh process whose numba cache is ``cache_dir``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    done = subprocess.run(
        [sys.executable, "-c", _FIRST_CALL], env=env, capture_output=True, text=True, check=True
    )
    return float(done.stdout.strip())


def _kernel_numbers(cases: list[Any], params: Params) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as cache:
        cold = _first_call_s(cache)
        warm = _first_call_s(cache)
    compiled_loop = pendulum._push_loop
    start = time.perf_counter()
    for case in cases[:8]:
        run_pendulum_case(case, params)
    fast = time.perf_counter() - start
    pendulum._push_loop = compiled_loop.py_func  # type: ignore[attr-defined]
    try:
        start = time.perf_counter()
        for case in cases[:8]:
            run_pendulum_case(case, params)
        slow = time.perf_counter() - start
    finally:
        pendulum._push_loop = compiled_loop
    return {
        "pendulum_kernel_compile_s": cold,
        "pendulum_kernel_cache_load_s": warm,
        "pendulum_case_ms_python_source": 1000 * slow / 8,
        "pendulum_compiled_over_python_source": slow / fast,
    }


def run() -> dict[str, Any]:
    cfg = config_from_mapping({"sweep": GRID})
    cases = build_cases(cfg)
    params = Params()
    run_pendulum_case(cases[0], params)  # the kernel compiled or loaded (timed below, apart)
    start = time.perf_counter()
    for case in cases:
        run_pendulum_case(case, params)
    serial_s = time.perf_counter() - start
    out: dict[str, Any] = {
        "method": __doc__.split("\n\n")[1].replace("\n", " ") if __doc__ else "",
        "cases": len(cases),
        "pendulum_case_ms_in_process": 1000 * serial_s / len(cases),
    }
    in_process_rate = len(cases) / serial_s
    out.update(_kernel_numbers(cases, params))
    rcfg = config_from_mapping({"sweep": RECOVER_GRID})
    rcase = build_cases(rcfg)[0]
    sim_model._compile_xml.cache_clear()
    start = time.perf_counter()
    run_recover_case(rcase, rcfg.params)
    cold = time.perf_counter() - start
    start = time.perf_counter()
    run_recover_case(rcase, rcfg.params)
    warm = time.perf_counter() - start
    out["recover_case_s_in_process_cold"] = cold
    out["recover_case_s_in_process_warm"] = warm
    python_tick = rcfg.params.with_overrides(control={"compiled": False})
    run_recover_case(rcase, python_tick)
    start = time.perf_counter()
    run_recover_case(rcase, python_tick)
    out["recover_case_s_in_process_warm_python_tick"] = time.perf_counter() - start
    out["recover_case_compiled_over_python_tick"] = out["recover_case_s_in_process_warm_python_tick"] / warm
    for workers in (1, 2):
        suffix = f"{workers}_worker{'s' if workers > 1 else ''}"
        rate, chunk = _rate(GRID, workers)
        out[f"pendulum_cases_per_s_{suffix}"] = rate
        out[f"pendulum_chunk_{suffix}"] = chunk
        out[f"recover_cases_per_s_{suffix}"] = _rate(RECOVER_GRID, workers)[0]
    large, chunk = _rate(LARGE_GRID, 1)
    out["pendulum_960_cases_per_s_1_worker"] = large
    out["pendulum_960_chunk_1_worker"] = chunk
    out["pendulum_960_sweep_over_in_process_1_worker"] = large / in_process_rate
    out["pendulum_sweep_over_in_process_1_worker"] = out["pendulum_cases_per_s_1_worker"] / in_process_rate
    out["recover_sweep_over_in_process_warm_1_worker"] = out["recover_cases_per_s_1_worker"] * warm
    out["pendulum_speedup_2_over_1_workers"] = (
        out["pendulum_cases_per_s_2_workers"] / out["pendulum_cases_per_s_1_worker"]
    )
    out["recover_speedup_2_over_1_workers"] = (
        out["recover_cases_per_s_2_workers"] / out["recover_cases_per_s_1_worker"]
    )
    return out
