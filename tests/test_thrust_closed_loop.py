"""Thrust in closed loop on the twin: Eq 24's slip limit bracketed by two walks, and thrust past it.

The bracket runs on a floor of friction 0.3 (Eq 24: 0.188 m/s), where both walks are gaits the
legs follow. With the default friction 0.8 (0.341 m/s) the legs stop the --speed gait first: at
0.5 m/s its swing feet land 0.2-0.3 m short of their plan and it ends out of reach (docs/thrust.md).
"""

from __future__ import annotations

import pytest

from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.runner import run_closed_loop
from aquawalk.experiments.speed import speed_gait, with_thrust
from aquawalk.experiments.walk import WalkResult, run_walk, walking_gait
from aquawalk.hydro import UnderwaterPendulum
from aquawalk.hydro.thrust import ThrustPendulum
from aquawalk.params import Params

MU = 0.3  # floor friction of the bracket
SLOW, FAST = 0.12, 0.25  # m/s, either side of Eq 24's limit on that floor (0.188 m/s)


@pytest.mark.slow
def test_slip_limit_bracketed_by_two_walks_and_thrust_holds_the_fast_one() -> None:
    base = Params().with_overrides(body={"friction": MU})
    limit = UnderwaterPendulum.from_params(base).slip_velocity_limit()
    assert SLOW < limit < FAST
    slip_m = base.outcome.slip_m
    # 10 s walks (the --speed gait: steps every 0.6 s); the fast one stops at its slide (about 2.3 s)
    slow = run_walk(speed_gait(base, SLOW), duration_s=10.0)
    assert not slow.run.fell and slow.run.max_foot_slip_m < 0.25 * slip_m
    fast = run_walk(speed_gait(base, FAST), duration_s=10.0)
    assert fast.run.fell and fast.run.fall_reason == "slip"
    # the foot that slid is a stance foot (not a swing foot dragged over the floor), and the legs
    # follow the plan: the trunk is within 5 cm of its planned position when the foot slides
    log = fast.run.log
    foot = int(str(fast.run.fall_message).split()[1])
    assert log[f"foot_{foot}_stance"][-1] > 0.5
    assert abs(log["com_ref_x"][-1] - log["x"][-1]) < 0.05
    # the same fast gait with the thrusters, for the first 6 s: no slide, faster than Eq 24 allows
    p = with_thrust(speed_gait(base, FAST), True)
    gait = walking_gait(p, 10.0)
    thrust = WalkResult(run_closed_loop(p, p, gait, 6.0, ControllerConfig()), gait, ControllerConfig(), p)
    summary = thrust.to_json_dict()
    assert not thrust.run.fell and thrust.run.max_foot_slip_m < slip_m
    least = ThrustPendulum.from_params(p).min_thrust_for_walk(FAST).magnitude_n
    assert summary["max_thrust_n"] >= least > 0.0 and summary["thrust_energy_j"] > 0.0
    assert summary["steady_stepping_speed_mps"] > limit
