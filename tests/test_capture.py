"""The capture strategy (aquawalk.control.strategies.CaptureStrategy) on the free-standing twin."""

from __future__ import annotations

import types
from typing import Any

import numpy as np
import pytest

from aquawalk.control import strategies
from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.recover import max_com_plan_error, run_recover, sweep_case_params
from aquawalk.experiments.walk import run_walk
from aquawalk.params import Params

pytestmark = pytest.mark.slow

FREE = Params().with_overrides(robot={"mount": "free"})


def _push(duration_s: float, peak_mps: float) -> Params:
    case = types.SimpleNamespace(
        duration_s=duration_s, peak_velocity_mps=peak_mps, mount="free", thrust=False, push_start_s=2.5
    )
    return sweep_case_params(case, FREE)


def _moves(monkeypatch: pytest.MonkeyPatch, strategy: str, params: Params) -> tuple[list[bool], Any]:
    """Run a 10 s recovery; every commit of a step (True: a new step, False: a committed one moved)."""
    calls: list[bool] = []
    original = strategies.FootstepStrategy._commit

    def commit(self: Any, foot: int, a: float, b: float, t1: float, t2: float, new: bool) -> None:
        calls.append(new)
        original(self, foot, a, b, t1, t2, new)

    monkeypatch.setattr(strategies.FootstepStrategy, "_commit", commit)
    res = run_recover(params, duration_s=10.0, config=ControllerConfig(strategy=strategy))
    return calls, res


def test_a_committed_foothold_never_moves(monkeypatch: pytest.MonkeyPatch) -> None:
    """A 1 s push of 0.1 m/s from ahead: footstep-mpc moves a committed foothold in flight (the
    behaviour the capture strategy removes); capture steps and never moves one."""
    push = _push(1.0, -0.1)
    calls, _ = _moves(monkeypatch, "footstep-mpc", push)
    assert False in calls
    calls, res = _moves(monkeypatch, "capture", push)
    assert calls and False not in calls
    assert not res.run.fell


def test_capture_survives_pushes_the_paper_and_footstep_mpc_do_not() -> None:
    """Backward pushes on the free mount, the sweeps' shape: the paper's method falls at 0.05 m/s
    for 1 s and footstep-mpc at 0.15 m/s; capture survives 0.25 m/s for 1 s and 0.15 m/s for 2 s."""
    for strategy, duration, peak in (("paper", 1.0, -0.05), ("footstep-mpc", 1.0, -0.15)):
        res = run_recover(_push(duration, peak), duration_s=10.0, config=ControllerConfig(strategy=strategy))
        assert res.run.fell, (strategy, duration, peak)
    for duration, peak in ((1.0, -0.25), (2.0, -0.15)):
        res = run_recover(_push(duration, peak), duration_s=10.0, config=ControllerConfig(strategy="capture"))
        assert not res.run.fell, (duration, peak, res.run.fall_message)


def test_capture_survives_the_papers_pushes_and_a_steady_current_the_paper_does_not() -> None:
    """The paper's two pushes on the free mount, and a 60 s current of 0.1 m/s from ahead (arriving
    at 1 s over 0.3 s): the paper's strategy tips in both; capture stands."""
    paper = run_recover(FREE, config=ControllerConfig(strategy="paper"))
    capture = run_recover(FREE, config=ControllerConfig(strategy="capture"))
    assert paper.run.fell and not capture.run.fell
    case = types.SimpleNamespace(duration_s=61.0, peak_velocity_mps=-0.1, mount="free", thrust=False)
    steady = sweep_case_params(case, FREE)
    paper = run_recover(steady, duration_s=61.0, config=ControllerConfig(strategy="paper"))
    capture = run_recover(steady, duration_s=61.0, config=ControllerConfig(strategy="capture"))
    assert paper.run.fell and not capture.run.fell


def test_capture_walks_the_54_s_walk() -> None:
    res = run_walk(FREE, duration_s=54.0, config=ControllerConfig(strategy="capture"))
    s = res.to_json_dict()
    assert not res.run.fell and s["distance_m"] > 0.8 and s["steps_taken"] >= 14
    assert s["com_estimate_rms_error_m"] < 0.005


#: a steady 0.1 m/s current from behind, arriving at 1 s
STEADY_BEHIND = types.SimpleNamespace(
    duration_s=60.0, peak_velocity_mps=0.1, mount="free", thrust=False, push_start_s=1.0
)


def _steady(footstep: dict[str, Any], duration_s: float = 20.0) -> Any:
    params = sweep_case_params(STEADY_BEHIND, FREE.with_overrides(footstep=footstep))
    return run_recover(params, duration_s=duration_s, config=ControllerConfig(strategy="capture"))


def test_capture_steps_only_where_the_ankles_cannot_hold_a_steady_current() -> None:
    """The steady current from behind: stepping wherever the MPC proposes a step
    (``capture_trigger = "proposed"``) the downstream foot steps again and again and the robot tips
    within 10 s; stepping only where no plan without a step holds (``"needed"``) it takes at most
    two steps, early in the current's onset, and stands at 20 s."""
    proposed = _steady({"capture_trigger": "proposed"})
    assert proposed.run.fell and proposed.run.fall_reason == "tipped" and proposed.run.duration_s < 10.0
    assert len(proposed.run.controller.reaction_steps_taken) >= 3
    needed = _steady({"capture_trigger": "needed"})
    assert not needed.run.fell, needed.run.fall_message
    steps = needed.run.controller.reaction_steps_taken
    assert 1 <= len(steps) <= 2 and all(t_lift < 3.0 for t_lift, *_ in steps)


def test_with_two_capture_steps_the_upstream_foot_follows_in_a_steady_current() -> None:
    """The steady current from behind, stepping wherever the MPC proposes: with ``capture_steps =
    1`` only the downstream foot steps, again and again, and the robot tips within 10 s; with 2 the
    upstream foot steps past it (the walking step) and the robot stands split, balanced, at 20 s."""
    one = _steady({"capture_trigger": "proposed"})
    assert one.run.fell and one.run.fall_reason == "tipped" and one.run.duration_s < 10.0
    two = _steady({"capture_trigger": "proposed", "capture_steps": 2})
    assert not two.run.fell, two.run.fall_message
    log = two.run.log
    f1, f2 = float(log["foot_1_x"][-1]), float(log["foot_2_x"][-1])
    assert abs(f1 - f2) > 0.15  # a split stance along the current
    x = float(log["x"][-1])
    assert min(f1, f2) < x < max(f1, f2)  # the CoM between the feet


def test_capture_with_the_upstream_sensor_survives_a_push_it_does_not_survive_without() -> None:
    """A forward push of 0.3 m/s for 1 s (from behind): capture on the on-board sensor's flow falls;
    with ``capture_forecast = "upstream"`` (the upstream sensor's readings, 2 s ahead) it stands."""
    held = run_recover(_push(1.0, 0.3), duration_s=10.0, config=ControllerConfig(strategy="capture"))
    assert held.run.fell
    up_params = FREE.with_overrides(footstep={"capture_forecast": "upstream"})
    case = types.SimpleNamespace(
        duration_s=1.0, peak_velocity_mps=0.3, mount="free", thrust=False, push_start_s=2.5
    )
    up = run_recover(
        sweep_case_params(case, up_params), duration_s=10.0, config=ControllerConfig(strategy="capture")
    )
    assert not up.run.fell, up.run.fall_message


def test_holding_untouched_soles_keeps_the_split_stance_of_a_steady_current() -> None:
    """Stepping only where needed, a steady 0.13 m/s current from behind: with the stance ankles
    bounded by their load alone the rear foot of the split stance, touching nothing, turns on its
    ankle and the robot falls on it (a sole rolled) within 5 s; with ``[control]
    hold_untouched_soles`` that ankle holds its reference and the robot stands at 20 s. The
    paper's two pushes likewise: without it the upstream foot slides 2 cm in the second push, with
    it the robot survives both."""
    case = types.SimpleNamespace(
        duration_s=60.0, peak_velocity_mps=0.13, mount="free", thrust=False, push_start_s=1.0
    )
    needed = FREE.with_overrides(footstep={"capture_trigger": "needed"})
    hold = needed.with_overrides(control={"hold_untouched_soles": True})
    cfg = ControllerConfig(strategy="capture")
    limp = run_recover(sweep_case_params(case, needed), duration_s=20.0, config=cfg).run
    assert limp.fell and limp.fall_reason == "foot_rolled" and limp.duration_s < 5.0
    held = run_recover(sweep_case_params(case, hold), duration_s=20.0, config=cfg).run
    assert not held.fell, held.fall_message
    limp = run_recover(needed, config=cfg).run
    assert limp.fell and limp.fall_reason == "slip"
    held = run_recover(hold, config=cfg).run
    assert not held.fell, held.fall_message


def test_no_slip_iterations_stop_the_soft_contacts_creep_in_a_steady_current() -> None:
    """Standing split in a steady 0.13 m/s current from behind (stepping where needed, untouched
    soles held), the drag about 14 % of the net weight, far inside the friction cone: with
    MuJoCo's soft friction alone both feet creep, each about 0.3-0.5 mm/s between 5 and 10 s;
    with ``[robot] contact_noslip_iterations = 5`` neither moves a tenth of that (0.07 mm
    against 2.6 mm measured)."""
    case = types.SimpleNamespace(
        duration_s=60.0, peak_velocity_mps=0.13, mount="free", thrust=False, push_start_s=1.0
    )
    base = FREE.with_overrides(footstep={"capture_trigger": "needed"}, control={"hold_untouched_soles": True})
    cfg = ControllerConfig(strategy="capture")
    moved = []
    for n in (0, 5):
        params = base.with_overrides(robot={"contact_noslip_iterations": n})
        run = run_recover(sweep_case_params(case, params), duration_s=10.0, config=cfg).run
        assert not run.fell, run.fall_message
        t = run.log["t"]
        a, b = int(np.searchsorted(t, 5.0)), len(t) - 1
        moved.append(max(abs(run.log[f"foot_{i}_x"][b] - run.log[f"foot_{i}_x"][a]) for i in (1, 2)))
    soft, no_slip = moved
    assert soft > 1e-3, soft  # m
    assert no_slip < 0.1 * soft, (no_slip, soft)


def test_remeasured_stance_feet_stop_the_split_stance_pressing_a_foot_away() -> None:
    """On a twin without the contacts' creep, stepping where needed with untouched soles held, a
    +0.10 m/s push of 1.5 s from behind: the robot steps and stands split; its two stance legs
    then hold targets the floor does not agree with and press the feet apart until the front foot
    slides the 2 cm counted as a slip. With ``[control] remeasure_stance_feet`` the lighter
    foot's target follows where the encoders put it: no foot slides a tenth of the slip limit
    (1.4 mm at most, measured) and the robot survives."""
    base = _push(1.5, 0.10).with_overrides(
        robot={"contact_noslip_iterations": 5},
        footstep={"capture_trigger": "needed"},
        control={"hold_untouched_soles": True},
    )
    cfg = ControllerConfig(strategy="capture")
    pressed = run_recover(base, duration_s=10.0, config=cfg).run
    assert pressed.fell and pressed.fall_reason == "slip", pressed.fall_message
    params = base.with_overrides(control={"remeasure_stance_feet": True})
    run = run_recover(params, duration_s=10.0, config=cfg).run
    assert not run.fell, run.fall_message
    assert run.max_foot_slip_m < 0.1 * params.outcome.slip_m, run.max_foot_slip_m


def test_a_foothold_re_optimized_until_lift_off_moves_only_before(monkeypatch: pytest.MonkeyPatch) -> None:
    """``[footstep] capture_freeze = "lift-off"`` on the no-slip twin, stepping where needed with
    the stance feet remeasured, a -0.20 m/s push of 1 s (seed 1): frozen at its commit the first
    step is the 2 cm the MPC proposed while the push was still rising, a second step of 27 cm
    follows it late and the robot falls (a foot slides 2 cm: ``slip``); re-optimized until its
    foot lifts, the first step lands 15 cm back and the robot survives. Every move of a committed foothold
    comes before its lift-off."""
    base = _push(1.0, -0.20).with_overrides(
        robot={"contact_noslip_iterations": 5},
        footstep={"capture_trigger": "needed"},
        control={"hold_untouched_soles": True, "remeasure_stance_feet": True},
    )
    cfg = ControllerConfig(strategy="capture")
    frozen = run_recover(base, duration_s=10.0, config=cfg, seed=1).run
    assert frozen.fell and frozen.fall_reason == "slip", frozen.fall_message
    now: list[float] = []
    moves: list[tuple[float, float]] = []
    decide, commit = strategies.FootstepStrategy._decide, strategies.FootstepStrategy._commit

    def decided(self: Any, t: float, flow: Any, sched: Any) -> Any:
        now.append(t)
        return decide(self, t, flow, sched)

    def committed(self: Any, foot: int, a: float, b: float, t1: float, t2: float, new: bool) -> None:
        if not new:
            moves.append((now[-1], t1))
        commit(self, foot, a, b, t1, t2, new)

    monkeypatch.setattr(strategies.FootstepStrategy, "_decide", decided)
    monkeypatch.setattr(strategies.FootstepStrategy, "_commit", committed)
    params = base.with_overrides(footstep={"capture_freeze": "lift-off"})
    run = run_recover(params, duration_s=10.0, config=cfg, seed=1).run
    assert not run.fell, run.fall_message
    assert moves and all(t < t_lift for t, t_lift in moves), moves


def test_a_stance_foot_lifted_off_the_floor_is_not_loaded() -> None:
    """The no-slip twin stepping where needed, untouched soles held, stance feet remeasured,
    footholds re-optimized until lift-off; a -0.10 m/s push of 2 s (seed 0): the rear foot steps
    twice, and after its second landing the robot rocks back onto it, the front foot's switches
    opening. Loaded by the force QP at heel and toe (as a stance foot that shows no switch yet),
    that foot's hip is driven to push on a floor it does not touch and the foot moves the 2 cm
    counted as a slip (at 4.06 s). With ``[control] unload_lifted_feet`` it is loaded with
    nothing and not remeasured: it moves less than half of that and the robot survives."""
    base = _push(2.0, -0.10).with_overrides(
        robot={"contact_noslip_iterations": 5},
        footstep={"capture_trigger": "needed", "capture_freeze": "lift-off"},
        control={"hold_untouched_soles": True, "remeasure_stance_feet": True},
    )
    cfg = ControllerConfig(strategy="capture")
    loaded = run_recover(base, duration_s=10.5, config=cfg).run
    assert loaded.fell and loaded.fall_reason == "slip", loaded.fall_message
    params = base.with_overrides(control={"unload_lifted_feet": True})
    res = run_recover(params, duration_s=10.5, config=cfg)
    run = res.run
    assert len(run.controller.reaction_steps_taken) >= 2
    assert not run.fell, run.fall_message
    assert run.max_foot_slip_m < 0.5 * params.outcome.slip_m, run.max_foot_slip_m


def test_the_plan_pulled_toward_the_estimate_keeps_the_rear_sole_down() -> None:
    """The no-slip twin with examples/capture_lift_off_unload_remeasured_noslip.toml's variants, a
    +0.20 m/s push of 1 s from behind (seed 1): on its own state the plan lets the real CoM run
    4-5 cm ahead of it, the trunk pitches with the legs over the front foot, the rear foot lifts
    and its sole rolls (``foot_rolled``). With ``[control] plan_pull_time_s = 1`` the plan
    follows the estimate over a second: the robot survives with its CoM within 4 cm of the plan
    (3.0 cm measured; 4.7 cm on its own state before the fall)."""
    base = _push(1.0, 0.20).with_overrides(
        robot={"contact_noslip_iterations": 5},
        footstep={"capture_trigger": "needed", "capture_freeze": "lift-off"},
        control={"hold_untouched_soles": True, "remeasure_stance_feet": True, "unload_lifted_feet": True},
    )
    cfg = ControllerConfig(strategy="capture")
    alone = run_recover(base, duration_s=9.5, config=cfg, seed=1).run
    assert alone.fell and alone.fall_reason == "foot_rolled", alone.fall_message
    params = base.with_overrides(control={"plan_pull_time_s": 1.0})
    run = run_recover(params, duration_s=9.5, config=cfg, seed=1).run
    assert not run.fell, run.fall_message
    lead = max_com_plan_error(run.log)
    assert lead is not None and lead < 0.04, lead
