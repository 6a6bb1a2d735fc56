"""The CLI: JSON keys, exit codes and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from aquawalk.cli.main import main

ANALYZE_KEYS = {
    "slip_velocity_limit_mps",
    "uzmp_velocity_gain_s",
    "uzmp_acceleration_gain_s2",
    "effective_gravity_mps2",
    "pendulum_rate_per_s",
    "froude_walk_limit_mps",
    "uzmp_aux_m",
}


def test_analyze_json_keys_and_values(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert ANALYZE_KEYS <= set(out)
    assert out["uzmp_aux_m"] is None
    assert out["slip_velocity_limit_mps"] == pytest.approx(0.3408, abs=1e-4)
    assert out["uzmp_velocity_gain_s"] < 0 and out["uzmp_acceleration_gain_s2"] < 0
    assert out["pendulum_rate_per_s"] == pytest.approx((out["effective_gravity_mps2"] / 0.7) ** 0.5)


def test_analyze_with_fluid_velocity(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--json", "--fluid-velocity", "-0.15"]) == 0
    assert json.loads(capsys.readouterr().out)["uzmp_aux_m"] == pytest.approx(-0.14832, abs=1e-5)


def test_analyze_table_has_units(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze"]) == 0
    text = capsys.readouterr().out
    assert "m/s" in text and "slip velocity limit" in text


def test_bad_params_exit_2_with_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[body]\nbuoyancy_factor = -0.2\n")
    r = subprocess.run(
        [sys.executable, "-m", "aquawalk.cli.main", "analyze", "--params", str(bad)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert r.stderr.strip() == "aquawalk analyze: error: body.buoyancy_factor = -0.2: must be in (0, 1]"
    assert "Traceback" not in r.stderr


def test_params_defaults_parse_back(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["params", "--defaults"]) == 0
    data = tomllib.loads(capsys.readouterr().out)
    assert data["body"]["added_mass"] == 4.2
    assert data["mpc"]["prediction_horizon"] == 90


def test_params_check(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = tmp_path / "good.toml"
    good.write_text("[fluid]\ndensity = 1025.0\n")
    assert main(["params", "--check", str(good)]) == 0
    bad = tmp_path / "bad.toml"
    bad.write_text("[mpc]\nprediction_horizon = 10\n")
    assert main(["params", "--check", str(bad)]) == 2
    assert "mpc.control_horizon = 20: must be <= mpc.prediction_horizon (10)" in capsys.readouterr().err


def test_non_finite_fluid_velocity_is_rejected(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--fluid-velocity", "nan"]) == 2
    assert "--fluid-velocity" in capsys.readouterr().err


def test_demo_writes_report(tmp_path: Path) -> None:
    assert main(["demo", "--out", str(tmp_path), "--no-video"]) == 0
    html = (tmp_path / "index.html").read_text()
    assert "Analysis" in html and "analysis.png" in html
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["analysis"]["slip_velocity_limit_mps"] == pytest.approx(0.3408, abs=1e-4)
    assert "Balance strategies" in html
    assert [r["strategy"] for r in summary["strategies"]] == [
        "paper",
        "flow-mpc",
        "footstep-mpc",
        "upstream",
        "oracle",
    ]


def test_binary_parameter_file_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "p.toml"
    f.write_bytes(b"\xff\xfe\x00\x01")
    assert main(["params", "--check", str(f)]) == 2
    assert "not a UTF-8 text file" in capsys.readouterr().err


def test_controller_period_is_whole_physics_steps(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "p.toml"
    f.write_text("[control]\nperiod_s = 0.0025\n")
    assert main(["params", "--check", str(f)]) == 2
    assert (
        "control.period_s = 0.0025: must be a whole number of 0.001 s physics steps"
        in capsys.readouterr().err
    )
    f.write_text("[control]\nperiod_s = 0.005\n")
    assert main(["params", "--check", str(f)]) == 0


def test_fluid_velocity_out_of_range(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--fluid-velocity", "1e308"]) == 2
    assert "--fluid-velocity = 1e+308: must be in [-10, 10] m/s" in capsys.readouterr().err
