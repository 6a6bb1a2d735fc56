"""The [sweep] table: defaults, rejection of bad files by name, stable case ids."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from aquawalk.cli.main import main
from aquawalk.errors import DataError, ParameterError
from aquawalk.params import Params
from aquawalk.sweep import DEFAULTS, build_cases, config_from_mapping, load_sweep_config


def test_defaults_are_the_documented_grid() -> None:
    cfg = config_from_mapping({})
    assert cfg.peak_velocity_mps == tuple(DEFAULTS["peak_velocity_mps"])
    assert cfg.duration_s == (0.5, 1.0, 2.0)
    assert cfg.reaction == (True,)
    assert cfg.seeds == 1 and cfg.duration_after_s == 8.0 and cfg.scenario == "recover"
    assert cfg.n_cases == 5 * 3
    assert len(build_cases(cfg)) == cfg.n_cases


def test_grid_is_cartesian_with_seeds() -> None:
    cfg = config_from_mapping(
        {
            "sweep": {
                "peak_velocity_mps": [-0.1, -0.2],
                "duration_s": [1],
                "reaction": [True, False],
                "seeds": 3,
            }
        }
    )
    cases = build_cases(cfg)
    assert len(cases) == 2 * 1 * 2 * 3
    assert len({c.case_id for c in cases}) == len(cases)
    assert {c.seed for c in cases} == {0, 1, 2}
    assert all(isinstance(c.duration_s, float) for c in cases)


@pytest.mark.parametrize(
    ("table", "name"),
    [
        ({"peak_velocity": [-0.1]}, "sweep.peak_velocity"),  # unknown key
        ({"duration_s": []}, "sweep.duration_s"),  # empty axis
        ({"reaction": []}, "sweep.reaction"),
        ({"duration_s": 1.0}, "sweep.duration_s"),  # a scalar where a list is due
        ({"peak_velocity_mps": ["fast"]}, "sweep.peak_velocity_mps[0]"),
        ({"reaction": [1]}, "sweep.reaction[0]"),
        ({"seeds": 1.5}, "sweep.seeds"),
        ({"seeds": [1]}, "sweep.seeds"),
        ({"seeds": 0}, "sweep.seeds"),
        ({"duration_after_s": [8.0]}, "sweep.duration_after_s"),
        ({"duration_after_s": -1.0}, "sweep.duration_after_s"),
        ({"duration_s": [0.0]}, "sweep.duration_s[0]"),
        ({"damping_scale": [1.0, True]}, "sweep.damping_scale[1]"),
        ({"added_mass_scale": [1.0, 1.0]}, "sweep.added_mass_scale"),  # duplicate
        ({"scenario": "swim"}, "sweep.scenario"),
        ({"buoyancy_scale": [1.0, 2.0]}, "sweep.buoyancy_scale[1]"),  # believed lambda 1.4 > 1
        ({"duration_s": [1e9]}, "sweep.duration_s[0]"),  # no run of 30 years
        ({"peak_velocity_mps": [1e300]}, "sweep.peak_velocity_mps[0]"),
        ({"duration_after_s": 1e9}, "sweep.duration_after_s"),
        ({"seeds": 1_000_000_000}, "sweep.seeds"),
        (
            {
                "seeds": 1000,
                "peak_velocity_mps": [-0.1 * k for k in range(1, 51)],
                "duration_s": [1.0, 2.0, 3.0],
            },
            "sweep",
        ),
    ],
)
def test_bad_sweep_tables_are_rejected_by_name(table: dict[str, object], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        config_from_mapping({"sweep": table})
    assert info.value.name == name
    assert str(info.value).startswith(name + " = ")


def test_unknown_table_and_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(ParameterError) as info:
        config_from_mapping({"grid": {}})
    assert info.value.name == "grid"
    with pytest.raises(DataError, match="cannot read sweep file"):
        load_sweep_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep\n")
    with pytest.raises(DataError, match="invalid TOML"):
        load_sweep_config(bad)


def test_params_file_is_relative_to_the_sweep_file(tmp_path: Path) -> None:
    (tmp_path / "robot.toml").write_text("[body]\nmass = 3.0\n")
    (tmp_path / "s.toml").write_text('[sweep]\nscenario = "pendulum"\nparams = "robot.toml"\n')
    cfg = load_sweep_config(tmp_path / "s.toml")
    assert cfg.params.body.mass == 3.0
    assert cfg.params_digest != config_from_mapping({}).params_digest
    # A bad value inside the parameter file is still named by its own key.
    (tmp_path / "robot.toml").write_text("[body]\nmass = -1.0\n")
    with pytest.raises(ParameterError) as info:
        load_sweep_config(tmp_path / "s.toml")
    assert info.value.name == "body.mass"


def test_cli_rejects_a_bad_config_with_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "s.toml"
    cfg.write_text('[sweep]\nscenario = "pendulum"\nduration_s = []\n')
    assert main(["sweep", "--config", str(cfg), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "sweep.duration_s = []" in err and "non-empty" in err
    assert not (tmp_path / "out").exists()


def test_case_id_is_a_hash_of_the_inputs() -> None:
    cfg = config_from_mapping(
        {"sweep": {"scenario": "pendulum", "peak_velocity_mps": [-0.1], "duration_s": [1.0]}}
    )
    (case,) = build_cases(cfg)
    # the inputs of before the current's heading: the heading (0 here) is not hashed
    old = {k: v for k, v in case.inputs().items() if k != "current_heading_deg"}
    text = json.dumps(old, sort_keys=True, separators=(",", ":"))
    assert case.case_id == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert case.inputs()["params_digest"] == cfg.params_digest
    other = build_cases(
        config_from_mapping(
            {"sweep": {"scenario": "pendulum", "peak_velocity_mps": [-0.1], "duration_s": [1.5]}}
        )
    )[0]
    assert other.case_id != case.case_id
    heavier = Params().with_overrides(body={"mass": 5.0})
    moved = build_cases(type(cfg)(**{**cfg.__dict__, "params": heavier}))[0]
    assert moved.case_id != case.case_id


def test_case_id_is_the_same_in_another_process() -> None:
    code = (
        "from aquawalk.sweep import build_cases, config_from_mapping\n"
        "cfg = config_from_mapping({'sweep': {'scenario': 'pendulum', 'seeds': 2}})\n"
        "print(' '.join(c.case_id for c in build_cases(cfg)))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONHASHSEED": "123"},
    ).stdout.split()
    here = [
        c.case_id for c in build_cases(config_from_mapping({"sweep": {"scenario": "pendulum", "seeds": 2}}))
    ]
    assert out == here


def test_mount_and_planner_model_axes() -> None:
    cfg = config_from_mapping(
        {
            "sweep": {
                "peak_velocity_mps": [-0.1],
                "duration_s": [1.0],
                "mount": ["boom", "free"],
                "planner_model": ["full", "terrestrial"],
            }
        }
    )
    assert cfg.n_cases == 4 and len(build_cases(cfg)) == 4
    assert {(c.mount, c.planner_model) for c in build_cases(cfg)} == {
        ("boom", "full"),
        ("boom", "terrestrial"),
        ("free", "full"),
        ("free", "terrestrial"),
    }
    assert len({c.case_id for c in build_cases(cfg)}) == 4
    # unnamed, the mount is the parameters' own
    assert config_from_mapping({"sweep": {}}).mount == ("boom",)
    with pytest.raises(ParameterError) as info:
        config_from_mapping({"sweep": {"mount": ["rig"]}})
    assert info.value.name == "sweep.mount[0]"
    with pytest.raises(ParameterError):
        config_from_mapping({"sweep": {"planner_model": []}})


def test_the_push_start_is_a_sweep_key_that_changes_the_case_ids_only_when_set() -> None:
    from aquawalk.experiments.recover import SWEEP_PUSH_START_S

    base = config_from_mapping({"sweep": {"peak_velocity_mps": [-0.1], "duration_s": [0.5]}})
    same = config_from_mapping(
        {"sweep": {"peak_velocity_mps": [-0.1], "duration_s": [0.5], "push_start_s": 1.0}}
    )
    later = config_from_mapping(
        {"sweep": {"peak_velocity_mps": [-0.1], "duration_s": [0.5], "push_start_s": 2.5}}
    )
    assert base.push_start_s == SWEEP_PUSH_START_S == 1.0
    assert [c.case_id for c in build_cases(base)] == [c.case_id for c in build_cases(same)]
    (case,) = build_cases(later)
    assert case.push_start_s == 2.5
    assert case.case_id != build_cases(base)[0].case_id
    assert "push_start_s" not in base.to_dict() and later.to_dict()["push_start_s"] == 2.5
    with pytest.raises(ParameterError, match=r"sweep\.push_start_s"):
        config_from_mapping({"sweep": {"push_start_s": -1.0}})


def test_the_example_sweep_files_load() -> None:
    files = sorted((Path(__file__).parents[1] / "examples").glob("sweep*.toml"))
    assert len(files) >= 5
    for f in files:
        cfg = load_sweep_config(f)
        assert cfg.n_cases == len(build_cases(cfg)) > 0
    free = load_sweep_config(Path(__file__).parents[1] / "examples" / "sweep_strategies_free.toml")
    assert free.mount == ("free",) and free.push_start_s == 2.5
