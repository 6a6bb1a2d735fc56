"""The built-in quadruped's closed loop against a bare ``mj_step`` loop of its model, one process,
CPU time (``time.process_time``), best of 3, both measured in this run so that their ratio is the
number to read: ``closed_loop_ratio_to_bare`` (the walking controller of docs/quadruped.md, crawl
at the defaults, plus the step) over the bare step of the same model with its water attached (the
water is part of the model's physics: both loops run it). ``controller_us_per_tick``: the
controller's share of a tick, the closed loop's time per tick minus the bare step's."""

from __future__ import annotations

import time
from typing import Any

import mujoco

from aquawalk.params import Params
from aquawalk.quadruped.control import QuadrupedController
from aquawalk.quadruped.gait import GaitPlan
from aquawalk.quadruped.model import compile_model
from aquawalk.water import attach

DURATION_S = 4.0


def _best(fn: Any, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def run() -> dict[str, Any]:
    params = Params().with_overrides(robot={"model": "quadruped"})
    model = compile_model(params)
    data = mujoco.MjData(model)
    attach(model, data)
    key = model.key("standing").id
    n = round(DURATION_S / model.opt.timestep)
    horizon = params.mpc.prediction_horizon * params.mpc.dt
    plan = GaitPlan(params, DURATION_S + horizon + 2.0)

    def reset() -> None:
        mujoco.mj_resetDataKeyframe(model, data, key)
        mujoco.mj_forward(model, data)

    def bare() -> None:
        reset()
        for _ in range(n):
            mujoco.mj_step(model, data)

    def closed() -> None:
        reset()
        ctl = QuadrupedController(model, data, params, plan)
        for _ in range(n):
            ctl.step(float(data.time))
            mujoco.mj_step(model, data)

    closed()  # warm: imports, DAQP, the MPC's matrices
    t_bare = _best(bare)
    t_loop = _best(closed)
    return {
        "method": " ".join((__doc__ or "").split()),
        "simulated_s": DURATION_S,
        "ticks": n,
        "bare_step_us": 1e6 * t_bare / n,
        "closed_loop_us_per_tick": 1e6 * t_loop / n,
        "controller_us_per_tick": 1e6 * (t_loop - t_bare) / n,
        "closed_loop_ratio_to_bare": t_bare / t_loop,
        "closed_loop_real_time_factor": DURATION_S / t_loop,
    }


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
