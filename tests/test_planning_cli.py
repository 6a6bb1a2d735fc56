"""``aquawalk plan``: outputs, JSON keys, and clear errors (exit 2) for bad CSVs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from aquawalk.cli.main import main

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

KEYS = {
    "method",
    "dt_s",
    "n_samples",
    "uzmp_rms_error_m",
    "max_abs_uzmp_error_m",
    "mean_com_speed_mps",
    "max_com_speed_mps",
    "step_latency_us_median",
}


def _write(path: Path, header: str, rows: list[tuple[object, ...]]) -> Path:
    path.write_text(header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


@pytest.mark.parametrize("method", ["mpc", "mpc-constrained", "preview"])
def test_plan_default_gait(method: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--method", method, "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary) == KEYS
    assert summary["method"] == method
    frame = pd.read_csv(tmp_path / "plan.csv")
    for c in ("t,x,xd,xdd,uzmp,uzmp_ref,foot_1_x,foot_1_z,foot_2_x,foot_2_z").split(","):
        assert c in frame.columns
    assert len(frame) == summary["n_samples"]
    assert summary["max_abs_uzmp_error_m"] < 0.02
    assert (tmp_path / "plan.png").stat().st_size > 10_000


def test_plan_with_reference_and_fluid(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    t = np.round(np.arange(0.0, 8.0, 0.05), 10)
    ref = _write(tmp_path / "ref.csv", "t,uzmp_ref", [(ti, 0.03 if ti > 1 else 0.0) for ti in t])
    v = _write(tmp_path / "v.csv", "t,v", [(ti, -0.15 if 2 <= ti < 3 else 0.0) for ti in t])
    out = tmp_path / "out"
    code = main(["plan", "--zmp-ref", str(ref), "--fluid-velocity-csv", str(v), "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary) == KEYS | {"disturbances"}
    (d,) = summary["disturbances"]
    assert set(d) == {"t_start_s", "peak_fluid_velocity_mps", "uzmp_aux_ref_m"}
    assert d["t_start_s"] == pytest.approx(2.0) and d["peak_fluid_velocity_mps"] == -0.15
    frame = pd.read_csv(out / "plan.csv")
    assert {"v_fluid", "uzmp_aux", "uzmp_aux_ref"} <= set(frame.columns)
    assert frame["uzmp_ref"].iloc[-1] == pytest.approx(0.03 + d["uzmp_aux_ref_m"])
    assert frame["x"].iloc[-1] < 0.0  # moved back


@pytest.mark.parametrize(
    ("rows", "header", "message"),
    [
        ([(0.0, 0.0), (0.05, 0.0)], "t,zmp", "missing column"),
        ([(0.0, 0.0), (0.05, "nan"), (0.1, 0.0)], "t,uzmp_ref", "not a finite number"),
        ([(0.0, 0.0), (0.05, 0.0), (0.12, 0.0)], "t,uzmp_ref", "sampled every 0.05 s"),
        ([(0.0, 0.0), (0.01, 0.0), (0.02, 0.0)], "t,uzmp_ref", "sampled every 0.05 s"),
        ([(0.0, 0.0), (0.1, 0.0), (0.05, 0.0)], "t,uzmp_ref", "strictly increasing"),
        ([(0.0, 0.0)], "t,uzmp_ref", "at least 2 rows"),
    ],
)
def test_bad_reference_csv_exits_2(
    rows: list[tuple[object, ...]],
    header: str,
    message: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = _write(tmp_path / "bad.csv", header, rows)
    assert main(["plan", "--zmp-ref", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("aquawalk plan: error: ") and message in err and "bad.csv" in err
    assert err.count("\n") == 1  # one line


def test_bad_fluid_csv_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path / "v.csv", "t,v", [(0.0, 0.0), (0.2, "x"), (0.4, 0.1)])
    assert main(["plan", "--fluid-velocity-csv", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "column v, line 3: 'x' is not a number" in capsys.readouterr().err
    assert main(["plan", "--fluid-velocity-csv", str(tmp_path / "none.csv"), "--out", str(tmp_path)]) == 2
    assert "file not found" in capsys.readouterr().err
