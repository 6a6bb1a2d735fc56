"""``walk --robot FILE.xml``: a user's four-legged MJCF, written here independently of the built-in
quadruped (a 12.3 kg box torso, front legs longer than the hind ones, position servos, no
keyframe), stood up from its file alone and walked under water by the same controller
(aquawalk.quadruped.user_walk; docs/quadruped.md, Your own robot)."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from aquawalk.cli.main import main
from aquawalk.params import Params
from aquawalk.quadruped.control import actuator_controls
from aquawalk.quadruped.user_walk import run_user_walk, stand_user_robot

LEG = """
      <body name="{k}_hip" pos="{x} {y} -0.03">
        <joint name="{k}_abd" type="hinge" axis="1 0 0" range="-30 30"/>
        <geom type="cylinder" size="0.03 0.025" euler="90 0 0" mass="0.4"/>
        <body name="{k}_thigh" pos="0 {yo} 0">
          <joint name="{k}_hip" type="hinge" axis="0 1 0" range="-80 80"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0 0 -{lt}" mass="0.6"/>
          <body name="{k}_shank" pos="0 0 -{lt}">
            <joint name="{k}_knee" type="hinge" axis="0 1 0" range="-140 0"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -{ls}" mass="0.25"/>
            <geom type="sphere" size="0.02" pos="0 0 -{ls}" mass="0.05"/>
            <site name="{k}_foot" pos="0 0 -{ls}"/>
          </body>
        </body>
      </body>"""
KEYS = ("lf", "rf", "lh", "rh")


def robot_xml(keys: tuple[str, ...] = KEYS, skip_actuator: str = "") -> str:
    legs, acts = "", ""
    for k in keys:
        sx, sy = (1 if k[1] == "f" else -1), (1 if k[0] == "l" else -1)
        lt, ls = (0.16, 0.19) if sx > 0 else (0.14, 0.17)
        legs += LEG.format(k=k, x=sx * 0.2, y=sy * 0.08, yo=sy * 0.035, lt=lt, ls=ls)
        for j in ("abd", "hip", "knee"):
            if f"{k}_{j}" != skip_actuator:
                acts += f'<position name="{k}_{j}" joint="{k}_{j}" kp="30"/>'
    return f"""<mujoco model="mine">
  <option timestep="0.001"/>
  <default><joint damping="0.05" armature="0.002"/></default>
  <worldbody>
    <body name="torso" pos="0 0 0.5">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.1 0.05" mass="12"/>
      <geom type="sphere" size="0.04" pos="0.2 0 0" mass="0.3"/>
      {legs}
    </body>
  </worldbody>
  <actuator>{acts}</actuator>
</mujoco>
"""


@pytest.fixture
def mine(tmp_path: Path) -> Path:
    path = tmp_path / "mine.xml"
    path.write_text(robot_xml(), encoding="utf-8")
    return path


PARAMS = Params().with_overrides(robot={"displaced_volume_m3": 0.0095})


def test_stands_from_its_file(mine: Path) -> None:
    model, data, layout, kin, nominal = stand_user_robot(mine, PARAMS)
    # the legs named by corner: fl, fr, hl, hr are the file's lf, rf, lh, rh
    names = [model.site(s).name for s in layout.sites]
    assert names == ["lf_foot", "rf_foot", "lh_foot", "rh_foot"]
    np.testing.assert_allclose(
        nominal, [[0.2, 0.115], [0.2, -0.115], [-0.2, 0.115], [-0.2, -0.115]], atol=1e-9
    )
    # level base, every foot's sphere resting on the floor (z = its radius), knees bent
    assert layout.foot_radius == pytest.approx(0.02)
    np.testing.assert_allclose(data.qpos[3:7], [1.0, 0.0, 0.0, 0.0])
    for s in layout.sites:
        assert data.site_xpos[s][2] == pytest.approx(0.02, abs=1e-6)
    for a in layout.qadr:
        assert data.qpos[a[2]] < -0.1
    # the model's kinematics: the Jacobian against central differences, the inverse round trip
    q = data.qpos[layout.qadr[0]].copy()
    h = 1e-6
    fd = np.column_stack(
        [(kin.forward(0, q + h * e) - kin.forward(0, q - h * e)) / (2 * h) for e in np.eye(3)]
    )
    np.testing.assert_allclose(kin.jacobian(0, q), fd, atol=1e-7)
    target = kin.forward(0, q + np.array([0.05, -0.1, -0.2]))
    np.testing.assert_allclose(kin.forward(0, kin.inverse(0, target)), target, atol=1e-6)


def test_position_servos_give_the_torques_asked(mine: Path) -> None:
    model, data, layout, _, _ = stand_user_robot(mine, PARAMS)
    act = np.concatenate(layout.act)
    tau = np.linspace(-2.0, 2.0, act.size)
    data.ctrl[act] = actuator_controls(model, data, act, tau)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.actuator_force[act], tau, atol=1e-9)


@pytest.mark.slow
def test_walks_under_water(mine: Path) -> None:
    run = run_user_walk(mine, PARAMS, 20.0)
    s = run.summary
    assert s["robot"] == "mine.xml"
    assert not s["fell"]
    assert s["mean_speed_mps"] == pytest.approx(0.1, rel=0.1)
    assert s["heading_error_rad"] < 0.1
    assert s["com_plan_max_error_m"] < 0.03


@pytest.mark.slow
def test_cli_walks_a_file_and_refuses_bad_ones(
    tmp_path: Path, mine: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert main(["walk", "--robot", str(mine), "--gait", "trot", "--duration", "2", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"] == "mine.xml" and summary["gait"] == "trot" and not summary["fell"]
    assert (out / "top_view.png").exists()
    capsys.readouterr()
    for name, text, words in (
        ("three.xml", robot_xml(KEYS[:3]), "walking needs four legs"),
        ("loose.xml", robot_xml(skip_actuator="rh_knee"), "'rh_knee' has 0 actuators"),
    ):
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        assert (
            main(["walk", "--robot", str(path), "--duration", "1", "--out", str(tmp_path / f"out_{name}")])
            == 2
        )
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
        assert not (tmp_path / f"out_{name}" / "summary.json").exists()
