"""The footstep plan, its Uzmp reference and the swing trajectories."""

from __future__ import annotations

import numpy as np

from aquawalk.params import Params
from aquawalk.planning.gait import Gait, min_jerk, swing_height_profile
from aquawalk.planning.pipeline import plan_walk


def test_default_gait_speed_and_distance() -> None:
    p = Params().gait
    gait = Gait.from_params(p)
    assert len(gait.steps) == p.n_steps
    assert gait.steps[-1].to_x == (p.n_steps - 1) * p.step_length
    cycle = p.single_support_s + p.double_support_s
    assert 0.018 <= p.step_length / cycle <= 0.022  # the paper's ~0.02 m/s
    # alternating feet, each swing landing where the next stance is
    assert [s.foot for s in gait.steps[:3]] == [1, 0, 1]


def test_reference_is_continuous_and_inside_the_support() -> None:
    gait = Gait.from_params(Params().gait)
    t = np.arange(0.0, gait.duration_s, 0.001)
    g = gait.sample(t)
    assert np.max(np.abs(np.diff(g.uzmp_ref))) < 0.001 * 0.14 / Params().gait.double_support_s + 1e-12
    assert np.all(g.uzmp_ref >= g.support_lower - 1e-12) and np.all(g.uzmp_ref <= g.support_upper + 1e-12)
    # in single support the reference is held on the stance foot's centre
    st = gait.steps[2]
    mid = (t > st.t_lift_s + 0.1) & (t < st.t_land_s - 0.1)
    stance = g.foot_right_x if st.foot == 0 else g.foot_left_x
    np.testing.assert_allclose(g.uzmp_ref[mid], stance[mid])


def test_swing_profiles_have_zero_velocity_at_the_ends() -> None:
    h = 1e-6
    for f in (min_jerk, swing_height_profile):
        for tau in (0.0, 1.0):
            d = (f(np.array([tau + h])) - f(np.array([tau - h])))[0] / (2 * h)
            assert abs(d) < 1e-5
    assert swing_height_profile(np.array([0.5]))[0] == 1.0
    assert min_jerk(np.array([1.0]))[0] == 1.0


def test_feet_within_the_leg_reach() -> None:
    """Hip at 0.7 m, leg reach 0.85 m: every foot in contact stays reachable from the planned CoM."""
    params = Params()
    plan = plan_walk(params, "mpc")
    z = params.body.com_height
    for side in ("1", "2"):
        dx = plan.extra[f"foot_{side}_x"] - plan.x
        dz = z - plan.extra[f"foot_{side}_z"]
        assert np.max(np.hypot(dx, dz)) < 0.85
