"""``aquawalk compile``: compile every numba kernel now (or load it from the cache), ahead of a run.

The first closed-loop run on a machine (and after an update of aquawalk) compiles the loop's
kernels, tens of seconds on two cores; this command pays that once, so that ``walk``,
``recover``, ``demo``, the sweeps and the Python API start in about a second. ``make setup``
runs it. It runs one short closed loop per mount and balance strategy of the defaults (walk and
recover), one case of the pendulum sweep and the push ceiling, which between them call every
kernel of the package; it says which kernels were compiled and which were in the cache
already, and fails (exit 1) if a kernel of the package was left out.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from .common import dumps

#: simulated time of each warm-up run, s (long enough to call every kernel of the loop)
WARM_UP_S = 0.5


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "compile", help="compile the numba kernels now (cached: later runs load them in about a second)"
    )
    p.add_argument("--json", action="store_true", help="print the report as one JSON object on stdout")
    p.set_defaults(func=run)


def warm_up() -> None:
    """Call every kernel of the package once: short walks and recoveries on both mounts (the
    default strategy of each), a pendulum sweep case, the push ceiling, the soles' wrench QP, a
    quadruped's controller (its tick's kernels, and those for a user's legs, whose kinematics runs
    in Python, for the same bundle's types)."""
    import numpy as np

    from ..balance.ceiling import push_ceiling
    from ..compiled import ready
    from ..control.controller import ControllerConfig
    from ..control.sole_qp import FootWrenchQP
    from ..experiments.recover import run_recover
    from ..experiments.walk import run_walk
    from ..params import Params
    from ..quadruped.control import QuadrupedController, quadruped_plan, quadruped_torques
    from ..quadruped.gait import GaitPlan
    from ..quadruped.model import standing_model
    from ..sweep.case import Case
    from ..sweep.pendulum import simulate_push

    for mount in ("boom", "free"):
        params = Params().with_overrides(robot={"mount": mount})
        run_walk(params, duration_s=WARM_UP_S)
        run_recover(params, duration_s=WARM_UP_S, config=ControllerConfig())
    simulate_push(Case("pendulum", -0.15, 0.5, 1.0, 1.0, 1.0, True, 0, 0.5, "warm-up"), Params())
    push_ceiling(Params().with_overrides(robot={"mount": "free"}))
    soles = np.array([[-0.03, 0.1], [-0.03, 0.1]])  # each sole's rear and front edge from its ankle, m
    FootWrenchQP(2, 0.5).solve(np.array([[-0.1, -0.8], [0.1, -0.8]]), soles, np.ones(2, bool), np.zeros(3))
    quad = Params().with_overrides(robot={"model": "quadruped"})
    model, data = standing_model(quad)
    ctl = QuadrupedController(model, data, quad, GaitPlan(quad, 1.0))  # compiles its tick's kernels
    ctl.step(0.0)  # and the gait's (the MPC's first sample)
    ready(quadruped_plan, ctl.bundle, 0.0)
    ready(quadruped_torques, ctl.bundle)


def _import_package() -> None:
    """Import every module of the package but the command line's (to know every kernel)."""
    import importlib
    import pkgutil

    import aquawalk

    for info in pkgutil.walk_packages(aquawalk.__path__, "aquawalk."):
        if not info.name.startswith(("aquawalk.cli", "aquawalk.__main__")):
            importlib.import_module(info.name)


def run(args: argparse.Namespace) -> int:
    import sys

    from ..compiled import kernel_names, kernels_ready

    t0 = time.perf_counter()
    warm_up()
    wall = time.perf_counter() - t0
    _import_package()
    ready = kernels_ready()
    left_out = sorted(set(kernel_names()) - set(ready))
    report: dict[str, Any] = {
        "kernels": len(ready),
        "compiled": sorted(k for k, fresh in ready.items() if fresh),
        "cached": sorted(k for k, fresh in ready.items() if not fresh),
        "left_out": left_out,
        "wall_time_s": wall,
    }
    if args.json:
        print(dumps(report))
    else:
        print(
            f"aquawalk compile: {len(ready)} kernels ready in {wall:.1f} s "
            f"({len(report['compiled'])} compiled now, {len(report['cached'])} from the cache)"
        )
    if left_out:
        print(f"aquawalk compile: kernels no warm-up run called: {', '.join(left_out)}", file=sys.stderr)
        return 1
    return 0
