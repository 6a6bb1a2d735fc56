"""The gait grid, built swing by swing, equals the plan sampled on the whole grid, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aquawalk.control.reference import GaitGrid
from aquawalk.params import Params
from aquawalk.planning.gait import LEFT, RIGHT, Footstep, Gait

ARRAYS = ("t", "uzmp_ref", "support_lower", "support_upper", "foot_x", "foot_z", "contact",
          "foot_vx", "foot_vz", "foot_ax", "foot_az")  # fmt: skip
DT, MARGIN = 0.004, 10.0


def sampled(gait: Gait, dt: float, margin_s: float) -> dict[str, np.ndarray]:
    """The grid as it was built before: Gait.sample on every grid time (cost: swings x samples)."""
    n = int(np.ceil((gait.duration_s + margin_s) / dt)) + 3
    t = np.arange(n) * dt
    s = gait.sample(t)
    fx = np.vstack([s.foot_left_x, s.foot_right_x]).astype(float)
    fz = np.vstack([s.foot_left_z, s.foot_right_z]).astype(float)
    vx, vz = np.gradient(fx, dt, axis=1), np.gradient(fz, dt, axis=1)
    return {
        "t": t,
        "uzmp_ref": np.asarray(s.uzmp_ref, dtype=float),
        "support_lower": s.support_lower,
        "support_upper": s.support_upper,
        "foot_x": fx,
        "foot_z": fz,
        "contact": np.vstack([s.left_contact, s.right_contact]),
        "foot_vx": vx,
        "foot_vz": vz,
        "foot_ax": np.gradient(vx, dt, axis=1),
        "foot_az": np.gradient(vz, dt, axis=1),
    }


def assert_same(grid: GaitGrid, want: dict[str, np.ndarray]) -> None:
    assert grid.n == want["t"].size
    for name in ARRAYS:
        got = getattr(grid, name)
        assert got.shape == want[name].shape, name
        assert np.array_equal(got, want[name]), f"{name}: max diff {np.max(np.abs(got - want[name]))}"


def _walk(n_steps: int) -> Gait:
    return Gait.from_params(dataclasses.replace(Params().gait, n_steps=n_steps), start_x=0.05)


@pytest.mark.parametrize("n_steps", [1, 2, 8, 120])
def test_the_grid_of_a_walk_is_the_sampled_plan(n_steps: int) -> None:
    gait = _walk(n_steps)
    assert_same(GaitGrid(gait, DT, MARGIN), sampled(gait, DT, MARGIN))


def test_a_standing_grid_is_the_sampled_plan() -> None:
    gait = Gait.standing(Params().gait, 12.0, x=0.02)
    assert_same(GaitGrid(gait, DT, MARGIN), sampled(gait, DT, MARGIN))


def test_reaction_steps_added_in_place_equal_a_grid_of_the_new_plan() -> None:
    base = _walk(8)
    grid = GaitGrid(base, DT, MARGIN)
    original = {name: getattr(grid, name).copy() for name in ARRAYS}
    mid = base.steps[3]
    # a reaction in the middle of the walk (between two swings of the other foot), then a step
    # after the plan's end that makes the plan, and the grid, longer
    extra1 = (Footstep(1 - mid.foot, 0.3, 0.25, mid.t_land_s + 0.05, mid.t_land_s + 0.45),)
    extra2 = (Footstep(LEFT, 0.45, 0.40, base.duration_s + 5.0, base.duration_s + 5.5),)
    copy = grid.copy()
    copy.add_steps(extra1)
    assert_same(copy, sampled(base.with_steps(extra1), DT, MARGIN))
    copy.add_steps(extra2)
    assert copy.n > grid.n
    assert_same(copy, sampled(base.with_steps(extra1).with_steps(extra2), DT, MARGIN))
    for name in ARRAYS:  # the copy is independent: the base grid is unchanged
        assert np.array_equal(getattr(grid, name), original[name])


def test_reaction_steps_of_a_standing_robot_equal_a_grid_of_the_new_plan() -> None:
    stand = Gait.standing(Params().gait, 12.0)
    grid = GaitGrid(stand, DT, MARGIN)
    steps = (Footstep(RIGHT, 0.0, -0.12, 1.7, 2.1), Footstep(LEFT, 0.0, -0.2, 6.3, 6.7))
    for s in steps:
        grid.add_steps((s,))
    assert_same(grid, sampled(stand.with_steps(steps[:1]).with_steps(steps[1:]), DT, MARGIN))


def test_a_swing_after_an_added_step_of_its_foot_starts_where_that_foot_landed() -> None:
    """A reaction step of a foot before the walk's next swing of that foot: that swing starts at
    the reaction's landing (the foot's reference continuous at its lift-off), lands on the walk's
    own foothold; the other foot's swings are the walk's."""
    base = _walk(8)
    nxt = base.steps[2]  # a swing whose foot has swung before
    before = base.steps[0] if base.steps[0].foot == nxt.foot else base.steps[1]
    assert before.foot == nxt.foot and before.t_land_s < nxt.t_lift_s
    back = before.to_x - 0.12
    extra = Footstep(nxt.foot, before.to_x, back, before.t_land_s + 0.05, before.t_land_s + 0.3)
    gait = base.with_steps((extra,))
    moved = [s for s in gait.steps if s.foot == nxt.foot and s.t_lift_s == nxt.t_lift_s]
    assert len(moved) == 1
    assert moved[0].from_x == back and moved[0].to_x == nxt.to_x
    others = [s for s in gait.steps if s.foot != nxt.foot]
    assert others == [s for s in base.steps if s.foot != nxt.foot]
    dt = 1e-3
    t = np.arange(extra.t_land_s, nxt.t_lift_s + 0.2, dt)
    s = gait.sample(t)
    fx = s.foot_left_x if nxt.foot == LEFT else s.foot_right_x
    # a minimum-jerk swing moves at most 1.875 l / T a second; a jump would be the whole step
    peak = 1.875 * abs(nxt.to_x - back) / (nxt.t_land_s - nxt.t_lift_s)
    assert np.max(np.abs(np.diff(fx))) < peak * dt * 1.01
    assert fx[0] == back
