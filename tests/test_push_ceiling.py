"""The push ceiling (aquawalk.balance.ceiling): the reduced robot against hand-derived cases."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import pytest

from aquawalk.balance.ceiling import (
    SURVIVED,
    TIPPED,
    ReducedRobot,
    ceiling_case,
    push_ceiling,
    push_outcome,
    strongest_push,
)
from aquawalk.params import Params
from aquawalk.sim.current import push_rise_s


@pytest.fixture(scope="module")
def robot() -> ReducedRobot:
    return ReducedRobot.from_params(Params())


def test_the_reduced_robot_is_the_twins_whole_robot(robot: ReducedRobot) -> None:
    """Its sums are the twin's bodies': the net weight of Eq 3 over every body, the whole robot's
    drag (the trunk's Table 2 constants plus the legs' and the boom stub's cross-flow drag), and
    the CoM over the ankle, 3 cm ahead of the heel."""
    p = Params()
    assert robot.b1_nspm == pytest.approx(21.77, abs=0.01)
    assert robot.b2_ns2pm2 == pytest.approx(157.29, abs=0.01)
    assert robot.weight_n == pytest.approx(40.47, abs=0.01)
    assert robot.b1_nspm > p.body.linear_damping and robot.b2_ns2pm2 > p.body.quadratic_damping
    assert robot.heel_margin_m + robot.toe_margin_m == pytest.approx(p.robot.leg.heel + p.robot.leg.toe)
    assert 0.0 < robot.heel_margin_m < robot.toe_margin_m
    # the still-water pendulum's damped rate is below the undamped one, above the limp twin's 1.43
    assert 1.43 < robot.capture_rate_per_s < robot.pendulum_rate_per_s


def _terrestrial(robot: ReducedRobot, a1: float) -> ReducedRobot:
    """No water but a small linear drag ``a1`` (N s) through which the push acts, no friction limit."""
    return dataclasses.replace(
        robot, a1_ns=a1, a2_ns2pm=0.0, am_kgm=0.0, b1_nspm=0.0, b2_ns2pm2=0.0, bm_kg=0.0, friction=1e9
    )


def test_a_short_push_is_the_terrestrial_capture_point(robot: ReducedRobot) -> None:
    """With a negligible drag of the robot's own motion, a short push gives the robot an impulse
    ``a1 v (T - t_r)`` (the pulse's area): it survives iff ``x + x'/omega`` stays ahead of the
    heel, i.e. for a peak up to ``margin omega I / (a1 (T - t_r))`` (the terrestrial capture
    point, omega = sqrt(W / I))."""
    a1, duration = 1e-3, 0.02
    r = _terrestrial(robot, a1)
    omega = math.sqrt(r.weight_n / r.inertia_kgm)
    expected = r.heel_margin_m * omega * r.inertia_kgm / (a1 * (duration - push_rise_s(duration)))
    case = ceiling_case(r, r.heel_margin_m, duration, 0.0, 0.0, 0.0)
    case[0]["dt"] = 0.0005
    c = case[0]
    c["peak"] = 0.97 * expected
    assert push_outcome(case) == SURVIVED
    c["peak"] = 1.03 * expected
    assert push_outcome(case) == TIPPED


def test_a_step_that_lands_in_time_saves_what_the_ankle_cannot(robot: ReducedRobot) -> None:
    case = ceiling_case(robot, robot.heel_margin_m, 1.0, 0.0, 0.0, 0.0)
    ankle = strongest_push(case)
    stepped = strongest_push(ceiling_case(robot, robot.heel_margin_m, 1.0, 0.3, 0.6, 0.4))
    late = strongest_push(ceiling_case(robot, robot.heel_margin_m, 1.0, 0.3, 1.6, 0.4))
    assert ankle < late < stepped
    # out of reach: the foot would land farther from the CoM than the leg reaches
    assert strongest_push(ceiling_case(robot, robot.heel_margin_m, 1.0, 0.3, 0.6, 0.05)) == ankle


def test_the_steady_ceiling_is_the_moment_balance(robot: ReducedRobot) -> None:
    rows = push_ceiling(Params())["push_ceiling"]
    steady = rows[-1]
    assert steady["duration_s"] is None
    lever = robot.heel_margin_m + robot.toe_margin_m
    v = steady["ankle_only_mps"]
    # the moment at v is within W * lever; 1 mm/s more is beyond it
    assert robot.steady_moment(v) <= robot.weight_n * lever < robot.steady_moment(v + 0.001)
    slip = steady["slip_mps"]
    assert robot.steady_force(slip) <= robot.friction * robot.weight_n < robot.steady_force(slip + 0.001)
    # the durations' ceilings fall with the push's length, and a step helps
    transient = rows[:-1]
    assert [r["duration_s"] for r in transient] == [0.5, 1.0, 1.5, 2.0]
    ankle = [r["ankle_only_mps"] for r in transient]
    assert ankle == sorted(ankle, reverse=True)
    for r in transient:
        assert r["ankle_only_mps"] <= r["one_step_mps"] <= r["one_step_hardware_mps"]


def test_analyze_push_ceiling_json() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "aquawalk.cli.main", "analyze", "--push-ceiling", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert done.stderr == ""
    out = json.loads(done.stdout)
    rows = out["push_ceiling"]
    assert len(rows) == 5 and rows[-1]["duration_s"] is None
    for row in rows + out["push_ceiling_forward"]:
        for key in ("ankle_only_mps", "one_step_mps", "one_step_hardware_mps", "slip_mps"):
            assert row[key] >= 0.0
    # a push from behind meets the toe's longer lever: it is survived stronger
    assert all(
        f["ankle_only_mps"] > b["ankle_only_mps"]
        for f, b in zip(out["push_ceiling_forward"][:-1], rows[:-1], strict=True)
    )
