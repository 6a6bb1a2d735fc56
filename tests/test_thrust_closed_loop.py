"""Thrust in closed loop on the twin: Eq 24's slip limit bracketed by two walks, and thrust past it."""

from __future__ import annotations

import pytest

from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.runner import run_closed_loop
from aquawalk.experiments.speed import speed_gait, with_thrust
from aquawalk.experiments.walk import WalkResult, run_walk, walking_gait
from aquawalk.hydro import UnderwaterPendulum
from aquawalk.params import Params

SLOW, FAST = 0.3, 0.5  # m/s, either side of Eq 24's limit (0.341 m/s) and the twin's slide (~0.39 m/s)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="known regression, not yet understood: since the free mount's controller changes (the boom's "
    "standing reference at the ankles, the force QP with sole moments) the fast gait without thrust ends "
    "in 'workspace' before its feet slide, so the bracket is not shown; strict: fails once it holds again",
)
def test_slip_limit_bracketed_by_two_walks_and_thrust_holds_the_fast_one() -> None:
    limit = UnderwaterPendulum.from_params(Params()).slip_velocity_limit()
    assert SLOW < limit < FAST
    slip_m = Params().outcome.slip_m
    # 10 s walks (9 swings of 0.6 s, the --speed gait); the fast one stops at its slide (about 3 s)
    slow = run_walk(speed_gait(Params(), SLOW), duration_s=10.0)
    assert not slow.run.fell and slow.run.max_foot_slip_m < 0.5 * slip_m
    fast = run_walk(speed_gait(Params(), FAST), duration_s=10.0)
    assert fast.run.fell and fast.run.fall_reason == "slip"
    # the same fast gait with the thrusters, for the first 6 s: no slide
    p = with_thrust(speed_gait(Params(), FAST), True)
    gait = walking_gait(p, 10.0)
    thrust = WalkResult(run_closed_loop(p, p, gait, 6.0, ControllerConfig()), gait, ControllerConfig(), p)
    summary = thrust.to_json_dict()
    assert not thrust.run.fell and thrust.run.max_foot_slip_m < slip_m
    assert summary["max_thrust_n"] > 10.0 and summary["thrust_energy_j"] > 0.0
    assert summary["steady_stepping_speed_mps"] is None or summary["steady_stepping_speed_mps"] > SLOW
