"""``--robot FILE.xml``: a user's legged MJCF checked, its legs found and its water added
(aquawalk.quadruped.user, docs/quadruped.md, Your own robot)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import aquawalk
from aquawalk import water
from aquawalk.params import load_params
from aquawalk.quadruped import user

KEYS = ("lf", "rf", "lh", "rh")

LEG = """
      <body name="{k}_hip" pos="{x} {y} -0.03">
        <joint name="{k}_abd" type="hinge" axis="1 0 0" range="-0.5 0.5"/>
        <geom type="cylinder" size="0.03 0.025" euler="90 0 0" mass="{m_hip}"/>
        <body name="{k}_thigh" pos="0 {yo} 0">
          <joint name="{k}_hip" type="hinge" axis="0 1 0" range="-1.5 1.5"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0 0 -{lt}" mass="0.6"/>
          <body name="{k}_shank" pos="0 0 -{lt}">
            <joint name="{k}_knee" type="hinge" axis="0 1 0" range="-2.5 0"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -{ls}" mass="0.25"/>
            <geom type="sphere" size="0.02" pos="0 0 -{ls}" mass="0.05"/>
            <site name="{k}_{foot}" pos="0 0 -{ls}"/>
          </body>
        </body>
      </body>"""


def robot_xml(
    *, free: bool = True, actuators: str | None = None, foot: str = "foot", short_leg: bool = False
) -> str:
    """An independent quadruped (not the built-in one's masses or legs): a 12.3 kg box torso with a
    nose sphere, front legs longer than the hind ones."""
    legs = ""
    for k in KEYS:
        sx, sy = (1 if k[1] == "f" else -1), (1 if k[0] == "l" else -1)
        lt, ls = (0.16, 0.19) if sx > 0 else (0.14, 0.17)
        legs += LEG.format(k=k, x=sx * 0.2, y=sy * 0.08, yo=sy * 0.035, lt=lt, ls=ls, foot=foot, m_hip=0.4)
    if short_leg:  # the front left foot on the thigh: two joints from the base
        legs = legs.replace('<site name="lf_foot" pos="0 0 -0.19"/>', "")
        legs = legs.replace(
            '<body name="lf_shank"', '<site name="lf_foot" pos="0 0 -0.16"/>\n          <body name="lf_shank"'
        )
    if actuators is None:
        actuators = "".join(
            f'<position name="{k}_{j}" joint="{k}_{j}" kp="30"/>'
            for k in KEYS
            for j in ("abd", "hip", "knee")
        )
    fj = '<freejoint name="root"/>' if free else ""
    return f"""<mujoco model="mine">
  <option timestep="0.001"/>
  <worldbody>
    <body name="torso" pos="0 0 1.0">
      {fj}
      <geom type="box" size="0.2 0.1 0.05" mass="12"/>
      <geom type="sphere" size="0.04" pos="0.2 0 0" mass="0.3"/>
      {legs}
    </body>
  </worldbody>
  <actuator>{actuators}</actuator>
</mujoco>
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def run_model(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(Path(aquawalk.__file__).parents[1])}  # this aquawalk
    return subprocess.run(
        [sys.executable, "-m", "aquawalk", "model", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=60,
        env=env,
    )


def dry_mass_and_geom_volume(path: Path) -> tuple[float, float]:
    m = mujoco.MjModel.from_xml_path(str(path))
    mass = float(m.body_mass.sum())
    volume = 0.0
    for g in range(m.ngeom):
        t, s = m.geom_type[g], m.geom_size[g]
        if t == mujoco.mjtGeom.mjGEOM_BOX:
            volume += 8 * s[0] * s[1] * s[2]
        elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
            volume += 4 / 3 * np.pi * s[0] ** 3
        elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
            volume += np.pi * s[0] ** 2 * 2 * s[1]
        elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
            volume += np.pi * s[0] ** 2 * 2 * s[1] + 4 / 3 * np.pi * s[0] ** 3
    return mass, volume


@pytest.mark.parametrize("displaced", [None, 0.0095])
def test_watered_model_net_weight_legs_and_sinking(tmp_path: Path, displaced: float | None) -> None:
    path = write(tmp_path, "mine.xml", robot_xml())
    params = load_params(None)
    if displaced is not None:
        params = params.with_overrides(robot={"displaced_volume_m3": displaced})
    rho, g = params.fluid.density, params.fluid.gravity
    mass, geom_volume = dry_mass_and_geom_volume(path)
    volume = displaced if displaced is not None else geom_volume

    robot, xml = user.watered_xml(path, params)
    assert robot.base == "torso"
    assert [leg.foot for leg in robot.legs] == [f"{k}_foot" for k in KEYS]
    for leg, k in zip(robot.legs, KEYS, strict=True):
        assert leg.joints == (f"{k}_abd", f"{k}_hip", f"{k}_knee")

    m = mujoco.MjModel.from_xml_string(xml)
    w = water.read_water(m)
    assert w is not None and len(w.names) == m.nbody - 1
    net = float(np.sum(m.body_mass * g * (1.0 - m.body_gravcomp)))
    expected = (mass - rho * volume) * g
    assert expected > 0.0  # it sinks
    assert net == pytest.approx(expected, rel=0.01)
    lift = float(w.bodies["buoyancy"].sum())
    assert lift == pytest.approx(rho * volume * g, rel=1e-5)  # MuJoCo writes 6 significant digits

    # passive sinking from rest, the water attached: the centre of mass falls at net / (m + m')
    added = float(m.body_mass.sum()) - mass
    assert added > 0.0
    d = mujoco.MjData(m)
    assert water.attach(m, d)
    for _ in range(20):
        mujoco.mj_step(m, d)
    water.raise_pending()
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    a = -float(d.subtree_linvel[1][2]) / d.time  # the mean acceleration over the first 20 ms
    assert a == pytest.approx(expected / (mass + added), rel=0.03)
    assert a < 0.5 * g  # the water matters: far from a fall in air


def test_cli_writes_the_watered_model(tmp_path: Path) -> None:
    path = write(tmp_path, "mine.xml", robot_xml())
    out = tmp_path / "out"
    r = run_model("--robot", str(path), "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    m = mujoco.MjModel.from_xml_path(str(out / "robot.xml"))
    w = water.read_water(m)
    assert w is not None and "torso" in w.names and "lf_shank" in w.names


def test_feet_named_in_params(tmp_path: Path) -> None:
    path = write(tmp_path, "mine.xml", robot_xml(foot="toe"))
    params = load_params(None).with_overrides(robot={"feet": [f"{k}_toe" for k in KEYS]})
    robot = user.load(path, params)
    assert [leg.foot for leg in robot.legs] == [f"{k}_toe" for k in KEYS]
    with pytest.raises(user.RobotModelError, match="no site's name ends in 'foot'"):
        user.load(path, load_params(None))


BAD = {
    "no_base": (dict(free=False), "no floating base"),
    "foot_missing": (dict(foot="toe"), "foot 'rf_paw' (robot.feet) not found"),
    "short_leg": (dict(short_leg=True), "the leg of foot 'lf_foot' has 2 joint(s) (lf_abd, lf_hip)"),
    "site_actuator": (
        dict(actuators='<motor name="push" site="lf_foot"/>'),
        "actuator 'push' is on no joint (its transmission is a site)",
    ),
    "missing_target": (
        dict(actuators='<motor name="ghost" joint="lf_elbow"/>'),
        "actuator 'ghost' is on no joint (its target is joint 'lf_elbow', which the model does not have)",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_model_one_line_exit_2(tmp_path: Path, case: str) -> None:
    kwargs, message = BAD[case]
    path = write(tmp_path, f"{case}.xml", robot_xml(**kwargs))  # type: ignore[arg-type]
    args = ["--robot", str(path), "--out", str(tmp_path / "out")]
    if case == "foot_missing":
        (tmp_path / "p.toml").write_text('[robot]\nfeet = ["lf_toe", "rf_paw"]\n')
        args += ["--params", str(tmp_path / "p.toml")]
    r = run_model(*args, cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert message in lines[0]
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()  # nothing written


@pytest.mark.parametrize(
    ("text", "message"),
    [(None, "no such file"), ("<mujoco><worldbody><bogus/></worldbody></mujoco>", "not a valid MJCF")],
)
def test_unreadable_file_one_line_exit_2(tmp_path: Path, text: str | None, message: str) -> None:
    path = tmp_path / "robot.xml"
    if text is not None:
        path.write_text(text)
    r = run_model("--robot", str(path), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], r.stderr
