"""The quadruped's constrained pattern generator (``[quadruped.gait] method = "mpc-constrained"``,
``--method mpc-constrained``; docs/quadruped.md, The controller): the box of the feet down the
plan's Uzmp is kept in, and its effect in the closed loop against the paper's unconstrained MPC."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from aquawalk.cli.main import main
from aquawalk.params import Params
from aquawalk.quadruped.design import LEGS
from aquawalk.quadruped.gait import GaitPlan
from aquawalk.quadruped.walk import run_quadruped_walk

QUAD = Params().with_overrides(robot={"model": "quadruped"})


def test_the_support_box_holds_the_feet_down_and_only_them() -> None:
    plan = GaitPlan(QUAD, 10.0)
    # standing (before the first step): the rectangle of the four feet
    lo, hi = plan.support_box([0.5])
    assert lo[0] == pytest.approx(plan.feet0.min(axis=0))
    assert hi[0] == pytest.approx(plan.feet0.max(axis=0))
    # in the middle of every swing: the box of the other three feet, the swinging one left out
    for i, swings in enumerate(plan.swings):
        for sw in swings[:3]:
            t = 0.5 * (sw.t_lift + sw.t_land)
            lifted = plan.swinging([t])[0]
            assert lifted[i] and lifted.sum() == 1
            feet = plan.footholds([t])[0]
            others = np.delete(feet, i, axis=0)
            lo, hi = plan.support_box([t])
            assert lo[0] == pytest.approx(others.min(axis=0))
            assert hi[0] == pytest.approx(others.max(axis=0))
            # the reference is inside the box it is bounded by
            ref = plan.uzmp_reference([t])[0]
            assert np.all(ref >= lo[0] - 1e-12) and np.all(ref <= hi[0] + 1e-12)
    # between swings no foot is lifted
    first = min(sw.t_lift for sw in (s[0] for s in plan.swings))
    assert not plan.swinging([first - 1e-3])[0].any()
    assert len(LEGS) == 4


@pytest.mark.slow
def test_in_a_side_current_the_constrained_plan_keeps_the_uzmp_nearer_the_feet() -> None:
    # ideal sensors: the planners compared on the same readings (with noise the effect is the
    # same in kind, smaller: docs/quadruped.md)
    base = QUAD.with_overrides(current={"velocity": [0.0, 0.3, 0.0]}, quadruped={"sensor": {"ideal": True}})
    free = run_quadruped_walk(base, 8.0).summary
    bounded = run_quadruped_walk(
        base.with_overrides(quadruped={"gait": {"method": "mpc-constrained"}}), 8.0
    ).summary
    assert free["planner_method"] == "mpc" and bounded["planner_method"] == "mpc-constrained"
    assert not free["fell"] and not bounded["fell"]
    # measured: 0.177 m and 3.5 % of the time outside unconstrained, 0.043 m and 1.1 % constrained
    assert bounded["uzmp_outside_support_max_m"] < 0.5 * free["uzmp_outside_support_max_m"]
    outside = {k: 1.0 - r["uzmp_inside_support_fraction"] for k, r in (("free", free), ("bounded", bounded))}
    assert outside["bounded"] < 0.5 * outside["free"]


@pytest.mark.slow
def test_cli_method_mpc_constrained_reaches_the_quadruped(tmp_path: Path) -> None:
    out = tmp_path / "w"
    argv = ["walk", "--robot", "quadruped", "--method", "mpc-constrained", "--duration", "1.5"]
    assert main([*argv, "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["planner_method"] == "mpc-constrained"
