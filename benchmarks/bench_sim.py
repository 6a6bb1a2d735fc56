"""Speed of the closed loop against a bare ``mujoco.mj_step`` loop of the same model, both mounts.

Method (CPU time of this process, ``time.process_time``, best of 3 repeats after a warm-up; the
ratios are the numbers to read, measured in one run): the default robot standing at its holding
command for ``N_STEPS`` physics steps (dt = 1 ms) from the same reset state,

- ``bare``: ``mujoco.mj_step`` alone on the twin's model *with its water* (the simulation attached:
  MuJoCo computes the water at every step through the passive callback), the loop the target is
  measured against; ``bare_dry``: the same model with the water detached (the callback installed,
  the simulation not attached: what the water itself costs a step);
- ``simulator``: ``Simulator.step(u, 4)`` (the command held over 4 steps, the sensors after them);

and the closed loop, ``run_closed_loop`` walking ``WALK_S`` s with the default gait (the controller
every ``control.period_s``, the twin, the log and the outcome checks): physics steps per CPU
second of the loop (``LoopRun.cpu_time_s``, the set-up before the first period left out) against
the bare loop's (``closed_loop_ratio_to_bare``), the best of 3 runs; the same walk as a bare
controller + simulator loop (``pair_us_per_tick``, best of 3), ``runner_us_per_tick`` the closed
loop's time a tick less the pair's (the log and the outcome checks), and once more with a clock
read around each call for each part's CPU time a tick (``controller_us_per_tick``, its median
and 99th percentile over the ticks ``controller_us_per_tick_median`` / ``_p99`` and the median
against the bare step ``controller_median_tick_over_bare_step``,
``simulator_us_per_tick``, the clock's cost included); ``controller_python_us_per_tick``: the
controller with ``[control] compiled = false`` (the same kernels' source run as Python) over the
first 2 s. ``free_*``: the same on the free mount.
``run_loop_kernels_compile_s`` / ``_cache_load_s``: a whole closed-loop run's kernels and bundle
factories built in a fresh process with an empty and with a filled numba cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from typing import Any

import mujoco
import numpy as np

from aquawalk import water
from aquawalk.params import Params
from aquawalk.sim import Simulator

N_STEPS = 4000
SUBSTEPS = 4
WALK_S = 10.0


def _best(fn: Any, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def _bare_s(sim: Simulator) -> float:
    """CPU seconds of ``N_STEPS`` bare ``mujoco.mj_step`` calls on ``sim``'s model from its reset."""
    m, d = sim.model, sim.data

    def bare() -> None:
        sim.reset()
        for _ in range(N_STEPS):
            mujoco.mj_step(m, d)

    bare()
    return _best(bare)


def _gait(params: Params) -> Any:
    from aquawalk.planning.gait import Gait

    leg = params.robot.leg
    return Gait.from_params(params.gait, start_x=0.5 * (leg.toe - leg.heel))


def _pair(params: Params, duration_s: float, timed: bool) -> tuple[float, Any, float, int]:
    """The walk as a bare controller + simulator loop over ``duration_s``: CPU seconds of the
    whole loop, the controller's CPU seconds of each tick and the simulator's total (those two only
    when ``timed``: a clock read around each call, whose cost they then include), and the ticks."""
    from aquawalk.control.controller import WalkingController

    sim = Simulator(params, n_steps=1, log_every=0, copy_readings=False)
    ctrl = WalkingController(params, _gait(params))
    decim = max(1, round(ctrl.period / sim.dt))
    r = sim.reset()
    ctrl.reset(r, com_x=float(sim.data.qpos[0]))
    n_ticks = round(duration_s / (decim * sim.dt))
    t_sim = 0.0
    ticks: list[float] = []
    clock = time.process_time
    t0 = clock()
    if timed:
        for _ in range(n_ticks):
            t1 = clock()
            command = ctrl.step(r)
            t2 = clock()
            r = sim.step(command, decim)
            ticks.append(t2 - t1)
            t_sim += clock() - t2
    else:
        for _ in range(n_ticks):
            r = sim.step(ctrl.step(r), decim)
    return clock() - t0, np.asarray(ticks), t_sim, n_ticks


def _mount(params: Params, prefix: str) -> dict[str, Any]:
    from aquawalk.experiments.runner import run_closed_loop

    sim = Simulator(params, n_steps=1, log_every=0, copy_readings=False)
    t_bare = _bare_s(sim)
    water.detach(sim.data)
    t_dry = _bare_s(sim)
    water.attach(sim.model, sim.data)
    u = sim.holding_command()

    def stepped() -> None:
        sim.reset()
        for _ in range(N_STEPS // SUBSTEPS):
            sim.step(u, SUBSTEPS)

    t_sim = _best(stepped)
    bare_rate = N_STEPS / t_bare
    runs = [run_closed_loop(params, params, _gait(params), WALK_S) for _ in range(3)]
    res = min(runs, key=lambda run: run.cpu_time_s)
    cpu = res.cpu_time_s  # the loop's, its set-up left out; the best of 3
    n_rows = res.log.data.shape[0]
    t_pair, _c, _s, n_pair = min((_pair(params, WALK_S, False) for _ in range(3)), key=lambda x: x[0])
    _t, ticks, t_step, n_ticks = _pair(params, WALK_S, True)
    t_ctrl = float(ticks.sum())
    t_py, _c, _s, n_py = _pair(params.with_overrides(control={"compiled": False}), 2.0, False)
    loop_rate = res.physics_steps / cpu
    return {
        f"{prefix}bare_us_per_step": 1e6 * t_bare / N_STEPS,
        f"{prefix}bare_dry_us_per_step": 1e6 * t_dry / N_STEPS,
        f"{prefix}water_us_per_step": 1e6 * (t_bare - t_dry) / N_STEPS,
        f"{prefix}simulator_substeps_us_per_step": 1e6 * t_sim / N_STEPS,
        f"{prefix}simulator_substeps_ratio_to_bare": t_bare / t_sim,
        f"{prefix}closed_loop_fell": res.fell,
        f"{prefix}closed_loop_cpu_s": cpu,
        f"{prefix}closed_loop_steps_per_cpu_s": loop_rate,
        f"{prefix}closed_loop_ratio_to_bare": loop_rate / bare_rate,
        f"{prefix}closed_loop_ratio_to_bare_dry": loop_rate / (N_STEPS / t_dry),
        f"{prefix}real_time_factor": res.real_time_factor,
        f"{prefix}closed_loop_us_per_tick": 1e6 * cpu / n_rows,
        f"{prefix}pair_us_per_tick": 1e6 * t_pair / n_pair,
        f"{prefix}controller_us_per_tick": 1e6 * t_ctrl / n_ticks,
        f"{prefix}controller_us_per_tick_median": 1e6 * float(np.median(ticks)),
        f"{prefix}controller_us_per_tick_p99": 1e6 * float(np.percentile(ticks, 99)),
        f"{prefix}controller_median_tick_over_bare_step": float(np.median(ticks)) / (t_bare / N_STEPS),
        f"{prefix}simulator_us_per_tick": 1e6 * t_step / n_ticks,
        f"{prefix}runner_us_per_tick": 1e6 * (cpu / n_rows - t_pair / n_pair),
        f"{prefix}controller_python_us_per_tick": 1e6 * t_py / n_py,
        f"{prefix}controller_compiled_over_python": (t_py / n_py) / (t_ctrl / n_ticks),
    }


_BUILD_RUN_LOOP = (
    "import time; t = time.perf_counter(); from aquawalk.params import Params; "
    "from aquawalk.planning.gait import Gait; from aquawalk.experiments.runner import run_closed_loop; "
    "p = Params(); run_closed_loop(p, p, Gait.from_params(p.gait), 0.004); print(time.perf_counter() - t)"
)


def _kernels_s(cache_dir: str) -> float:
    """Seconds a fresh process whose numba cache is ``cache_dir`` takes to import aquawalk and run
    one controller period (every kernel and bundle factory of the closed loop built or loaded)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    done = subprocess.run(
        [sys.executable, "-c", _BUILD_RUN_LOOP], env=env, capture_output=True, text=True, check=True
    )
    return float(done.stdout.strip().splitlines()[-1])


def run() -> dict[str, Any]:
    params = Params()
    out: dict[str, Any] = {"method": " ".join((__doc__ or "").split()), "n_steps": N_STEPS, "walk_s": WALK_S}
    out.update(_mount(params, ""))
    out.update(_mount(params.with_overrides(robot={"mount": "free"}), "free_"))
    with tempfile.TemporaryDirectory() as cache:
        out["run_loop_kernels_compile_s"] = _kernels_s(cache)  # the first process on a machine
        out["run_loop_kernels_cache_load_s"] = _kernels_s(cache)  # every later one
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
