"""The quadruped's ceilings in a steady current (aquawalk.quadruped.ceiling, analyze --robot
quadruped --push-ceiling): the tip limit against its hand derivation, the slip limit against
Eq 24, their symmetries, and the closed loop: past the physical ceiling the standing robot falls."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from aquawalk.cli.main import main
from aquawalk.hydro import UnderwaterPendulum
from aquawalk.params import Params
from aquawalk.quadruped.ceiling import current_ceilings, support_half_extents, tip_speed
from aquawalk.quadruped.walk import run_quadruped_walk

QUAD = Params().with_overrides(robot={"model": "quadruped"})


def _pendulum(**kw: float) -> UnderwaterPendulum:
    base = UnderwaterPendulum(
        mass=4.0, added_mass=1.0, com_height=0.3, buoyancy_factor=0.5, linear_damping=0.0,
        quadratic_damping=50.0, friction=0.8, gravity=9.8,
    )  # fmt: skip
    return dataclasses.replace(base, **kw)


def test_tip_speed_is_the_hand_derived_root() -> None:
    uip = _pendulum()
    w, z, q = uip.net_weight_n, uip.com_height, 50.0
    # no linear damping: Q s^2 |u_i| = lim_i W / z, the smaller over the two axes
    assert tip_speed(uip, 0.0, (0.1, 0.2)) == pytest.approx(math.sqrt(0.1 * w / (z * q)), rel=1e-12)
    assert tip_speed(uip, 90.0, (0.1, 0.2)) == pytest.approx(math.sqrt(0.2 * w / (z * q)), rel=1e-12)
    c = math.cos(math.radians(45.0))
    assert tip_speed(uip, 45.0, (0.1, 0.2)) == pytest.approx(math.sqrt(0.1 * w / (z * q * c)), rel=1e-12)
    # with linear damping the quadratic's root: (L + Q s) s = lim W / z
    lin = _pendulum(linear_damping=20.0)
    f = 0.1 * w / z
    assert tip_speed(lin, 180.0, (0.1, 0.2)) == pytest.approx(
        (-20.0 + math.sqrt(400.0 + 4 * q * f)) / (2 * q), rel=1e-12
    )
    # no damping at all: no current tips it
    assert math.isinf(tip_speed(_pendulum(quadratic_damping=0.0), 30.0, (0.1, 0.2)))


def test_the_quadruped_ceilings_are_symmetric_and_ordered() -> None:
    r = current_ceilings(QUAD)
    rows = {row["heading_deg"]: row for row in r["push_ceiling"]}
    assert sorted(rows) == [float(h) for h in range(0, 360, 30)]
    hx, hy = support_half_extents(QUAD)
    q = QUAD.quadruped
    assert (hx, hy) == (q.hip_x, q.hip_y + q.leg.hip_link_length)
    assert r["push_ceiling_model"]["support_half_length_m"] == hx
    for h, row in rows.items():
        assert row["duration_s"] is None
        # the robot is symmetric front to back and side to side
        for mirror in ((180.0 - h) % 360.0, (360.0 - h) % 360.0, (180.0 + h) % 360.0):
            for key in ("slip_mps", "tip_mps", "tip_lean_mps"):
                assert rows[mirror][key] == pytest.approx(row[key], rel=1e-9)
        assert row["slip_at_friction_margin_mps"] < row["slip_mps"]
        assert row["tip_lean_mps"] < row["tip_mps"]
    # along x the slip limit is Eq 24's quadratic on the whole robot's drag along x
    m = r["push_ceiling_model"]
    lx, qx, w = m["linear_damping_x"], m["quadratic_damping_x"], m["net_weight_n"]
    f = m["friction"] * w
    assert rows[0.0]["slip_mps"] == pytest.approx(
        (-lx + math.sqrt(lx * lx + 4 * qx * f)) / (2 * qx), rel=1e-12
    )


def test_analyze_quadruped_json_and_its_refusals(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--robot", "quadruped", "--push-ceiling", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "quadruped" and len(out["push_ceiling"]) == 12
    assert out["net_weight_n"] == pytest.approx(42.23, abs=0.01)
    assert main(["analyze", "--robot", "quadruped", "--walk-speed", "0.2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--walk-speed" in err[0]


@pytest.mark.slow
def test_past_the_physical_ceiling_the_standing_robot_falls() -> None:
    rows = {row["heading_deg"]: row for row in current_ceilings(QUAD)["push_ceiling"]}
    ceiling = min(rows[90.0]["tip_mps"], rows[90.0]["slip_mps"])
    params = QUAD.with_overrides(
        quadruped={"gait": {"start_s": 60.0}}, current={"velocity": [0.0, 1.1 * ceiling, 0.0]}
    )
    s = run_quadruped_walk(params, 4.0).summary
    assert s["fell"] and "roll" in s["fall_reason"]
