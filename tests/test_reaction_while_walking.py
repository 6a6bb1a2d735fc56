"""The paper's pushes while the robot walks: a reaction step is never planned with no foot down."""

from __future__ import annotations

from aquawalk.experiments.recover import with_default_pushes
from aquawalk.experiments.runner import run_closed_loop
from aquawalk.params import load_params
from aquawalk.planning.gait import Gait


def test_a_push_while_walking_adds_no_step_that_leaves_both_feet_in_the_air() -> None:
    params = with_default_pushes(load_params())  # -0.15 m/s from 0 s, -0.2 m/s from 5 s
    leg = params.robot.leg
    gait = Gait.from_params(params.gait, start_x=0.5 * (leg.toe - leg.heel))
    res = run_closed_loop(params, params, gait, 7.0)
    ctrl = res.controller
    # before the rule, the second push's step lifted foot 2 while the gait swung foot 1: the plan had
    # no support, the Uzmp window went infinite and the run ended "diverged" at 5.66 s
    assert not res.fell, res.fall_message
    assert [s[1] for s in ctrl.reaction_steps_taken] == [1]  # the first push, from standing
    assert [s[1] for s in ctrl.reaction_steps_skipped] == [1] and 5.0 < ctrl.reaction_steps_skipped[0][
        0
    ] < 6.0
    g = ctrl.feet_grid
    assert not (~g.contact[0] & ~g.contact[1]).any()
