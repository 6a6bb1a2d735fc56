"""The quadruped standing in pushes of water from any heading (``recover --robot quadruped``;
docs/quadruped.md, Pushes): the pushes turned to a heading, the robot leaning into a side push
and coming back, a push it cannot stand felling it (or the recovery proves nothing), and the
command's refusals."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from aquawalk.cli.main import main
from aquawalk.errors import ParameterError
from aquawalk.params import Params
from aquawalk.quadruped.ceiling import current_ceilings
from aquawalk.quadruped.control import QuadrupedController, whole_robot
from aquawalk.quadruped.gait import GaitPlan
from aquawalk.quadruped.model import standing_model
from aquawalk.quadruped.recover import pushes_toward, run_quadruped_recover
from aquawalk.water.callback import body_wrenches, model_water, water_state

QUAD = Params().with_overrides(robot={"model": "quadruped"})


def _one_push(peak_x: float, peak_y: float, start: float = 0.5) -> Params:
    return QUAD.with_overrides(
        current={
            "pulse_start": [start],
            "pulse_rise": [0.3],
            "pulse_duration": [1.5],
            "pulse_peak_x": [peak_x],
            "pulse_peak_y": [peak_y],
            "pulse_peak_z": [0.0],
        }
    )


def test_pushes_are_the_papers_unless_given_and_turn_to_a_heading() -> None:
    paper = pushes_toward(QUAD, None).current
    assert paper.pulse_peak_x == (-0.15, -0.2) and paper.pulse_peak_y == (0.0, 0.0)
    side = pushes_toward(QUAD, 90.0).current
    assert side.pulse_peak_x == (0.0, 0.0)
    assert side.pulse_peak_y == pytest.approx((0.15, 0.2))
    assert side.pulse_start == paper.pulse_start and side.pulse_duration == paper.pulse_duration
    diagonal = pushes_toward(_one_push(0.3, 0.4), 225.0).current
    assert diagonal.pulse_peak_x[0] == pytest.approx(-0.5 / math.sqrt(2.0))
    assert diagonal.pulse_peak_y[0] == pytest.approx(-0.5 / math.sqrt(2.0))
    with pytest.raises(ParameterError, match="push-heading-deg"):
        pushes_toward(QUAD, math.nan)


@pytest.mark.slow
def test_a_side_push_is_leaned_into_and_recovered_from() -> None:
    run, summary = run_quadruped_recover(_one_push(0.0, 0.2), 5.0)
    log = run.log
    t = log["t"]
    assert not summary["fell"] and summary["recovered_all"]
    (push,) = summary["disturbances"]
    assert push["heading_deg"] == pytest.approx(90.0)
    # the water as the run saw it: across, none along x
    assert np.max(log["current_y"]) == pytest.approx(0.2, rel=1e-6)
    assert np.max(np.abs(log["current_x"])) == 0.0
    # leaned upstream (toward -y) by the push's end, from where it stood when it began
    k0, k1 = np.searchsorted(t, 0.5), np.searchsorted(t, 1.9)
    assert log["com_y"][k1] < log["com_y"][k0] - 0.005
    # recovered after the push had passed, back where it stood
    assert push["recovered_at_s"] >= push["t_end_s"] == pytest.approx(2.0)
    assert push["recovery_s"] == pytest.approx(push["recovered_at_s"] - 2.0)
    assert abs(log["com_y"][-1] - log["com_y"][k0]) < 0.005
    # set against the steady ceiling toward the same heading
    row = current_ceilings(QUAD, (90.0,))["push_ceiling"][0]
    assert push["steady_ceiling_mps"] == pytest.approx(min(row["slip_mps"], row["tip_mps"]))
    assert push["fraction_of_steady_ceiling"] == pytest.approx(0.2 / push["steady_ceiling_mps"])


@pytest.mark.slow
def test_a_push_beyond_its_reach_fells_it_and_is_not_recovered() -> None:
    _, summary = run_quadruped_recover(_one_push(0.0, 2.0), 3.0)
    assert summary["fell"]
    assert not summary["recovered_all"]
    assert summary["disturbances"][0]["recovered_at_s"] is None


# ---------------------------------------------------------------------------------- the CLI
@pytest.mark.slow
def test_cli_recover_quadruped_writes_its_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    argv = ["recover", "--robot", "quadruped", "--push-heading-deg", "0", "--duration", "2"]
    argv += ["--out", str(out)]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"] == "quadruped" and summary["push_heading_deg"] == 0.0
    # the paper's first push (the second, at 5 s, comes after the run), turned to flow along +x
    assert [d["heading_deg"] for d in summary["disturbances"]] == [0.0]
    assert [d["peak_velocity_mps"] for d in summary["disturbances"]] == [[0.15, 0.0]]
    for name in ("log.csv", "top_view.png", "recover.png"):
        assert (out / name).stat().st_size > 1000
    assert "push at 0.0 s: 0.150 m/s toward 0 deg" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--push-heading-deg", "90"], "--push-heading-deg"),
        (["--robot", "quadruped", "--push-heading-deg", "nan"], "--push-heading-deg"),
        (["--robot", "quadruped", "--strategy", "capture"], "--strategy"),
        (["--robot", "quadruped", "--no-reaction"], "--no-reaction"),
        (["--robot", "quadruped", "--planner-model", "terrestrial"], "--planner-model"),
        (["--robot", "quadruped", "--log-format", "parquet"], "--log-format"),
        (["--robot", "quadruped", "--method", "preview"], "--method"),
    ],
)
def test_cli_recover_refuses_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], names: str
) -> None:
    assert main(["recover", "--out", str(tmp_path / "x"), "--duration", "1", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and names in err[0], err
    assert not (tmp_path / "x" / "summary.json").exists()


# ---------------------------------------------------------------------- the flow's acceleration
def test_the_whole_robots_morison_mass_is_the_waters_force_per_unit_flow_acceleration() -> None:
    model, data = standing_model(QUAD)
    robot = whole_robot(model, data, QUAD)
    head = water_state(data)
    n = model_water(model).bodies.size  # type: ignore[union-attr]
    for axis in range(2):
        head["given"] = 1.0  # the flow as set here, not the model's current
        head["velocity"] = 0.0
        head["acceleration"] = np.eye(3)[axis]
        data.qvel[:] = 0.0  # at rest: no drag, only the Morison term
        mujoco.mj_forward(model, data)
        force = float(body_wrenches(data, n)[:, axis].sum())
        assert force == pytest.approx(float(robot.morison_xy[axis]), rel=1e-9)
        assert force > 10.0  # the trunk's rho V alone is several kg


@pytest.mark.parametrize("axis", [0, 1])
def test_the_feet_meet_the_morison_force_of_an_accelerating_flow(axis: int) -> None:
    totals = {}
    for ff in (False, True):
        # ideal sensors: the flow's acceleration as set here reaches the controller unfiltered
        gait = {"flow_acceleration_feedforward": ff}
        params = QUAD.with_overrides(quadruped={"gait": gait, "sensor": {"ideal": True}})
        model, data = standing_model(params)
        head = water_state(data)
        head["given"] = 1.0
        head["velocity"] = 0.0
        head["acceleration"] = 0.3 * np.eye(3)[axis]  # m/s^2: within the feet's friction
        mujoco.mj_forward(model, data)
        ctl = QuadrupedController(model, data, params, GaitPlan(params, 10.0))
        ctl.step(0.0)
        totals[ff] = ctl.forces.sum(axis=0)
    morison = float(whole_robot(*standing_model(QUAD), QUAD).morison_xy[axis])
    # the feet push against the water's force, M a_f, on top of what they gave without it
    assert totals[True][axis] - totals[False][axis] == pytest.approx(-0.3 * morison, rel=0.02)
    assert totals[True][2] == pytest.approx(totals[False][2], rel=0.02)
