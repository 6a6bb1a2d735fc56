"""The sweep axis current_heading_deg, the scenario 'quadruped-current' and its operating envelope."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from aquawalk.errors import DataError, ParameterError
from aquawalk.quadruped.ceiling import current_ceilings
from aquawalk.quadruped.current_case import case_params, max_contact_slip
from aquawalk.sweep import (
    LocalPoolEngine,
    RowStore,
    build_cases,
    config_from_mapping,
    execute_case,
    load_sweep_config,
    plot_envelope,
    run_pendulum_case,
    run_sweep,
    summarize,
)
from aquawalk.sweep.case import Case
from aquawalk.sweep.rowfile import (
    COLUMNS,
    DIGEST_COLUMN,
    FILE_SCHEMAS,
    LATER_COLUMNS,
    LEGACY_FILE_SCHEMA,
    read_row_file,
)
from aquawalk.sweep.scenarios import scenario_info

ROOT = Path(__file__).resolve().parents[1]


def _quadruped(**extra: Any) -> dict[str, Any]:
    table = {
        "scenario": "quadruped-current",
        "peak_velocity_mps": [0.1, 0.2, 0.3],
        "duration_s": [1.0],
        "current_heading_deg": [0.0, 90.0],
        "walk_speed_mps": [0.1],
        "duration_after_s": 3.0,
    }
    return {"sweep": {**table, **extra}}


def _old_id(case: Case) -> str:
    """The id as it was computed before the heading existed: the hash of the other inputs."""
    old = {k: v for k, v in case.inputs().items() if k != "current_heading_deg"}
    return hashlib.sha256(json.dumps(old, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]


def test_the_heading_axis_makes_the_grid_and_is_validated() -> None:
    cfg = config_from_mapping(_quadruped())
    cases = build_cases(cfg)
    assert cfg.n_cases == 6 == len(cases) == len({c.case_id for c in cases})
    assert {c.current_heading_deg for c in cases} == {0.0, 90.0}
    assert config_from_mapping({"sweep": {}}).current_heading_deg == (0.0,)
    for table, name in (
        ({"current_heading_deg": [361.0]}, "sweep.current_heading_deg[0]"),
        ({"current_heading_deg": [0.0, -360.5]}, "sweep.current_heading_deg[1]"),
        ({"current_heading_deg": [30.0, 30.0]}, "sweep.current_heading_deg"),
        ({"current_heading_deg": []}, "sweep.current_heading_deg"),
        ({"current_heading_deg": ["north"]}, "sweep.current_heading_deg[0]"),
        ({"current_heading_deg": 90.0}, "sweep.current_heading_deg"),
    ):
        with pytest.raises(ParameterError) as info:
            config_from_mapping({"sweep": table})
        assert info.value.name == name
        assert str(info.value).startswith(name + " = ") and "\n" not in str(info.value)
    for edge in (-360.0, 360.0):
        assert config_from_mapping({"sweep": {"current_heading_deg": [edge]}}).current_heading_deg == (edge,)


def test_the_case_ids_at_heading_0_are_those_of_before_the_axis() -> None:
    configs = [load_sweep_config(f) for f in sorted((ROOT / "examples").glob("sweep*.toml"))]
    configs.append(config_from_mapping({}))
    cases = [c for cfg in configs for c in build_cases(cfg) if c.current_heading_deg == 0.0]
    assert len(cases) > 100
    for c in cases:
        assert c.case_id == _old_id(c)
        assert "current_heading_deg" not in c.hashed_inputs()
    turned = build_cases(config_from_mapping(_quadruped(current_heading_deg=[90.0])))[0]
    assert turned.hashed_inputs()["current_heading_deg"] == 90.0
    assert turned.case_id != _old_id(turned)
    # the stored sweep (sweep.json) leaves the axis out at its default: old sweeps resume
    assert "current_heading_deg" not in config_from_mapping({}).to_dict()
    assert config_from_mapping(_quadruped()).to_dict()["current_heading_deg"] == [0.0, 90.0]


OldRowFile = tuple[Any, list[Any], Path, list[dict[str, Any]], Any]


def _old_row_file(tmp_path: Path, missing: set[str]) -> OldRowFile:
    """A stored pendulum sweep of two cases whose one row file is as it was written before the
    columns ``missing`` were added, its columns, its digests over them, its generation's schema:
    (the sweep, its cases, the file, its rows, the schema)."""
    cfg = config_from_mapping(
        {"sweep": {"scenario": "pendulum", "peak_velocity_mps": [-0.1, -0.2], "duration_s": [0.5]}}
    )
    cases = build_cases(cfg)
    rows = [execute_case(run_pendulum_case, cfg.params, c) for c in cases]
    old_columns = [c for c in COLUMNS if c not in missing]
    schema = next(s for s in FILE_SCHEMAS if s.names == [*old_columns, DIGEST_COLUMN])
    old_rows = [{c: r[c] for c in old_columns} for r in rows]
    for k, r in enumerate(old_rows):
        text = json.dumps([k, len(old_rows), *(r[c] for c in old_columns)], separators=(",", ":"))
        r[DIGEST_COLUMN] = hashlib.sha256(text.encode()).hexdigest()[:32]
    store = RowStore(tmp_path / "out")
    store.prepare(cfg.to_dict(), resume=False)
    path = store.rows_dir / f"{cases[0].case_id}-2.parquet"
    pq.write_table(pa.Table.from_pylist(old_rows, schema=schema), path, write_page_checksum=True)
    return cfg, cases, path, old_rows, schema


def test_a_row_file_written_before_the_heading_column_resumes(tmp_path: Path) -> None:
    # the oldest generation: before the heading column and the ones added after it
    cfg, cases, path, _, schema = _old_row_file(tmp_path, set(LATER_COLUMNS))
    assert schema == LEGACY_FILE_SCHEMA
    table = read_row_file(path)
    assert table.schema.names == list(COLUMNS)
    assert table.column("current_heading_deg").to_pylist() == [0.0, 0.0]
    assert table.column("max_com_plan_error_m").to_pylist() == [None, None]
    assert table.column("case_id").to_pylist() == [c.case_id for c in cases]
    run = run_sweep(cfg, tmp_path / "out", LocalPoolEngine(1), resume=True)
    assert (run.cases_total, run.cases_skipped, run.cases_run, run.moved_aside) == (2, 2, 0, ())
    assert run.summary["cases_done"] == 2 and run.summary["row_files_unreadable"] == 0


def test_a_row_file_written_before_the_com_plan_column_resumes(tmp_path: Path) -> None:
    """A file of the generation with the heading but before ``max_com_plan_error_m``: checked
    over its own columns, read with that column null, its cases not run again."""
    cfg, _, path, old_rows, schema = _old_row_file(tmp_path, {"max_com_plan_error_m"})
    table = read_row_file(path)
    assert table.schema.names == list(COLUMNS)
    assert table.column("max_com_plan_error_m").to_pylist() == [None, None]
    assert table.column("current_heading_deg").to_pylist() == [0.0, 0.0]
    run = run_sweep(cfg, tmp_path / "out", LocalPoolEngine(1), resume=True)
    assert (run.cases_total, run.cases_skipped, run.cases_run, run.moved_aside) == (2, 2, 0, ())
    # a changed value in the old file is still caught by its digests
    bad = [dict(r) for r in old_rows]
    bad[1]["max_slip_m"] = 1.0
    pq.write_table(pa.Table.from_pylist(bad, schema=schema), path, write_page_checksum=True)
    with pytest.raises(DataError):
        read_row_file(path)


def test_the_biped_scenarios_refuse_a_heading() -> None:
    for scenario in ("recover", "walk", "pendulum"):
        cfg = config_from_mapping({"sweep": {"scenario": scenario, "current_heading_deg": [0.0, 90.0]}})
        check = scenario_info(scenario).check
        assert check is not None
        with pytest.raises(ParameterError) as info:
            check(cfg)
        assert info.value.name == "sweep.current_heading_deg"


@pytest.mark.parametrize(
    ("extra", "name"),
    [
        ({"strategy": ["upstream"]}, "sweep.strategy"),
        ({"planner_model": ["terrestrial"]}, "sweep.planner_model"),
        ({"thrust": [True]}, "sweep.thrust"),
        ({"mount": ["free"]}, "sweep.mount"),
        ({"added_mass_scale": [1.0, 0.5]}, "sweep.added_mass_scale"),
        ({"damping_scale": [2.0]}, "sweep.damping_scale"),
        ({"buoyancy_scale": [0.9]}, "sweep.buoyancy_scale"),
        ({"reaction": [False]}, "sweep.reaction"),
        ({"push_start_s": 2.0}, "sweep.push_start_s"),
        ({"duration_s": [0.5, 1.0]}, "sweep.duration_s"),
        ({"peak_velocity_mps": [0.1, -0.1]}, "sweep.peak_velocity_mps"),
        ({"walk_speed_mps": [0.0], "duration_after_s": 60.0}, "sweep.duration_after_s"),
        ({"walk_speed_mps": [0.1, 1.5]}, "sweep.walk_speed_mps[1]"),
    ],
)
def test_the_scenario_refuses_the_biped_axes_by_name(extra: dict[str, Any], name: str) -> None:
    cfg = config_from_mapping(_quadruped(**extra))
    check = scenario_info("quadruped-current").check
    assert check is not None
    with pytest.raises(ParameterError) as info:
        check(cfg)
    assert info.value.name == name
    assert str(info.value).startswith(name + " = ") and "\n" not in str(info.value)


def test_a_case_runs_the_quadruped_in_its_current() -> None:
    cfg = config_from_mapping(_quadruped(current_heading_deg=[90.0], walk_speed_mps=[0.0, 0.1]))
    standing, walking = build_cases(cfg)[:2]
    assert (standing.walk_speed_mps, walking.walk_speed_mps) == (0.0, 0.1)
    p = case_params(standing, cfg.params)
    assert p.robot.model == "quadruped" and p.quadruped.gait.gait == "crawl"
    assert p.current.velocity == pytest.approx((0.0, 0.1, 0.0), abs=1e-15)
    assert p.quadruped.gait.start_s == 60.0 > cfg.duration_after_s  # it never steps
    q = case_params(walking, cfg.params)
    assert q.quadruped.gait.speed == 0.1 and q.quadruped.gait.start_s == 1.0
    behind = build_cases(config_from_mapping(_quadruped(peak_velocity_mps=[-0.2], current_heading_deg=[210])))
    v = case_params(behind[0], cfg.params).current.velocity
    assert v == pytest.approx((0.2 * math.cos(math.radians(210)), 0.2 * math.sin(math.radians(210)), 0.0))


def test_the_slide_of_a_foot_counts_only_while_it_is_in_contact() -> None:
    log = {}
    for leg in ("fl", "fr", "hl", "hr"):
        log[f"{leg}_contact"] = np.ones(10)
        log[f"{leg}_foot_x"] = np.zeros(10)
        log[f"{leg}_foot_y"] = np.zeros(10)
    # fl: down, slides 3 cm in y, lifts and swings 20 cm, lands and slides 1 cm in x
    log["fl_contact"] = np.array([1, 1, 1, 0, 0, 0, 1, 1, 1, 1], dtype=float)
    log["fl_foot_y"] = np.array([0, 0.01, 0.03, 0.1, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2])
    log["fl_foot_x"] = np.array([0, 0, 0, 0.1, 0.2, 0.2, 0.2, 0.205, 0.21, 0.21])
    assert max_contact_slip(log) == pytest.approx(0.03)
    log["hr_foot_x"] = np.linspace(0.0, 0.05, 10)  # always down: a 5 cm slide
    assert max_contact_slip(log) == pytest.approx(0.05)


def _row(case: Case, fell: bool | None, error: str | None = None) -> dict[str, Any]:
    return {
        "case_id": case.case_id,
        **case.inputs(),
        "fell": fell,
        "fall_reason": "tilt" if fell else None,
        "recovered_at_s": None,
        "step_back_m": 0.0,
        "max_uzmp_error_m": None if error else 0.01,
        "max_slip_m": None if error else 0.005,
        "wall_time_s": 1.0,
        "trunk_speed_mps": None,
        "error": error,
    }


def test_the_envelope_of_a_table_of_rows() -> None:
    cfg = config_from_mapping(
        _quadruped(current_heading_deg=[0.0, 90.0, 180.0, 270.0], walk_speed_mps=[0.0, 0.1], seeds=2)
    )
    cases = build_cases(cfg)
    rows = []
    for c in cases:
        v, h = c.peak_velocity_mps, c.current_heading_deg
        if c.walk_speed_mps == 0.0:
            rows.append(_row(c, v == 0.3))  # standing: falls at 0.3 at every heading
        elif h == 0.0:
            rows.append(_row(c, False))  # head-on: survives all
        elif h == 90.0:  # 0.2 falls in seed 1 only, 0.3 survives: a hole below 0.3
            rows.append(_row(c, v == 0.2 and c.seed == 1))
        elif h == 180.0:
            rows.append(_row(c, True))  # even the weakest falls
        elif not (v == 0.2 and c.seed == 0):  # 270: one 0.2 case not run, one raised an error
            rows.append(_row(c, None, "SimulationError: x") if v == 0.3 and c.seed == 1 else _row(c, False))
    s = summarize(pd.DataFrame(rows), cfg, cases)
    got = {(e["walk_speed_mps"], e["current_heading_deg"]): e for e in s["envelope"]}
    assert list(got) == [(w, h) for w in (0.0, 0.1) for h in (0.0, 90.0, 180.0, 270.0)]
    expected = {
        (0.1, 0.0): (0.3, None),
        (0.1, 90.0): (0.1, 0.2),
        (0.1, 180.0): (None, 0.1),
        (0.1, 270.0): (0.1, None),
        **{(0.0, h): (0.2, 0.3) for h in (0.0, 90.0, 180.0, 270.0)},
    }
    for key, (held, fallen) in expected.items():
        assert (got[key]["strongest_survived_mps"], got[key]["weakest_fallen_mps"]) == (held, fallen), key
    # beside each: the standing robot's ceilings at its heading (analyze --robot quadruped --push-ceiling)
    ceilings = {
        r["heading_deg"]: r
        for r in current_ceilings(cfg.params.with_overrides(robot={"model": "quadruped"}))["push_ceiling"]
    }
    for (_, h), e in got.items():
        c = ceilings[h]
        assert (e["ceiling_slip_mps"], e["ceiling_tip_mps"], e["ceiling_tip_lean_mps"]) == (
            c["slip_mps"],
            c["tip_mps"],
            c["tip_lean_mps"],
        )
        held = e["strongest_survived_mps"]
        want = None if held is None else held / min(c["slip_mps"], c["tip_mps"])
        assert e["fraction_of_ceiling"] == want
    fig = plot_envelope(s["envelope"], cfg)
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    held = lines["walking at 0.1 m/s: strongest survived"]
    assert np.degrees(np.asarray(held.get_xdata())) == pytest.approx([0, 90, 180, 270, 0])
    assert np.asarray(held.get_ydata()) == pytest.approx([0.3, 0.1, 0.0, 0.1, 0.3])
    assert np.asarray(lines["walking at 0.1 m/s: even the weakest speed fell"].get_xdata()) == pytest.approx(
        [np.pi]
    )
    assert np.asarray(lines["standing: strongest survived"].get_ydata()) == pytest.approx([0.2] * 5)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == [line.get_label() for line in ax.get_lines()]
    assert "standing and walking" in fig.get_suptitle() and "3 s runs" in fig.get_suptitle()
    phys = lines["ceiling standing on four feet: slip or tip (analyze --push-ceiling)"]
    want = [min(ceilings[h]["slip_mps"], ceilings[h]["tip_mps"]) for h in (0.0, 90.0, 180.0, 270.0, 0.0)]
    assert np.asarray(phys.get_ydata()) == pytest.approx(want)


@pytest.mark.slow
def test_two_short_cases_through_the_sweep_runner(tmp_path: Path) -> None:
    cfg = config_from_mapping(_quadruped(peak_velocity_mps=[0.1, 1.0], current_heading_deg=[90.0]))
    run = run_sweep(cfg, tmp_path / "out", LocalPoolEngine(1))
    assert run.cases_run == 2 and run.cases_lost == 0
    rows = RowStore(tmp_path / "out").read_rows().set_index("peak_velocity_mps")
    assert rows["error"].isna().all()
    assert (rows["current_heading_deg"] == 90.0).all() and (rows["scenario"] == "quadruped-current").all()
    assert not rows.loc[0.1, "fell"] and pd.isna(rows.loc[0.1, "fall_reason"])
    assert rows.loc[1.0, "fell"] and rows.loc[1.0, "fall_reason"] == "tilt"
    assert rows.loc[0.1, "max_slip_m"] < 0.02 < rows.loc[1.0, "max_uzmp_error_m"]
    assert rows.loc[1.0, "wall_time_s"] < rows.loc[0.1, "wall_time_s"]  # the fall ends its run early
    (entry,) = run.summary["envelope"]
    assert {k: entry[k] for k in ("current_heading_deg", "walk_speed_mps", "strongest_survived_mps")} == {
        "current_heading_deg": 90.0,
        "walk_speed_mps": 0.1,
        "strongest_survived_mps": 0.1,
    }
    assert entry["weakest_fallen_mps"] == 1.0
    # 1.0 m/s across is past the standing robot's ceiling (slip or tip)
    assert min(entry["ceiling_slip_mps"], entry["ceiling_tip_mps"]) < 1.0
    assert (tmp_path / "out" / "envelope.png").read_bytes().startswith(b"\x89PNG")
    # the folder, with its envelope, resumes as a sweep's folder
    again = run_sweep(cfg, tmp_path / "out", LocalPoolEngine(1), resume=True)
    assert again.cases_skipped == 2 and again.cases_run == 0
