"""The sweep axes walk_speed_mps and thrust, and the scenario 'walk' (the fastest walk without a slide)."""

from __future__ import annotations

from typing import Any

import pandas as pd
import pytest

from aquawalk.errors import ParameterError
from aquawalk.experiments.recover import check_recover_sweep, sweep_case_params
from aquawalk.experiments.walk_sweep import check_walk_sweep, run_walk_case
from aquawalk.params import Params
from aquawalk.sweep import build_cases, config_from_mapping
from aquawalk.sweep.case import Case
from aquawalk.sweep.pendulum import check_pendulum_sweep
from aquawalk.sweep.scenarios import OUTCOME_COLUMNS
from aquawalk.sweep.summary import summarize


def _walks(**extra: Any) -> dict[str, Any]:
    table = {
        "scenario": "walk",
        "peak_velocity_mps": [0.0],
        "duration_s": [1.0],
        "walk_speed_mps": [0.2, 0.4, 0.3],
        "thrust": [False, True],
    }
    return {"sweep": {**table, **extra}}


def test_walk_speed_and_thrust_axes_make_the_grid() -> None:
    cfg = config_from_mapping(_walks())
    cases = build_cases(cfg)
    assert cfg.n_cases == 6 == len(cases) == len({c.case_id for c in cases})
    assert {(c.walk_speed_mps, c.thrust) for c in cases} == {
        (v, t) for v in (0.2, 0.3, 0.4) for t in (False, True)
    }
    # unnamed: standing, and the parameters' [thrust] enabled
    default = config_from_mapping({"sweep": {}})
    assert default.walk_speed_mps == (0.0,) and default.thrust == (Params().thrust.enabled,)
    for table, name in (
        ({"walk_speed_mps": [-0.1]}, "sweep.walk_speed_mps[0]"),
        ({"walk_speed_mps": [2.5]}, "sweep.walk_speed_mps[0]"),
        ({"walk_speed_mps": [0.2, 0.2]}, "sweep.walk_speed_mps"),
        ({"thrust": ["on"]}, "sweep.thrust[0]"),
    ):
        with pytest.raises(ParameterError) as info:
            config_from_mapping({"sweep": table})
        assert info.value.name == name


def test_each_scenario_refuses_the_axes_it_cannot_run() -> None:
    with pytest.raises(ParameterError) as info:
        check_walk_sweep(config_from_mapping(_walks(walk_speed_mps=[0.0, 0.3])))
    assert info.value.name == "sweep.walk_speed_mps[0]"
    with pytest.raises(ParameterError) as info:
        check_recover_sweep(config_from_mapping({"sweep": {"walk_speed_mps": [0.3]}}))
    assert info.value.name == "sweep.walk_speed_mps"
    with pytest.raises(ParameterError) as info:
        check_pendulum_sweep(config_from_mapping({"sweep": {"scenario": "pendulum", "thrust": [True]}}))
    assert info.value.name == "sweep.thrust"


def test_a_case_gets_its_push_mount_and_thrust() -> None:
    case = build_cases(config_from_mapping(_walks(peak_velocity_mps=[-0.2], mount=["free"])))[1]
    assert case.thrust
    p = sweep_case_params(case, Params())
    assert p.thrust.enabled and p.robot.mount == "free"
    assert p.current.pulse_peak_x == (-0.2,) and p.current.pulse_duration == (1.0,)
    off = sweep_case_params(build_cases(config_from_mapping(_walks()))[0], Params())
    assert not off.thrust.enabled and off.robot.mount == "boom"


def _row(case: Case, fell: bool, reason: str | None = None) -> dict[str, Any]:
    return {
        "case_id": case.case_id,
        **case.inputs(),
        "fell": fell,
        "fall_reason": reason,
        "recovered_at_s": None,
        "step_back_m": 0.0,
        "max_uzmp_error_m": 0.0,
        "max_slip_m": 0.0,
        "wall_time_s": 0.01,
        "trunk_speed_mps": None if fell else 0.9 * case.walk_speed_mps,
        "error": None,
    }


def test_fastest_walk_without_slide_by_hand() -> None:
    cfg = config_from_mapping(_walks(seeds=2))
    cases = build_cases(cfg)
    rows = []
    for c in cases:
        if not c.thrust:  # 0.2 walks; 0.3 slides in seed 1; 0.4 slides
            slid = c.walk_speed_mps == 0.4 or (c.walk_speed_mps == 0.3 and c.seed == 1)
            rows.append(_row(c, slid, "slip" if slid else None))
        elif c.walk_speed_mps < 0.4:
            rows.append(_row(c, False))
        else:  # with thrust, 0.4 stops out of reach
            rows.append(_row(c, True, "workspace"))
    s = summarize(pd.DataFrame(rows), cfg, cases)
    assert s["fastest_walk_without_slide_mps"] == {"false": 0.2, "true": 0.3}
    assert s["walk_falls"] == {
        "false": {"0.3": {"slip": 1}, "0.4": {"slip": 2}},
        "true": {"0.4": {"workspace": 2}},
    }
    assert s["success_rate"] == pytest.approx(7 / 12)  # a walk succeeds by not falling
    assert s["fastest_trunk_speed_mps"] == pytest.approx({"false": 0.27, "true": 0.27})
    by = {e["thrust"]: e for e in s["fastest_walk_by_setting"]}
    assert (
        by[False]["fastest_walk_without_slide_mps"] == 0.2
        and by[True]["fastest_walk_without_slide_mps"] == 0.3
    )
    assert by[True]["fastest_trunk_speed_mps"] == pytest.approx(0.27)


def test_a_walk_case_on_the_twin_has_the_contract_columns() -> None:
    base = Params().with_overrides(body={"friction": 0.3})
    cfg = config_from_mapping(_walks(walk_speed_mps=[0.12], thrust=[False], duration_after_s=4.0))
    (case,) = build_cases(cfg)
    out = run_walk_case(case, base)
    assert set(out) == set(OUTCOME_COLUMNS) | {"trunk_speed_mps"}
    assert 0.0 < out["trunk_speed_mps"] <= 0.12
    assert out["fell"] is False and out["recovered_at_s"] is None
    assert 0.0 <= out["max_slip_m"] < 0.25 * base.outcome.slip_m
