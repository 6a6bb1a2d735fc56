"""Engines give the same rows; failing cases become error rows; the summary's arithmetic."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from aquawalk.errors import ParameterError, SimulationError
from aquawalk.params import Params
from aquawalk.sweep import (
    COLUMNS,
    Case,
    DaskEngine,
    LocalPoolEngine,
    RowStore,
    build_cases,
    config_from_mapping,
    execute_case,
    register_scenario,
    run_pendulum_case,
    run_sweep,
    summarize,
)

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

SMALL = {
    "scenario": "pendulum",
    "peak_velocity_mps": [-0.05, -0.15, -0.3],
    "duration_s": [0.5, 2.0],
    "reaction": [True, False],
    "seeds": 2,
    "duration_after_s": 4.0,
}
OUTCOME = ["fell", "fall_reason", "recovered_at_s", "step_back_m", "max_uzmp_error_m", "max_slip_m", "error"]


def raise_on_one_push(case: Case, params: Params) -> dict[str, Any]:
    """A scenario for this test: the -0.15 m/s pushes raise, the others run the pendulum."""
    if case.peak_velocity_mps == -0.15:
        raise SimulationError("test scenario refuses this push", 0.25, {"peak": case.peak_velocity_mps})
    return run_pendulum_case(case, params)


def test_two_local_workers_and_a_dask_cluster_give_the_same_rows(tmp_path: Path) -> None:
    import distributed

    cfg = config_from_mapping({"sweep": SMALL})
    local = run_sweep(cfg, tmp_path / "local", LocalPoolEngine(2))
    assert local.cases_run == cfg.n_cases == 24 and local.cases_lost == 0
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        dask = run_sweep(cfg, tmp_path / "dask", DaskEngine(cluster.scheduler_address))
    assert dask.cases_run == 24
    a, b = RowStore(tmp_path / "local").read_rows(), RowStore(tmp_path / "dask").read_rows()
    assert list(a.columns) == list(COLUMNS)
    assert sorted(a["case_id"]) == sorted(c.case_id for c in build_cases(cfg))
    pd.testing.assert_frame_equal(a.drop(columns="wall_time_s"), b.drop(columns="wall_time_s"))
    assert (a["wall_time_s"] > 0).all()
    # The grid is not trivial: some cases fall and some recover.
    assert a["fell"].any() and (~a["fell"]).any()
    assert local.summary == {**dask.summary, "wall_time_s_total": local.summary["wall_time_s_total"]}


def test_a_case_that_raises_becomes_an_error_row(tmp_path: Path) -> None:
    register_scenario("test_raise_on_one_push", raise_on_one_push)
    cfg = config_from_mapping({"sweep": {**SMALL, "scenario": "test_raise_on_one_push", "seeds": 1}})
    run = run_sweep(cfg, tmp_path / "out", LocalPoolEngine(2))
    rows = RowStore(tmp_path / "out").read_rows()
    assert len(rows) == cfg.n_cases == 12 and run.cases_run == 12
    bad = rows[rows["peak_velocity_mps"] == -0.15]
    assert len(bad) == 4
    assert bad["error"].str.startswith("SimulationError: t = 0.2500 s: test scenario refuses").all()
    assert bad["fell"].isna().all() and bad["recovered_at_s"].isna().all()
    good = rows[rows["peak_velocity_mps"] != -0.15]
    assert good["error"].isna().all() and good["fell"].notna().all()
    assert run.summary["cases_failed"] == 4 and run.summary["cases_done"] == 12


def test_a_setting_that_must_fail_is_refused_before_any_case_and_is_an_error_row_inside_one(
    tmp_path: Path,
) -> None:
    cfg = config_from_mapping({"sweep": {**SMALL, "seeds": 1, "duration_s": [1.0], "reaction": [True]}})
    # the sweep file's check refuses a believed lambda above 1; set the axis past it: the
    # scenario's own check of the sweep refuses it before the first case
    cfg = dataclasses.replace(cfg, buoyancy_scale=(1.0, 1.5))
    with pytest.raises(ParameterError, match=r"sweep.buoyancy_scale = 1.5: gives a believed buoyancy"):
        run_sweep(cfg, tmp_path / "out", LocalPoolEngine(1))
    assert not (tmp_path / "out").exists()
    # a case of that setting run on its own is an error row, not an exception
    case = next(c for c in build_cases(cfg) if c.buoyancy_scale == 1.5)
    row = execute_case(run_pendulum_case, cfg.params, case)
    assert row["error"].startswith("ParameterError: sweep.buoyancy_scale = 1.5")
    assert row["fell"] is None and row["wall_time_s"] > 0


def _row(
    case: Case, *, fell: bool | None, recovered: float | None, error: str | None = None
) -> dict[str, Any]:
    return {
        "case_id": case.case_id,
        **case.inputs(),
        "fell": fell,
        "fall_reason": "x" if fell else None,
        "recovered_at_s": recovered,
        "step_back_m": 0.0,
        "max_uzmp_error_m": 0.0,
        "max_slip_m": 0.0,
        "wall_time_s": 0.01,
        "error": error,
    }


def test_summary_counts_and_max_recoverable_push_by_hand() -> None:
    cfg = config_from_mapping(
        {
            "sweep": {
                "scenario": "pendulum",
                "peak_velocity_mps": [-0.3, -0.1, -0.2],
                "duration_s": [1.0, 2.0],
                "seeds": 2,
            }
        }
    )
    cases = build_cases(cfg)
    rows = []
    for c in cases:
        if c.duration_s == 1.0:
            # -0.1 and -0.2 recover in both seeds; -0.3 falls in seed 1 only.
            ok = not (c.peak_velocity_mps == -0.3 and c.seed == 1)
            rows.append(_row(c, fell=not ok, recovered=1.0 if ok else None))
        elif c.peak_velocity_mps == -0.1 and c.seed == 0:
            rows.append(_row(c, fell=None, recovered=None, error="ValueError: boom"))
        elif c.peak_velocity_mps != -0.2:  # the -0.2 cases at 2 s are not done yet
            rows.append(_row(c, fell=False, recovered=2.0))
    s = summarize(pd.DataFrame(rows), cfg, cases)
    # 6 rows at 1 s; at 2 s: -0.1 (an error row and a success), -0.3 (two successes), -0.2 pending.
    assert s["cases_total"] == 12 and s["cases_done"] == 10 and s["cases_pending"] == 2
    assert s["cases_failed"] == 1 and s["cases_fell"] == 1
    assert s["success_rate"] == pytest.approx(8 / 9)
    # 1 s: -0.1 and -0.2 in every seed, not -0.3. 2 s: the weakest push has an error row -> none.
    assert s["max_recoverable_push_mps"] == {"1.0": -0.2, "2.0": None}


def test_every_name_of_the_sweep_package_loads() -> None:
    """The package's names load on first use (``_WHERE``): each one of ``__all__`` is there."""
    import aquawalk.sweep as sweep

    assert set(sweep._WHERE) == set(sweep.__all__)
    for name in sweep.__all__:
        assert getattr(sweep, name) is not None, name


def test_a_worker_imports_no_plotting_and_no_row_store() -> None:
    """What a worker process imports to run a closed-loop case (the case runner and the
    scenario) leaves out matplotlib, pandas and pyarrow, which only the main process needs."""
    import subprocess
    import sys

    code = (
        "import sys, aquawalk.sweep.runner, aquawalk.experiments.recover; "
        "print(sorted(m for m in ('matplotlib', 'pandas', 'pyarrow') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
