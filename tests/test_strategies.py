"""The balance strategies in the closed loop, on the command line and as a sweep axis."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _pushes import one_push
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

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow


def test_the_command_line_offers_exactly_the_strategies() -> None:
    assert (
        CLI_STRATEGIES == STRATEGIES == ("paper", "flow-mpc", "footstep-mpc", "upstream", "oracle", "capture")
    )


def test_footstep_mpc_steps_with_the_flow_inside_its_limits_in_closed_loop() -> None:
    params = one_push(-0.2)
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
    again = str(tmp_path / "again")  # a folder of no run's outputs: --out is not the error
    bad = ["ablation", "--strategies", "--sweep", str(tmp_path / "nowhere"), "--out", again]
    assert main(bad) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--sweep" in err[0]


def _rows(cells: list[tuple[str, str, float, float, int, bool, float | None, str | None]]) -> pd.DataFrame:
    """Sweep rows: (mount, strategy, push, duration, seed, fell, recovered_at_s, fall_reason)."""
    return pd.DataFrame(
        [
            {
                "mount": m,
                "strategy": s,
                "peak_velocity_mps": v,
                "duration_s": d,
                "seed": k,
                "fell": fell,
                "recovered_at_s": rec,
                "fall_reason": why,
                "max_slip_m": 0.001 * (k + 1),
                "error": None,
            }
            for m, s, v, d, k, fell, rec, why in cells
        ]
    )


def test_the_sweep_strategy_table_takes_the_strongest_push_with_every_weaker_one_in_every_seed() -> None:
    from aquawalk.sweep.strategy_table import sweep_strategy_table, sweep_table_markdown

    rows = _rows(
        [
            # paper, free, 1.5 s: -0.05 recovered in both seeds, -0.1 survived but one seed not
            # recovered, -0.2 recovered (beyond a failure: does not count), -0.3 fell
            ("free", "paper", -0.05, 1.5, 0, False, 2.0, None),
            ("free", "paper", -0.05, 1.5, 1, False, 3.0, None),
            ("free", "paper", -0.1, 1.5, 0, False, 4.0, None),
            ("free", "paper", -0.1, 1.5, 1, False, None, None),
            ("free", "paper", -0.2, 1.5, 0, False, 5.0, None),
            ("free", "paper", -0.2, 1.5, 1, False, 5.0, None),
            ("free", "paper", -0.3, 1.5, 0, True, None, "tipped"),
            ("free", "paper", -0.3, 1.5, 1, True, None, "slip"),
            # upstream on the boom: even the weakest push fell in one seed
            ("boom", "upstream", -0.05, 1.5, 0, True, None, "slip"),
            ("boom", "upstream", -0.05, 1.5, 1, False, 1.0, None),
            # paper on the boom, a grid of its own (no -0.05 m/s push there)
            ("boom", "paper", -0.2, 1.5, 0, False, 2.0, None),
            ("boom", "paper", -0.4, 1.5, 0, True, None, "slip"),
        ]
    )
    table = sweep_strategy_table(rows)
    assert [(r.mount, r.strategy) for r in table] == [
        ("boom", "paper"),
        ("boom", "upstream"),
        ("free", "paper"),
    ]
    boom_paper, up, paper = table
    assert boom_paper.max_recoverable_push_mps == {1.5: -0.2}  # the weakest of the boom's own pushes
    assert paper.max_recoverable_push_mps == {1.5: -0.05}
    assert paper.max_survived_push_mps == {1.5: -0.2}
    assert paper.falls == {"tipped": 1, "slip": 1}
    assert paper.not_recovered_not_fallen == 1
    assert paper.recovery_time_median_s == pytest.approx(4.0)  # of 2, 3, 4, 5, 5
    assert paper.max_slip_m == pytest.approx(0.002)  # of the cases that did not fall
    assert up.max_recoverable_push_mps == {1.5: None} and up.max_survived_push_mps == {1.5: None}
    md = sweep_table_markdown(table).splitlines()
    assert len(md) == 5 and "-0.05 / -0.2" in md[4] and "none / none" in md[3]


def test_the_recoverable_push_figure_has_a_panel_per_mount_and_a_line_per_strategy() -> None:
    from aquawalk.experiments.strategies import recoverable_push_figure

    def entry(mount: str, strategy: str, d: float, v: float | None) -> dict[str, object]:
        return {"mount": mount, "strategy": strategy, "duration_s": d, "max_recoverable_push_mps": v}

    boom = {"max_recoverable_push_by_model": [entry("boom", "paper", d, -0.3) for d in (0.5, 2.0)]}
    free = {
        "max_recoverable_push_by_model": [
            entry("free", s, d, v) for s, v in (("paper", None), ("oracle", -0.1)) for d in (0.5, 2.0)
        ]
    }
    fig = recoverable_push_figure([boom, free])
    axes = fig.get_axes()
    assert [a.get_title() for a in axes] == ["boom mount", "free mount"]
    labels = [
        [line.get_label() for line in a.get_lines() if not line.get_label().startswith("_")] for a in axes
    ]
    assert labels == [["paper"], ["paper", "oracle"]]
    paper_free = axes[1].get_lines()[0]
    assert list(paper_free.get_ydata()) == [0.0, 0.0]  # none recovered: drawn at 0 (with an x)
    assert list(axes[1].get_lines()[-1].get_ydata()) == [0.1, 0.1]


def test_upstream_leans_into_a_push_before_it_reaches_the_free_robot() -> None:
    """Free mount, a push of -0.1 m/s from 2.5 s (after the sensor's 2 s lead): the upstream sensor's
    forecast moves the CoM upstream before the push arrives; footstep-mpc (the flow held) cannot."""
    params = one_push(
        -0.1, start_s=2.5, duration_s=1.5, params=Params().with_overrides(robot={"mount": "free"})
    )
    ref = {}
    for strategy in ("footstep-mpc", "upstream"):
        res = run_recover(params, duration_s=2.6, config=ControllerConfig(strategy=strategy))
        assert not res.run.fell
        log = res.run.log
        k = int(np.searchsorted(log["t"], 2.45))
        ref[strategy] = float(log["com_ref_x"][k])
        assert abs(float(log["current_x"][k])) < 1e-9  # the push has not arrived
    assert ref["upstream"] - ref["footstep-mpc"] > 0.02


def test_ablation_strategies_tables_several_sweeps_counting_a_shared_case_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from aquawalk.sweep.store import COLUMNS, RowStore

    cfg = config_from_mapping(
        {"sweep": {"peak_velocity_mps": [-0.1], "duration_s": [1.0], "mount": ["free"]}}
    )
    (case,) = build_cases(cfg)
    outcome = {"fell": False, "fall_reason": None, "recovered_at_s": 2.0, "step_back_m": 0.0}
    outcome |= {"max_uzmp_error_m": 0.01, "max_slip_m": 0.001, "wall_time_s": 1.0, "error": None}
    row = {c: None for c in COLUMNS} | {"case_id": case.case_id, **case.inputs(), **outcome}
    folders = []
    for name in ("a", "b"):  # two sweeps holding the same case
        store = RowStore(tmp_path / name)
        store.prepare(cfg.to_dict(), resume=False)
        store.write_row(row)
        entry = {"duration_s": 1.0, "mount": "free", "strategy": "paper", "max_recoverable_push_mps": -0.1}
        (tmp_path / name / "summary.json").write_text(json.dumps({"max_recoverable_push_by_model": [entry]}))
        folders += ["--sweep", str(tmp_path / name)]
    out = tmp_path / "out"
    argv = ["ablation", "--strategies", "--recover-duration", "0.2", *folders, "--out", str(out), "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    (paper,) = summary["strategy_table"]
    assert paper["cases"] == 1 and paper["max_recoverable_push_mps"] == {"1.0": -0.1}
    assert (out / "recoverable_push.png").stat().st_size > 0
    # the survived push as a fraction of the free robot's one-step ceiling, and the ceiling's rows
    ceiling = {r["duration_s"]: r for r in summary["push_ceiling"]}[1.0]["one_step_mps"]
    table = (out / "strategy_table.md").read_text()
    assert f"| free | paper | ahead | -0.1 / -0.1 ({0.1 / ceiling:.0%}) |" in table
    assert f"| one step, today's limits | ahead | {ceiling:.3f} |" in table


def test_the_sweep_strategy_table_splits_the_push_directions_and_gives_the_ceilings_fraction() -> None:
    from aquawalk.sweep.strategy_table import sweep_strategy_table, sweep_table_markdown

    rows = _rows(
        [
            ("free", "capture", -0.1, 1.0, 0, False, 2.0, None),
            ("free", "capture", -0.2, 1.0, 0, True, None, "tipped"),
            ("free", "capture", 0.2, 1.0, 0, False, 2.0, None),
            ("free", "capture", 0.3, 1.0, 0, True, None, "tipped"),
        ]
    )
    table = sweep_strategy_table(rows)
    assert [(r.strategy, r.direction) for r in table] == [("capture", "backward"), ("capture", "forward")]
    back, fwd = table
    # a forward push's success does not count for the backward direction, nor the other way
    assert back.max_survived_push_mps == {1.0: -0.1} and fwd.max_survived_push_mps == {1.0: 0.2}
    row = {"duration_s": 1.0, "ankle_only_mps": 0.05, "one_step_mps": 0.4, "one_step_hardware_mps": 0.5}
    ceiling = {
        "push_ceiling": [row | {"slip_mps": 0.3}, {**row, "duration_s": None, "slip_mps": 0.3}],
        "push_ceiling_forward": [row | {"one_step_mps": 0.8, "slip_mps": 0.3}],
    }
    md = sweep_table_markdown(table, ceiling)
    assert "-0.1 / -0.1 (25%)" in md and "0.2 / 0.2 (25%)" in md
    assert "| one step, today's limits | ahead | 0.400 |" in md
