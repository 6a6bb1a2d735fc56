"""The reaction step: window rule (signed extreme over the first 0.5 s), Eq 14, stepping back."""

from __future__ import annotations

import numpy as np
import pytest

from aquawalk.hydro import UnderwaterPendulum
from aquawalk.params import Params
from aquawalk.planning.pipeline import plan_reaction
from aquawalk.planning.reaction import ReactionDetector, detect


def _pendulum() -> UnderwaterPendulum:
    return UnderwaterPendulum.from_params(Params())


def test_window_takes_the_signed_extreme_of_the_first_half_second() -> None:
    t = np.arange(0.0, 3.0, 0.01)
    v = np.zeros(t.size)
    v[(t >= 1.0) & (t < 1.1)] = 0.08  # starts the disturbance at t = 1.0 (positive)
    v[(t >= 1.2) & (t < 1.3)] = -0.15  # larger magnitude, negative, inside the window
    v[(t >= 1.55) & (t < 1.7)] = -0.4  # larger still, but after the first 0.5 s
    r = detect(t, v, _pendulum(), Params().reaction)
    assert len(r.disturbances) == 1
    d = r.disturbances[0]
    assert d.t_start_s == pytest.approx(1.0)
    assert d.peak_fluid_velocity_mps == -0.15
    assert d.uzmp_aux_ref_m == pytest.approx(float(_pendulum().uzmp_aux(-0.15)))
    assert r.uzmp_aux_ref[-1] == pytest.approx(d.uzmp_aux_ref_m)


def test_eq14_number() -> None:
    # 0.7 (18.6 + 134.4 * 0.15)(-0.15) / (4 * 9.8 * 0.7) = -0.14832 m
    det = ReactionDetector(_pendulum(), Params().reaction)
    assert det.aux(-0.15) == pytest.approx(0.7 * (18.6 + 134.4 * 0.15) * -0.15 / 27.44, rel=1e-12)
    assert det.aux(-0.15) == pytest.approx(-0.1483, abs=5e-5)


def test_below_threshold_nothing_and_rearm_gives_a_second_disturbance() -> None:
    t = np.arange(0.0, 10.0, 0.01)
    quiet = detect(t, np.full(t.size, -0.04), _pendulum(), Params().reaction)
    assert quiet.disturbances == () and np.all(quiet.uzmp_aux_ref == 0.0)
    v = np.where(t < 2.0, -0.15, 0.0) + np.where(t >= 5.0, -0.2, 0.0)
    r = detect(t, v, _pendulum(), Params().reaction)
    assert [d.t_start_s for d in r.disturbances] == pytest.approx([0.0, 5.0])
    assert [d.peak_fluid_velocity_mps for d in r.disturbances] == [-0.15, -0.2]


def test_negative_push_moves_reference_and_com_back_and_steps_back() -> None:
    t = np.arange(0.0, 8.0, 0.01)
    v = -0.15 * np.exp(-(((t - 0.3) / 0.5) ** 2))
    for method in ("mpc", "mpc-constrained", "preview"):
        plan, reaction = plan_reaction(Params(), t, v, method)
        d = reaction.disturbances[0]
        assert d.uzmp_aux_ref_m < 0
        assert plan.uzmp[-1] == pytest.approx(d.uzmp_aux_ref_m, abs=2e-3)  # the MPC tracks the new reference
        assert plan.x[-1] < -0.1  # the CoM moved back
        feet = (plan.extra["foot_1_x"][-1], plan.extra["foot_2_x"][-1])
        assert min(feet) < -0.1  # a foot stepped back
        lo, hi = plan.extra["support_lower"][-1], plan.extra["support_upper"][-1]
        assert lo <= plan.uzmp_ref[-1] <= hi


def test_positive_push_steps_forward() -> None:
    t = np.arange(0.0, 8.0, 0.01)
    plan, _ = plan_reaction(Params(), t, 0.15 * np.exp(-(((t - 0.3) / 0.5) ** 2)))
    assert plan.x[-1] > 0.1
    assert max(plan.extra["foot_1_x"][-1], plan.extra["foot_2_x"][-1]) > 0.1
