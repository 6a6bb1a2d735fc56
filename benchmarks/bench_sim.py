"""Speed of the simulator and of the closed loop against a bare ``mujoco.mj_step`` loop on the same model.

Method: the default robot standing at its holding command; ``N`` physics steps (dt = 1 ms)
timed with ``time.perf_counter`` after a warm-up, best of 3 repeats, for (a) ``mujoco.mj_step``
alone; (b) ``Simulator.step`` with log and fresh readings (the default); (c) ``Simulator.step``
with no log and readings overwritten in place (``copy_readings=False``, as the closed loop);
(d) as (c) with ``substeps=4`` (fluid forces held over 4 MuJoCo steps, one call per 4 ms). The
closed loop: ``aquawalk.experiments.runner.run_closed_loop`` walking ``WALK_S`` s with the
default gait (controller every ``control.period_s``, its outcome checks and log), once; and
the bare controller + simulator loop (``WalkingController.step`` then ``Simulator.step(u,
substeps=decimation)``, no outcome checks or log) over the same walk: what the runner would
cost with the multi-rate option; the controller's time a tick with the compiled tick (the
default, ``[control] compiled``) and with the Python tick (its oracle), in the same run;
``runner_us_per_tick``: the closed loop's wall time per tick less that bare loop's (the runner's
own work: logging and outcome checks). ``real_time_factor`` = simulated s / wall s;
``ratio_to_bare`` = physics steps per wall second / those of the bare ``mj_step`` loop. The
``free_*`` keys: the closed loop on the free mount (``[robot] mount = "free"``), against a bare
``mj_step`` loop on the free model. ``tick_kernels_compile_s`` / ``_cache_load_s``: building a
controller in a fresh process compiles the compiled tick's kernels (empty numba cache) or loads
them (cache filled). ``step_*``: ``Simulator.step(u, decimation)`` alone, timed inside the same
bare loop (compiled controller), with the compiled step (the default, ``Simulator(compiled=...)``
follows ``[control] compiled``) and with the Python step (its oracle): the same walk bit for bit,
in the same run; ``step_kernel_compile_s`` / ``_cache_load_s``: building a simulator in a fresh
process (empty, filled numba cache); ``run_loop_kernels_compile_s`` / ``_cache_load_s``: every
kernel of a closed-loop run (the controller's, the simulator's, the runner's capture, checks and
block derivation), what the first ``aquawalk walk`` on a machine compiles.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from typing import Any

import mujoco

from aquawalk.params import Params
from aquawalk.sim import Simulator

N_STEPS = 5000
SUBSTEPS = 4
WALK_S = 10.0


def _best(fn: Any, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _bare_s(sim: Simulator) -> float:
    """Best time (s) of ``N_STEPS`` bare ``mujoco.mj_step`` calls on ``sim``'s model from its reset
    state, after a warm-up run."""
    m, d = sim.model, sim.data

    def bare() -> None:
        for _ in range(N_STEPS):
            mujoco.mj_step(m, d)

    sim.reset()
    bare()
    return _best(lambda: (sim.reset(), bare()))


def _closed_loop(params: Params) -> dict[str, Any]:
    from aquawalk.experiments.runner import run_closed_loop
    from aquawalk.planning.gait import Gait

    leg = params.robot.leg
    gait = Gait.from_params(params.gait, start_x=0.5 * (leg.toe - leg.heel))
    res = run_closed_loop(params, params, gait, WALK_S)
    out: dict[str, Any] = {
        "closed_loop_fell": res.fell,
        "closed_loop_duration_s": res.duration_s,
        "closed_loop_physics_steps": res.physics_steps,
        "closed_loop_wall_s": res.wall_time_s,
        "closed_loop_steps_per_s": res.physics_steps / res.wall_time_s,
        "real_time_factor": res.real_time_factor,
    }
    # controller + simulator only, with the multi-rate option; then the same with the Python tick
    t_ctrl, _t_sim, wall, n_ticks, decim, period, dt = _bare_loop(params, gait)
    t_py = _bare_loop(params.with_overrides(control={"compiled": False}), gait)[0]
    out.update(
        {
            "control_period_s": period,
            "controller_us_per_tick": 1e6 * t_ctrl / n_ticks,
            "controller_python_tick_us_per_tick": 1e6 * t_py / n_ticks,
            "controller_compiled_over_python_tick": t_py / t_ctrl,
            "loop_substeps_steps_per_s": n_ticks * decim / wall,
            "loop_substeps_real_time_factor": n_ticks * decim * dt / wall,
            "loop_substeps_simulator_us_per_tick": 1e6 * (wall - t_ctrl) / n_ticks,
            "runner_us_per_tick": 1e6 * (res.wall_time_s / res.log.data.shape[0] - wall / n_ticks),
        }
    )
    return out


def _bare_loop(
    params: Params, gait: Any, sim_compiled: bool | None = None
) -> tuple[float, float, float, int, int, float, float]:
    """``WalkingController.step`` then ``Simulator.step(u, decimation)`` over ``WALK_S``:
    (controller s, simulator s, loop wall s, ticks, decimation, control period s, physics dt s).
    ``sim_compiled``: the simulator's step (default: as ``[control] compiled``). The controller
    and the simulator are built (their kernels loaded) before the clock starts."""
    from aquawalk.control.controller import WalkingController

    sim = Simulator(params, n_steps=1, log_every=0, copy_readings=False, compiled=sim_compiled)
    ctrl = WalkingController(params, gait)
    decim = max(1, round(ctrl.period / sim.dt))
    r = sim.reset()
    ctrl.reset(r, com_x=float(sim.data.qpos[0]))
    n_ticks = round(WALK_S / (decim * sim.dt))
    t_ctrl = t_sim = 0.0
    clock = time.perf_counter
    t0 = clock()
    for _ in range(n_ticks):
        t1 = clock()
        u = ctrl.step(r)
        t2 = clock()
        r = sim.step(u, decim)
        t_ctrl += t2 - t1
        t_sim += clock() - t2
    return t_ctrl, t_sim, clock() - t0, n_ticks, decim, ctrl.period, sim.dt


_BUILD_CONTROLLER = (
    "from aquawalk.compiled import compile_seconds; from aquawalk.params import Params; "
    "from aquawalk.control.controller import WalkingController; from aquawalk.planning.gait import Gait; "
    "p = Params(); WalkingController(p, Gait.from_params(p.gait)); "
    "print(sum(compile_seconds().values()))"
)
_BUILD_SIMULATOR = (
    "from aquawalk.compiled import compile_seconds; from aquawalk.params import Params; "
    "from aquawalk.sim import Simulator; Simulator(Params(), n_steps=1); "
    "print(compile_seconds()['sim_step'])"
)

_BUILD_RUN_LOOP = (
    "from aquawalk.compiled import compile_seconds; from aquawalk.params import Params; "
    "from aquawalk.planning.gait import Gait; from aquawalk.experiments.runner import run_closed_loop; "
    "p = Params(); run_closed_loop(p, p, Gait.from_params(p.gait), 0.004); "
    "print(sum(compile_seconds().values()))"
)


def _kernels_s(code: str, cache_dir: str) -> float:
    """Seconds ``code`` prints: the kernels a controller (:data:`_BUILD_CONTROLLER`), a simulator
    (:data:`_BUILD_SIMULATOR`) or a whole run loop (:data:`_BUILD_RUN_LOOP`) compiles or loads
    when built in a fresh process whose numba cache is ``cache_dir``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(done.stdout.strip())


def run() -> dict[str, Any]:
    params = Params()
    sim = Simulator(params, n_steps=N_STEPS * 4 + 10)
    u = sim.holding_command()

    def full() -> None:
        sim.reset()
        for _ in range(N_STEPS):
            sim.step(u)

    fast_sim = Simulator(params, n_steps=1, log_every=0, copy_readings=False)

    def fast() -> None:
        fast_sim.reset()
        for _ in range(N_STEPS):
            fast_sim.step(u)

    def multi() -> None:
        fast_sim.reset()
        for _ in range(N_STEPS // SUBSTEPS):
            fast_sim.step(u, SUBSTEPS)

    t_bare = _bare_s(sim)
    t_full = _best(full)
    t_fast = _best(fast)
    t_multi = _best(multi)
    bare_rate = N_STEPS / t_bare
    out: dict[str, Any] = {
        "method": " ".join((__doc__ or "").split()),
        "n_steps": N_STEPS,
        "timestep_s": sim.dt,
        "substeps": SUBSTEPS,
        "bare_mj_step_steps_per_s": bare_rate,
        "simulator_steps_per_s": N_STEPS / t_full,
        "simulator_no_log_steps_per_s": N_STEPS / t_fast,
        "simulator_substeps_steps_per_s": N_STEPS / t_multi,
        "bare_us_per_step": 1e6 * t_bare / N_STEPS,
        "simulator_us_per_step": 1e6 * t_full / N_STEPS,
        "simulator_no_log_us_per_step": 1e6 * t_fast / N_STEPS,
        "simulator_substeps_us_per_step": 1e6 * t_multi / N_STEPS,
        "simulator_no_log_ratio_to_bare": t_bare / t_fast,
        "simulator_substeps_ratio_to_bare": t_bare / t_multi,
        "realtime_factor": sim.dt * N_STEPS / t_full,
    }
    loop = _closed_loop(params)
    loop["closed_loop_ratio_to_bare"] = loop["closed_loop_steps_per_s"] / bare_rate
    loop["loop_substeps_ratio_to_bare"] = loop["loop_substeps_steps_per_s"] / bare_rate
    out.update(loop)
    out.update(_free_mount())
    for prefix, p in (("", params), ("free_", params.with_overrides(robot={"mount": "free"}))):
        out.update({prefix + k: v for k, v in _simulator_step(p).items()})
    with tempfile.TemporaryDirectory() as cache:
        out["step_kernel_compile_s"] = _kernels_s(_BUILD_SIMULATOR, cache)
        out["step_kernel_cache_load_s"] = _kernels_s(_BUILD_SIMULATOR, cache)
    with tempfile.TemporaryDirectory() as cache:
        out["tick_kernels_compile_s"] = _kernels_s(_BUILD_CONTROLLER, cache)  # the first process
        out["tick_kernels_cache_load_s"] = _kernels_s(_BUILD_CONTROLLER, cache)  # every later one
    with tempfile.TemporaryDirectory() as cache:  # the controller's, the simulator's, the runner's
        out["run_loop_kernels_compile_s"] = _kernels_s(_BUILD_RUN_LOOP, cache)
        out["run_loop_kernels_cache_load_s"] = _kernels_s(_BUILD_RUN_LOOP, cache)
    return out


def _free_mount() -> dict[str, Any]:
    """The same closed loop on the free mount, against a bare ``mj_step`` loop on the free model."""
    import dataclasses

    base = Params()
    params = dataclasses.replace(base, robot=dataclasses.replace(base.robot, mount="free"))
    bare_rate = N_STEPS / _bare_s(Simulator(params, n_steps=1, log_every=0))
    loop = _closed_loop(params)
    return {
        "free_bare_mj_step_steps_per_s": bare_rate,
        "free_closed_loop_fell": loop["closed_loop_fell"],
        "free_controller_us_per_tick": loop["controller_us_per_tick"],
        "free_controller_python_tick_us_per_tick": loop["controller_python_tick_us_per_tick"],
        "free_controller_compiled_over_python_tick": loop["controller_compiled_over_python_tick"],
        "free_runner_us_per_tick": loop["runner_us_per_tick"],
        "free_loop_substeps_simulator_us_per_tick": loop["loop_substeps_simulator_us_per_tick"],
        "free_closed_loop_ratio_to_bare": loop["closed_loop_steps_per_s"] / bare_rate,
        "free_loop_substeps_ratio_to_bare": loop["loop_substeps_steps_per_s"] / bare_rate,
    }


def _simulator_step(params: Params) -> dict[str, Any]:
    """``Simulator.step(u, decimation)``'s time a tick in the bare loop of :func:`_bare_loop` (the
    compiled controller), with the compiled and with the Python step (the same walk)."""
    from aquawalk.planning.gait import Gait

    leg = params.robot.leg
    gait = Gait.from_params(params.gait, start_x=0.5 * (leg.toe - leg.heel))
    us: dict[bool, float] = {}
    for compiled in (True, False):
        _t_ctrl, t_sim, _wall, n_ticks, *_rest = _bare_loop(params, gait, compiled)
        us[compiled] = 1e6 * t_sim / n_ticks
    return {
        "step_compiled_us_per_tick": us[True],
        "step_python_us_per_tick": us[False],
        "step_compiled_over_python": us[False] / us[True],
    }


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
