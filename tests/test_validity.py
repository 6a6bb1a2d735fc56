"""One definition of valid: ``params --check`` refuses what ``walk`` refuses, naming the key to change."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from aquawalk.cli.main import main
from aquawalk.errors import ParameterError
from aquawalk.params import Params, changed_fields
from aquawalk.planning.factory import make_planner
from aquawalk.robot import check_fluid_sensor
from aquawalk.validity import check_params

#: Files that pass every field's own range but not the cross-section checks, with the key named.
REFUSED: list[tuple[str, str]] = [
    ("[robot]\nheight = 0.6\n", "robot.height"),  # trunk top under the CoM
    ("[body]\ncom_height = 0.4\n", "body.com_height"),  # standing leg shorter than robot.leg.min_length
    ("[body]\ncom_height = 0.95\n[robot]\nheight = 1.2\n", "body.com_height"),  # longer than max_length
    ("[robot]\nhip_offset_z = 0.3\n", "body.com_height"),  # the hip moved: leg length out of range
    ("[robot]\nhip_spacing = 0.01\n", "robot.hip_spacing"),  # legs overlap
    ("[robot.leg]\nheel = 0.0\ntoe = 0.0\n", "robot.leg.toe"),  # a foot of no length
    ("[body]\nmass = 0.01\n", "body.mass"),  # the MPC is unstable for this body
    ("[body]\nbuoyancy_factor = 0.01\n", "body.buoyancy_factor"),  # ... and for this one
    ("[mpc]\ndt = 0.02\nterminal_weight = 0.0\n", "mpc"),  # unstable for the paper's body: [mpc] named
    ("[control]\nperiod_s = 0.05\n[mpc]\ndt = 0.02\n", "control.period_s"),  # slower than the planner
    ("[robot.sensor]\nsphere_diameter = 0.005\n", "robot.sensor.sphere_diameter"),  # sensor unstable
    ("[robot.sensor]\ncontact_threshold = 30.0\n", "robot.sensor.contact_threshold"),  # never closes
    # wrong in two ways (an unstable MPC, contact switches that never close): both name the first
    # that walk meets, the MPC of its controller
    (
        "[body]\nbuoyancy_factor = 1e-06\n[robot.boom]\nbuoyancy_factor = 1e-06\n"
        "[robot.leg]\nbuoyancy_factor = 1e-06\n",
        "body.buoyancy_factor",
    ),
]


@pytest.mark.parametrize(("text", "name"), REFUSED, ids=[n for _, n in REFUSED])
def test_check_refuses_what_walk_refuses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, name: str
) -> None:
    f = tmp_path / "p.toml"
    f.write_text(text)
    Params.from_mapping(tomllib.loads(text))  # each key is within its own range
    assert main(["params", "--check", str(f)]) == 2
    check = capsys.readouterr().err.strip().splitlines()
    assert len(check) == 1 and check[0].startswith(f"aquawalk params: error: {name} = "), check
    assert main(["walk", "--params", str(f), "--duration", "1", "--out", str(tmp_path / "out")]) == 2
    walk = capsys.readouterr().err.strip().splitlines()
    assert walk == [check[0].replace("aquawalk params:", "aquawalk walk:", 1)]


def test_horizons_beyond_what_a_check_builds_quickly_are_refused_by_both(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = tmp_path / "p.toml"
    f.write_text("[mpc]\nprediction_horizon = 2000\ncontrol_horizon = 2000\n")
    assert main(["params", "--check", str(f)]) == 2
    check = capsys.readouterr().err.strip().splitlines()
    assert check == ["aquawalk params: error: mpc.prediction_horizon = 2000: must be in [2, 500]"]
    assert main(["walk", "--params", str(f), "--duration", "1", "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [check[0].replace("params:", "walk:", 1)]
    # the longest horizons allowed are checked (the seven planners built) and pass
    f.write_text("[mpc]\nprediction_horizon = 500\ncontrol_horizon = 500\n")
    assert main(["params", "--check", str(f)]) == 0


def test_the_defaults_and_the_examples_pass() -> None:
    check_params(Params())
    examples = Path(__file__).parent.parent / "examples"
    for f in sorted(examples.glob("*.toml")):
        if "sweep" not in f.name:
            assert main(["params", "--check", str(f)]) == 0, f


def test_an_unstable_mpc_names_the_changed_body_keys() -> None:
    p = Params().with_overrides(body={"mass": 0.01, "linear_damping": 30.0})
    assert changed_fields(p, ["body.mass", "body.linear_damping", "body.friction"]) == [
        "body.mass",
        "body.linear_damping",
    ]
    with pytest.raises(ParameterError) as info:
        make_planner(p, "mpc")
    assert info.value.name == "body.mass"
    assert "body.linear_damping" in str(info.value) and "spectral radius" in str(info.value)


def test_the_fluid_sensor_limit_is_the_integrator_s() -> None:
    """The sensor check follows from semi-implicit Euler: a 10x larger step refuses the defaults' sphere
    only when its damping x step / mass passes the limit."""
    p = Params()
    check_fluid_sensor(p, 0.001)
    small = p.with_overrides(robot={"sensor": {"sphere_diameter": 0.02}})  # mass 6.3e-3 kg
    check_fluid_sensor(small, 0.001)  # 0.5 N s/m x 1 ms / 6.3 g = 0.08
    with pytest.raises(ParameterError, match=r"robot\.sensor\.sphere_diameter"):
        check_fluid_sensor(small, 0.02)  # x 20 = 1.6 > 1
