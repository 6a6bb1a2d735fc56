"""The balance strategies in the closed loop, on the command line and as a sweep axis."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from aquawalk.cli.experiments import STRATEGIES as CLI_STRATEGIES
from aquawalk.cli.main import main
from aquawalk.control.controller import ControllerConfig
from aquawalk.control.strategies import STRATEGIES, FootstepStrategy
from aquawalk.errors import ParameterError
from aquawalk.experiments.recover import run_recover
from aquawalk.params import Params
from aquawalk.planning.footstep_mpc import MIN_JERK_PEAK
from aquawalk.sweep.cases import build_cases
from aquawalk.sweep.config import config_from_mapping


def _one_push(peak_mps: float, start_s: float = 0.5, duration_s: float = 1.5) -> Params:
    p = Params()
    return dataclasses.replace(
        p,
        current=dataclasses.replace(
            p.current,
            pulse_start=(start_s,),
            pulse_rise=(0.3,),
            pulse_duration=(duration_s,),
            pulse_peak_x=(peak_mps,),
            pulse_peak_y=(0.0,),
            pulse_peak_z=(0.0,),
        ),
    )


def test_the_command_line_offers_exactly_the_strategies() -> None:
    assert CLI_STRATEGIES == STRATEGIES == ("paper", "flow-mpc", "footstep-mpc", "upstream", "oracle")


def test_footstep_mpc_steps_with_the_flow_inside_its_limits_in_closed_loop() -> None:
    params = _one_push(-0.2)
    res = run_recover(params, duration_s=5.0, config=ControllerConfig(strategy="footstep-mpc"))
    assert not res.run.fell
    ctrl = res.run.controller
    assert isinstance(ctrl.strategy, FootstepStrategy)
    fp = params.footstep
    steps = ctrl.reaction_steps_taken
    assert steps, "a push of -0.2 m/s on feet 0.1 m long needs a step"
    step_time_len = fp.max_foot_speed_mps * fp.swing_s / MIN_JERK_PEAK
    for _t_lift, _foot, from_x, to_x in steps:
        assert to_x < from_x  # downstream
        assert from_x - to_x <= min(step_time_len, fp.max_step_m) + 1e-9
    # the feet really went there (measured at the end of the run)
    log = res.run.log
    final = sorted((float(log["foot_1_x"][-1]), float(log["foot_2_x"][-1])))
    planned = sorted((float(ctrl.feet_grid.foot_x[0, -1]), float(ctrl.feet_grid.foot_x[1, -1])))
    for f, p in zip(final, planned, strict=True):
        assert f - ctrl.ankle_offset == pytest.approx(p - ctrl.ankle_offset, abs=0.02)


def test_recover_json_names_the_strategy(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["recover", "--duration", "1", "--out", str(tmp_path), "--json", "--strategy", "flow-mpc"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["strategy"] == "flow-mpc"


def test_a_strategy_that_needs_the_mpc_refuses_preview(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [
        "recover",
        "--duration",
        "1",
        "--out",
        str(tmp_path),
        "--strategy",
        "flow-mpc",
        "--method",
        "preview",
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "method" in err[0] and "'preview'" in err[0]


def test_strategy_is_a_sweep_axis() -> None:
    cfg = config_from_mapping(
        {"sweep": {"peak_velocity_mps": [-0.1], "duration_s": [1.0], "strategy": list(STRATEGIES)}}
    )
    cases = build_cases(cfg)
    assert [c.strategy for c in cases] == list(STRATEGIES)
    assert len({c.case_id for c in cases}) == len(STRATEGIES)
    with pytest.raises(ParameterError, match=r"sweep\.strategy\[1\]"):
        config_from_mapping({"sweep": {"strategy": ["paper", "fast"]}})


def test_ablation_strategies_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["ablation", "--strategies", "--recover-duration", "1", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["strategy"] for r in out["rows"]] == list(STRATEGIES)
    for r in out["rows"]:
        assert 0.0 <= r["uzmp_in_soles_during_pushes"] <= 1.0
    assert (tmp_path / "strategies_cop.png").stat().st_size > 0
    bad = ["ablation", "--strategies", "--sweep", str(tmp_path / "nowhere"), "--out", str(tmp_path)]
    assert main(bad) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--sweep" in err[0]
