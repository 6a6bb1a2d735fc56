"""Step time of the balance strategies' planners in the closed loop, on both mounts.

For ``footstep-mpc`` and ``upstream`` (Np 90, Nc 20, two free footholds: 22 variables, DAQP hot
started) the recovery experiment is run once each on the boom mount (12 s, the paper's pushes)
and once each on the free mount (keys ``free_*``: one push of -0.1 m/s for 1.5 s from 2.5 s, 10 s;
the free robot falls in the paper's first push); every solve of the
footstep MPC is timed with ``perf_counter_ns``, and so is the strategy's whole tick (forecast,
schedule, solve, step commits). In the same run the constrained MPC without footholds
(``mpc-constrained``, 20 variables) is timed on the same recovery for the ratio. Median and 99th
percentile in µs, of the wall time and of the thread's CPU time (``thread_time_ns``): on a shared
machine a solve is now and then descheduled for a scheduling period (tens of ms, at different
solves each run), which the wall time's p99 shows and the CPU time does not. Ratios measured in one
run are the meaningful numbers.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from aquawalk.control.controller import ControllerConfig
from aquawalk.control.strategies import FootstepStrategy
from aquawalk.experiments.recover import run_recover
from aquawalk.params import Params
from aquawalk.planning.mpc_constrained import ConstrainedMpcPlanner


def _timed(obj: Any, name: str, sink: list[float], cpu: list[float] | None = None) -> None:
    fn = getattr(obj, name)
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0, c0 = clock(), cpu_clock()
        out = fn(*args, **kwargs)
        sink.append((clock() - t0) * 1e-3)
        if cpu is not None:
            cpu.append((cpu_clock() - c0) * 1e-3)
        return out

    setattr(obj, name, wrapper)


def _stats(prefix: str, samples: list[float]) -> dict[str, float]:
    a = np.asarray(samples)
    return {
        f"{prefix}_us_median": float(np.median(a)),
        f"{prefix}_us_p99": float(np.percentile(a, 99)),
        f"{prefix}_n": float(a.size),
    }


def _free_mount_push() -> Params:
    """The free mount with one push it survives: -0.1 m/s for 1.5 s from 2.5 s (after the upstream lead)."""
    p = Params().with_overrides(robot={"mount": "free"})
    c = dataclasses.replace(
        p.current,
        pulse_start=(2.5,),
        pulse_rise=(0.3,),
        pulse_duration=(1.5,),
        pulse_peak_x=(-0.1,),
        pulse_peak_y=(0.0,),
        pulse_peak_z=(0.0,),
    )
    return dataclasses.replace(p, current=c)


def run() -> dict[str, Any]:
    params = Params()
    out: dict[str, Any] = {
        "method": "closed-loop recovery (paper's pushes, 12 s, boom; free_*: one push, 10 s, free mount): "
        "time per call, µs",
        "prediction_horizon": params.mpc.prediction_horizon,
        "control_horizon": params.mpc.control_horizon,
        "free_footsteps": 2,
    }
    from aquawalk.control import controller as controller_module

    original = controller_module.make_strategy
    runs = [(s, "", params, 12.0) for s in ("footstep-mpc", "upstream")]
    runs += [(s, "free_", _free_mount_push(), 10.0) for s in ("footstep-mpc", "upstream")]
    for strategy, prefix, run_params, duration in runs:
        solves: list[float] = []
        solves_cpu: list[float] = []
        ticks: list[float] = []
        ticks_cpu: list[float] = []

        def instrumented(
            ctrl: Any,
            _s: list[float] = solves,
            _sc: list[float] = solves_cpu,
            _t: list[float] = ticks,
            _tc: list[float] = ticks_cpu,
        ) -> Any:
            st = original(ctrl)
            assert isinstance(st, FootstepStrategy)
            _timed(st.mpc, "solve", _s, _sc)
            _timed(st, "tick", _t, _tc)
            return st

        controller_module.make_strategy = instrumented  # type: ignore[assignment]
        try:
            run_recover(run_params, duration_s=duration, config=ControllerConfig(strategy=strategy))
        finally:
            controller_module.make_strategy = original
        key = prefix + strategy.replace("-", "_")
        out.update(_stats(f"{key}_solve", solves))
        out.update(_stats(f"{key}_solve_cpu", solves_cpu))
        out.update(_stats(f"{key}_tick", ticks))
        out.update(_stats(f"{key}_tick_cpu", ticks_cpu))
    # the constrained MPC without footholds on the same experiment (paper's reaction), same run
    base: list[float] = []
    base_cpu: list[float] = []
    original_init = ConstrainedMpcPlanner.__init__

    res = None
    try:

        def init(self: ConstrainedMpcPlanner, *args: Any, **kwargs: Any) -> None:
            original_init(self, *args, **kwargs)
            _timed(self, "update", base, base_cpu)

        ConstrainedMpcPlanner.__init__ = init  # type: ignore[method-assign]
        res = run_recover(params, config=ControllerConfig(method="mpc-constrained"))
    finally:
        ConstrainedMpcPlanner.__init__ = original_init  # type: ignore[method-assign]
    assert res is not None
    out.update(_stats("mpc_constrained_update", base))
    out.update(_stats("mpc_constrained_update_cpu", base_cpu))
    out["footstep_over_constrained_median_ratio"] = (
        out["footstep_mpc_solve_us_median"] / out["mpc_constrained_update_us_median"]
    )
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
