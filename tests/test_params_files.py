"""Parameter and sweep files as a user gives them: the JSON Schema, the TOML round trip through the
CLI, bounded reading (size, nesting, non-regular files, BOM) and short, plain messages."""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from aquawalk.cli.main import main
from aquawalk.errors import DataError, ParameterError, show_value
from aquawalk.params import Params, json_schema, load_params
from aquawalk.params.tomlio import MAX_TOML_BYTES, MAX_TOML_DEPTH, nesting_depth
from aquawalk.sweep import config_from_mapping, load_sweep_config


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_schema_is_valid_and_accepts_the_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["params", "--schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    validator.validate(Params().to_dict())
    validator.validate({"body": {"mass": 3}})  # a partial file: every key optional
    body = schema["$defs"]["BodyParams"]["properties"]["mass"]
    assert (
        body["unit"] == "kg"
        and (body["minimum"], body["maximum"]) == (0.01, 1e4)
        and "trunk mass" in body["description"]
    )


@pytest.mark.parametrize(
    "bad",
    [
        {"body": {"mass": -1.0}},
        {"body": {"mass": 1e9}},
        {"body": {"mas": 1.0}},
        {"bdy": {}},
        {"current": {"velocity": [0.0, 0.0]}},
        {"mpc": {"prediction_horizon": 1.5}},
        {"control": {"mpc_every_period": 1}},
    ],
)
def test_schema_rejects_what_the_model_rejects(bad: dict[str, object]) -> None:
    validator = jsonschema.Draft202012Validator(json_schema())
    assert not validator.is_valid(bad)
    with pytest.raises(ParameterError):
        Params.from_mapping(bad)


def test_defaults_check_round_trip_through_the_cli(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["params", "--defaults"]) == 0
    text = capsys.readouterr().out
    f = tmp_path / "defaults.toml"
    f.write_text(text)
    assert main(["params", "--check", str(f)]) == 0
    assert capsys.readouterr().out.strip() == f"{f}: ok"
    assert load_params(f) == Params()
    # the comments say the unit and what the key is
    assert "mass = 4.0 # kg; trunk mass m" in text


def test_a_changed_parameter_set_round_trips() -> None:
    p = Params().with_overrides(
        body={"mass": 3.25},
        current={
            "pulse_start": [1.0],
            "pulse_rise": [0.1],
            "pulse_duration": [1.0],
            "pulse_peak_x": [-0.1],
            "pulse_peak_y": [0.0],
            "pulse_peak_z": [0.0],
        },
    )
    assert Params.from_mapping(tomllib.loads(p.to_toml())) == p


def test_bad_value_gives_one_line_with_field_value_and_range(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = tmp_path / "p.toml"
    f.write_text("[body]\nmass = 1e-300\n")
    assert main(["params", "--check", str(f)]) == 2
    assert _one_error_line(capsys) == "aquawalk params: error: body.mass = 1e-300: must be in [0.01, 10000]"
    f.write_text("[current]\nvelocity = [1e300, 0, 0]\n")
    assert main(["analyze", "--params", str(f)]) == 2
    assert _one_error_line(capsys) == (
        "aquawalk analyze: error: current.velocity[0] = 1e+300: must be in [-5, 5]"
    )
    f.write_text(
        "[current]\npulse_start = [0.0]\npulse_rise = [0.1]\npulse_duration = [1.0]\n"
        "pulse_peak_x = [1e200]\npulse_peak_y = [0.0]\npulse_peak_z = [0.0]\n"
    )
    assert main(["walk", "--params", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "current.pulse_peak_x[0] = 1e+200: must be in [-5, 5]" in _one_error_line(capsys)
    f.write_text("[robot.sensor]\ncontact_threshold = 1e30\n")
    assert main(["params", "--check", str(f)]) == 2
    assert "robot.sensor.contact_threshold = 1e+30: must be in [0, 1000]" in _one_error_line(capsys)


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("[body]\nmass = " + "9" * 400 + "\n", "body.mass"),
        ("[mpc]\nprediction_horizon = " + "9" * 400 + "\n", "mpc.prediction_horizon"),
        ("[current]\nvelocity = [1e300, 0, 0]\n", "current.velocity[0]"),
        ("[body]\nmass = 1e400\n", "body.mass"),  # TOML's float overflows to inf
        ("[current]\npulse_start = [" + ", ".join(["1.0"] * 5000) + "]\n", "current.pulse_start"),
        ("[body]\nmass = '" + "x" * 100_000 + "'\n", "body.mass"),
    ],
)
def test_huge_values_are_refused_by_name_and_echoed_short(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, name: str
) -> None:
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert main(["params", "--check", str(f)]) == 2
    line = _one_error_line(capsys)
    assert line.startswith(f"aquawalk params: error: {name} = "), line
    value = line.removeprefix(f"aquawalk params: error: {name} = ").split(": must")[0]
    assert len(value) <= 80, value


def test_messages_show_plain_numbers() -> None:
    assert show_value(np.float64(0.25)) == "0.25"
    assert show_value([np.float64(1.0), np.int64(2)]) == "[1.0, 2]"
    assert show_value(np.zeros(10**6)).endswith("...]")
    assert len(show_value(list(range(10**6)))) <= 80
    assert show_value(10**400) == "an integer of 401 digits"
    err = ParameterError("body.mass", np.float64(-1.0), "must be > 0")
    assert str(err) == "body.mass = -1.0: must be > 0"


def test_deep_nesting_is_refused_before_parsing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "p.toml"
    f.write_text("[current]\nvelocity = " + "[" * 100_000 + "]" * 100_000 + "\n")
    assert main(["params", "--check", str(f)]) == 2
    line = _one_error_line(capsys)
    assert str(f) in line and "nested" in line
    f.write_text("x = " + "{a = " * 5000 + "1" + "}" * 5000 + "\n")
    with pytest.raises(DataError, match="nested"):
        load_params(f)


def test_nesting_depth_ignores_strings_and_comments() -> None:
    assert nesting_depth('a = "[[[[" # {{{{\nb = \'[[\'\nc = """\n[[[\n"""\n[t]\n') == (1, 6)
    assert nesting_depth("x = [[1, 2], [3]]\n")[0] == 2
    assert nesting_depth("[" * (MAX_TOML_DEPTH + 1))[0] == MAX_TOML_DEPTH + 1


def test_non_regular_files_are_refused_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["params", "--check", "/dev/zero"]) == 2
    assert "/dev/zero" in _one_error_line(capsys)
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    assert main(["params", "--check", str(fifo)]) == 2  # must not wait for a writer
    assert "not a regular file" in _one_error_line(capsys)
    assert main(["params", "--check", str(tmp_path)]) == 2
    assert "a folder" in _one_error_line(capsys)
    with pytest.raises(DataError, match="not a regular file"):
        load_sweep_config(fifo)


def test_a_large_file_is_refused(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_text("# " + "x" * MAX_TOML_BYTES + "\n")
    with pytest.raises(DataError, match="too large"):
        load_params(f)


def test_utf8_bom_is_accepted(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_bytes(b"\xef\xbb\xbf[body]\nmass = 3.0\n")
    assert load_params(f).body.mass == 3.0
    s = tmp_path / "s.toml"
    s.write_bytes(b'\xef\xbb\xbf[sweep]\nscenario = "pendulum"\nseeds = 2\n')
    assert load_sweep_config(s).seeds == 2


def test_believed_added_mass_and_damping_may_be_zero() -> None:
    cfg = config_from_mapping(
        {"sweep": {"scenario": "pendulum", "added_mass_scale": [0.0, 1.0], "damping_scale": [0.0]}}
    )
    assert cfg.added_mass_scale == (0.0, 1.0) and cfg.damping_scale == (0.0,)
    with pytest.raises(ParameterError) as info:
        config_from_mapping({"sweep": {"buoyancy_scale": [0.0]}})
    assert info.value.name == "sweep.buoyancy_scale[0]"


def test_a_section_declared_the_old_way_is_named_at_import() -> None:
    import dataclasses

    from aquawalk.params.base import Section, section, spec

    @dataclasses.dataclass(frozen=True)
    class Old(Section):
        SECTION = "robot.old"
        x: float = spec(1.0, doc="x", low=0.0, high=2.0)

    holder = type("Holder", (Section,), {"__annotations__": {"old": Old}, "old": spec(Old(), doc="old")})
    with pytest.raises(TypeError, match="must be declared with @section"):
        section(holder)

    @section
    class New(Section):
        SECTION = "robot.new"
        x: float = spec(1.0, unit="m", doc="x", low=0.0, high=2.0)

    with pytest.raises(ParameterError, match=r"^robot\.new\.x = 3\.0: must be in \[0, 2\]$"):
        New(x=3.0)
