"""The controller on the twin: walking, a push recovered with a step in the flow's direction,
fall detection, and the experiment commands' outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from _pushes import one_push
from aquawalk.cli.main import main
from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.recover import run_recover, run_recover_case
from aquawalk.experiments.walk import run_walk, steps_for_duration
from aquawalk.params import Params
from aquawalk.sweep.cases import Case

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def short_walk():  # type: ignore[no-untyped-def]
    return run_walk(Params(), duration_s=14.0, n_steps=3)


def test_a_short_walk_does_not_fall_and_advances(short_walk) -> None:  # type: ignore[no-untyped-def]
    m = short_walk.to_json_dict()
    assert m["fell"] is False and m["fall_reason"] is None
    assert m["steps_taken"] == 3
    # three swings cover two step lengths; the CoM starts over the ankles and, standing again with
    # the feet side by side, ends over them (on the boom mount the standing reference is at the
    # ankles: a rigid foot is flat only with its leg vertical)
    expected = 2 * Params().gait.step_length
    assert m["distance_m"] == pytest.approx(expected, abs=0.01)
    assert m["max_foot_slip_m"] < 0.005
    err = m["joint_rms_error"]
    assert err["Q1"] < 0.005 and err["Q2"] < 0.005  # rad (measured: about 0.002)
    assert err["L1"] < 0.001 and err["L2"] < 0.001  # m (measured: about 0.0002)
    # the Uzmp stays inside the feet the plan puts down...
    log = short_walk.run.log
    u, lo, hi = log["uzmp_true"], log["support_lower"], log["support_upper"]
    on = np.isfinite(u)
    assert np.mean((u[on] >= lo[on] - 0.005) & (u[on] <= hi[on] + 0.005)) > 0.95
    # ...but the boom mount's rigid feet roll onto a toe or a heel as the legs tilt: the support
    # really in contact (the loaded heel and toe points) is often one point, which the Uzmp misses
    assert m["uzmp_inside_support_fraction"] < 0.9


def test_walking_speed_is_the_papers(short_walk) -> None:  # type: ignore[no-untyped-def]
    # the default gait's stride: one step length per single + double support, the paper's 0.02 m/s
    g = Params().gait
    assert g.step_length / (g.single_support_s + g.double_support_s) == pytest.approx(0.02)
    # the twin's CoM moves as the plan asks: measured over the swings against the MPC's CoM
    log = short_walk.run.log
    steps = short_walk.gait.steps
    k0, k1 = np.searchsorted(log["t"], [steps[0].t_lift_s, steps[-1].t_land_s])
    dt = log["t"][k1] - log["t"][k0]
    measured = (log["x"][k1] - log["x"][k0]) / dt
    planned = (log["com_ref_x"][k1] - log["com_ref_x"][k0]) / dt
    assert measured == pytest.approx(planned, rel=0.03)
    assert 0.01 < measured < 0.03


def test_walk_fills_the_duration() -> None:
    gait = Params().gait
    n = steps_for_duration(gait, 54.0)
    cycle = gait.single_support_s + gait.double_support_s
    assert 2 * gait.settle_s + n * cycle - gait.double_support_s <= 54.0
    assert 2 * gait.settle_s + (n + 1) * cycle - gait.double_support_s > 54.0


def test_a_push_against_the_robot_is_recovered_with_a_step_back() -> None:
    res = run_recover(one_push(-0.15), duration_s=6.0)
    assert not res.run.fell
    assert len(res.disturbances) == 1
    d = res.disturbances[0]
    assert d.peak_fluid_velocity_mps < -0.1
    assert d.uzmp_aux_ref_m < -0.1
    assert d.step_back_m < -0.1  # in the flow's direction
    assert d.recovered_at_s is not None and d.recovered_at_s < 6.0
    # the CoM went back with the reference (Fig 26)
    assert res.run.log["x"][-1] < -0.1


def test_a_push_from_behind_steps_forward() -> None:
    res = run_recover(one_push(+0.15), duration_s=6.0)
    assert not res.run.fell
    assert res.disturbances[0].step_back_m > 0.1


def test_without_reaction_there_is_no_step() -> None:
    res = run_recover(one_push(-0.15), duration_s=5.0, config=ControllerConfig(reaction=False))
    assert res.disturbances and res.disturbances[0].step_back_m == 0.0
    assert np.all(res.run.log["uzmp_aux_offset"] == 0.0)


def test_a_push_far_past_the_limit_makes_the_feet_slide() -> None:
    # drag at 0.8 m/s: 18.6*0.8 + 134.4*0.64 = 101 N against a friction capacity of 0.8 * 40 N
    res = run_recover(one_push(-0.8, duration_s=3.0), duration_s=5.0, config=ControllerConfig(reaction=False))
    assert res.run.fell
    assert res.run.fall_reason == "slip"
    assert res.run.duration_s < 5.0  # the run stopped at the failure


def test_a_push_past_what_a_step_can_answer_fails_at_the_feet_not_the_reach() -> None:
    # Eq 14 at -0.8 m/s asks for a Uzmp 1.8 m behind the feet: the reference is held at the edge of
    # the support the reaction step gives; the drag (101 N) is then more than the feet can hold
    # (0.8 x 40 N): they slide (Eq 24) or a cylinder pushing against it reaches P_s A first
    res = run_recover(one_push(-0.8, duration_s=3.0), duration_s=5.0)
    assert res.run.fell
    assert res.run.fall_reason in {"slip", "force"}
    assert res.run.log["uzmp_aux_offset"].min() < -0.5  # the running Eq 14 of the window
    assert np.all(res.run.log["uzmp_ref"] >= res.run.log["support_lower"] - 1e-12)


def test_a_leg_asked_out_of_reach_is_a_workspace_failure() -> None:
    # without the clip the reference drives the CoM far behind the feet (Eq 14 at -0.4 m/s: 0.9 m);
    # a push the feet can hold (drag 29 N against 32 N of friction), so that the reach fails first
    cfg = ControllerConfig(clip_reference=False)
    res = run_recover(one_push(-0.4, duration_s=3.0), duration_s=5.0, config=cfg)
    assert res.run.fell and res.run.fall_reason == "workspace"
    assert res.run.fall_message and "leg" in res.run.fall_message


def test_sinking_is_detected() -> None:
    # a trunk heavier than the two leg cylinders can hold at 20 bar (2 x 226 N)
    true = Params().with_overrides(body={"buoyancy_factor": 1.0, "mass": 60.0})
    res = run_walk(true, believed=Params(), duration_s=4.0, n_steps=1)
    assert res.run.fell and res.run.fall_reason in {"sank", "force"}


def test_recover_case_meets_the_sweep_contract() -> None:
    case = Case(
        scenario="recover",
        peak_velocity_mps=-0.1,
        duration_s=1.0,
        added_mass_scale=1.0,
        damping_scale=1.0,
        buoyancy_scale=1.0,
        reaction=True,
        seed=0,
        duration_after_s=4.0,
        params_digest="test",
    )
    row = run_recover_case(case, Params())
    assert set(row) == {
        "fell",
        "fall_reason",
        "recovered_at_s",
        "step_back_m",
        "max_uzmp_error_m",
        "max_slip_m",
        "max_com_plan_error_m",
        "wall_time_s",
    }
    assert row["fell"] is False
    assert row["recovered_at_s"] is not None and 0.0 < row["recovered_at_s"] < 5.0
    # the boom mount's CoM follows its plan within a few centimetres, never exactly
    assert 0.0 < row["max_com_plan_error_m"] < 0.05


WALK_KEYS = {
    "fell",
    "fall_reason",
    "duration_s",
    "distance_m",
    "mean_speed_mps",
    "steps_taken",
    "max_foot_slip_m",
    "joint_rms_error",
    "uzmp_inside_support_fraction",
    "real_time_factor",
}


def test_walk_command_json_and_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["walk", "--duration", "6", "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert WALK_KEYS <= set(out)
    assert set(out["joint_rms_error"]) == {"Q1", "Q2", "L1", "L2"}
    assert out["duration_s"] == pytest.approx(6.0, abs=0.01)
    for name in (
        "log.csv",
        "summary.json",
        "fig20_com_uzmp_feet.png",
        "fig21_actuators.png",
        "fig22_fluid_velocity.png",
    ):
        assert (tmp_path / name).stat().st_size > 0


def test_recover_command_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["recover", "--duration", "3", "--out", str(tmp_path), "--json", "--no-reaction"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["fell"] is False
    d = out["disturbances"][0]
    assert set(d) == {
        "t_start_s",
        "peak_fluid_velocity_mps",
        "uzmp_aux_ref_m",
        "step_back_m",
        "recovered_at_s",
    }
    assert d["step_back_m"] == 0.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["walk", "--duration", "-1"], "--duration = -1.0: must be in (0, 3600] s"),
        (["walk", "--duration", "nan"], "--duration = nan"),
        (["walk", "--steps", "0"], "--steps = 0: must be >= 1"),
        (["recover", "--duration", "0"], "--duration = 0.0"),
    ],
)
def test_bad_experiment_arguments(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    assert main([*argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


def test_ablation_command_rows(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["ablation", "--walk-duration", "4", "--recover-duration", "3", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    seen = {(r["experiment"], r["planner_model"], r["reaction"]) for r in rows}
    assert {("walk", m, True) for m in ("full", "damping-only", "terrestrial")} <= seen
    assert ("recover", "full", False) in seen and ("recover", "terrestrial", True) in seen
    for r in rows:
        assert r["uzmp_rms_error_m"] >= 0.0 and 0.0 <= r["uzmp_inside_support_fraction"] <= 1.0
    assert json.loads((tmp_path / "summary.json").read_text())["rows"] == rows


def test_ctrl_c_keeps_what_was_simulated(tmp_path: Path, walk_startup_cpu_s: float) -> None:
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen(
        [sys.executable, "-m", "aquawalk.cli.main", "walk", "--duration", "600", "--out", str(tmp_path)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    import psutil

    # wait until the child has done its imports and set-up (measured on this machine) and
    # simulated for a second (CPU time, not wall time: a loaded machine only makes this wait longer)
    child = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    wait_s = walk_startup_cpu_s + 1.0
    while child.cpu_times().user < wait_s and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["interrupted"] is True
    assert 0.0 < summary["duration_s"] < 600.0
    rows = (tmp_path / "log.csv").read_text().splitlines()
    assert len(rows) > 10
    assert "interrupted" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["walk", "--seed", "-1"], "argument --seed: '-1': must be an integer >= 0"),
        (["walk", "--duration", "1e9", "--steps", "2"], "--duration = 1000000000.0: must be in (0, 3600] s"),
        (["identify", "rig", "--trials", "100000"], "--trials = 100000: must be an integer in [1, 1000]"),
    ],
)
def test_bad_run_sizes_are_refused_before_running(tmp_path: Path, argv: list[str], message: str) -> None:
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "aquawalk.cli.main", *argv, "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr


def test_out_must_be_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "a_file"
    f.write_text("")
    for argv in (["walk", "--duration", "1"], ["model"], ["plan"]):
        assert main([*argv, "--out", str(f)]) == 2
        assert "--out must be a folder" in capsys.readouterr().err


def test_video_is_rendered_offscreen(tmp_path: Path) -> None:
    from aquawalk.experiments.video import VideoError, render_video

    res = run_recover(Params(), duration_s=0.5)
    try:
        out = render_video(Params(), res.run.log, tmp_path / "run.mp4", fps=10)
    except VideoError as err:  # a machine without an OpenGL back-end: the error must say so
        assert "MUJOCO_GL" in str(err) and "OSMesa" in str(err)
        return
    import imageio.v2 as imageio

    frames = []
    for frame in imageio.get_reader(out, format="FFMPEG"):  # (list() would ask its infinite length)
        frames.append(frame)
    # 0.5 s at 10 frames per second: 5 written; the container's timestamps may yield one more
    assert 5 <= len(frames) <= 6
    from aquawalk.experiments.video import HEIGHT, WIDTH

    assert frames[0].shape == (HEIGHT, WIDTH, 3)
    assert frames[0].std() > 5.0  # a picture, not a blank frame


def test_a_broken_opengl_backend_is_one_clear_error() -> None:
    import os
    import subprocess
    import sys

    env = dict(os.environ, MUJOCO_GL="not-a-backend")
    r = subprocess.run(
        [sys.executable, "-m", "aquawalk.cli.main", "analyze"], env=env, capture_output=True, text=True
    )
    assert r.returncode == 2
    assert r.stderr.startswith("aquawalk: error: MUJOCO_GL = 'not-a-backend'") and "Traceback" not in r.stderr
