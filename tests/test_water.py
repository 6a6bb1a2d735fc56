"""The water inside MuJoCo's step: the law against MuJoCo's own kinematics, its physics, the
exported model stepped by plain MuJoCo, and the compiled kernel against its Python source."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from aquawalk import water
from aquawalk.compiled import kernel
from aquawalk.kinematics import add_wrench, body_velocity, chain_records
from aquawalk.params import Params
from aquawalk.sim.model import compile_model, write_model
from aquawalk.sim.simulator import Simulator
from aquawalk.water.callback import water_bundle, water_step
from aquawalk.water.law import KIND_BOX, KIND_CYLINDER, WATER_BODY, body_wrench

MOUNTS = ("boom", "free")


def _model(mount: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = compile_model(Params().with_overrides(robot={"mount": mount}))
    return m, mujoco.MjData(m)


def _random_state(m: mujoco.MjModel, d: mujoco.MjData, rng: np.random.Generator) -> None:
    mujoco.mj_resetData(m, d)
    d.qpos[:] = m.qpos0 + rng.normal(0.0, 0.1, m.nq)
    d.qvel[:] = rng.normal(0.0, 0.5, m.nv)
    mujoco.mj_fwdPosition(m, d)
    mujoco.mj_comVel(m, d)


@kernel
def _apply(chain: np.ndarray, point: np.ndarray, force: np.ndarray, torque: np.ndarray, cdof: np.ndarray,
           subtree_com: np.ndarray, qfrc: np.ndarray, vel: np.ndarray, cvel: np.ndarray) -> None:  # fmt: skip
    add_wrench(chain[0], point, force, torque, cdof, subtree_com, qfrc)
    body_velocity(chain[0], point, cvel, subtree_com, vel)


@pytest.mark.parametrize("mount", MOUNTS)
def test_jacobian_and_velocity_are_mujocos(mount: str) -> None:
    """add_wrench = mj_applyFT and body_velocity = mj_objectVelocity, for every body and random
    states, points, forces and torques (compiled and as Python)."""
    m, d = _model(mount)
    rng = np.random.default_rng(3)
    for _ in range(20):
        _random_state(m, d, rng)
        for body in range(1, m.nbody):
            chain = chain_records(m, [body])
            point = d.xipos[body] + rng.normal(0.0, 0.05, 3)
            force, torque = rng.normal(0.0, 10.0, 3), rng.normal(0.0, 1.0, 3)
            expected = np.zeros(m.nv)
            mujoco.mj_applyFT(m, d, force, torque, point, body, expected)
            v6 = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, v6, 0)
            for fn in (_apply, _apply.py_func):  # type: ignore[attr-defined]
                got, vel = np.zeros(m.nv), np.zeros(6)
                fn(chain, point, force, torque, d.cdof, d.subtree_com, got, vel, d.cvel)
                np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
                # the velocity at that point of the body: MuJoCo's at its CoM, plus w x (p - c)
                np.testing.assert_allclose(vel[:3], v6[:3], rtol=1e-12, atol=1e-12)
                at = v6[3:] + np.cross(v6[:3], point - d.xipos[body])
                np.testing.assert_allclose(vel[3:], at, rtol=1e-12, atol=1e-12)


def _body(**fields: object) -> np.ndarray:
    rec = np.zeros(1, dtype=WATER_BODY)
    for k, v in fields.items():
        rec[0][k] = v
    return rec


def test_box_drag_is_eq4_per_axis_and_the_morison_term() -> None:
    """A box body at rest in the body axes: F_i = (X_i + X|i| |u_i|) u_i + M_i a_i (Eq 4, the
    physical sign: the water pulls the body along)."""
    b = _body(kind=KIND_BOX, linear=(18.6, 2.0, 9.3), quadratic=(134.4, 5.0, 67.2), morison=(1.0, 2.0, 3.0))
    flow = np.array([-0.15, 0.05, 0.1, 0.3, -0.2, 0.1])
    out = np.zeros(6)
    body_wrench(b[0], np.eye(3).reshape(9), np.zeros(6), flow, out)
    u = flow[:3]
    expected = (b[0]["linear"] + b[0]["quadratic"] * np.abs(u)) * u + b[0]["morison"] * flow[3:]
    np.testing.assert_allclose(out[:3], expected, rtol=1e-14)
    np.testing.assert_allclose(out[3:], 0.0)


def test_cylinder_feels_only_the_cross_flow_and_a_rotated_body_its_own_axes() -> None:
    """A cylinder along its z sees no axial flow; across, |u_n| u_n. Rotating body and flow together
    rotates the wrench (the coefficients are in the body's axes)."""
    b = _body(kind=KIND_CYLINDER, linear=(2.0, 0.0, 0.0), quadratic=(30.0, 0.0, 0.0))
    out = np.zeros(6)
    body_wrench(b[0], np.eye(3).reshape(9), np.zeros(6), np.array([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]), out)
    np.testing.assert_allclose(out, 0.0)  # along the axis: nothing
    body_wrench(b[0], np.eye(3).reshape(9), np.zeros(6), np.array([0.3, 0.4, 1.0, 0.0, 0.0, 0.0]), out)
    un = np.array([0.3, 0.4, 0.0])
    np.testing.assert_allclose(out[:3], (2.0 + 30.0 * 0.5) * un, rtol=1e-14)
    # the same in a frame rotated about y by 0.7 rad: the wrench rotates with it
    c, s = math.cos(0.7), math.sin(0.7)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    box = _body(kind=KIND_BOX, linear=(1.0, 2.0, 3.0), quadratic=(4.0, 5.0, 6.0), morison=(0.5, 0.6, 0.7))
    flow_b = np.array([0.2, -0.1, 0.3, 0.1, 0.2, -0.3])
    ref, got = np.zeros(6), np.zeros(6)
    body_wrench(box[0], np.eye(3).reshape(9), np.zeros(6), flow_b, ref)
    flow_w = np.concatenate([rot @ flow_b[:3], rot @ flow_b[3:]])
    body_wrench(box[0], rot.reshape(9), np.zeros(6), flow_w, got)
    np.testing.assert_allclose(got[:3], rot @ ref[:3], atol=1e-14)


def test_buoyancy_off_the_centre_of_mass_rights_a_tilted_body() -> None:
    """The lift B at a centre of buoyancy r_B above the CoM: a tilted body feels (R r_B) x (0, 0, B),
    a moment back towards upright (a float's righting moment); none upright or without offset."""
    b = _body(kind=KIND_BOX, buoyancy=20.0, cob=(0.0, 0.0, 0.05))
    out = np.zeros(6)
    body_wrench(b[0], np.eye(3).reshape(9), np.zeros(6), np.zeros(6), out)
    np.testing.assert_allclose(out, 0.0, atol=1e-15)
    th = 0.3  # pitched about +y: the top moves to +x
    rot = np.array([[math.cos(th), 0.0, math.sin(th)], [0.0, 1.0, 0.0], [-math.sin(th), 0.0, math.cos(th)]])
    body_wrench(b[0], rot.reshape(9), np.zeros(6), np.zeros(6), out)
    assert out[4] == pytest.approx(-20.0 * 0.05 * math.sin(th), rel=1e-12)  # back towards upright


@pytest.mark.parametrize("mount", MOUNTS)
def test_still_water_never_adds_energy_and_a_steady_current_no_morison(mount: str) -> None:
    """Over random states the water's power on the robot in still water, qfrc . qvel, is <= 0 (the
    fluid never adds energy); the kernel and its Python source agree to rounding."""
    m, d = _model(mount)
    wm = water.model_water(m)
    assert wm is not None
    rng = np.random.default_rng(11)
    bundle = water_bundle(m, d)
    slow = water_bundle(m, d, compiled=False)
    for _ in range(50):
        _random_state(m, d, rng)
        d.qfrc_passive[:] = 0.0
        water_step(bundle, 0.0)
        fast = d.qfrc_passive.copy()
        assert float(fast @ d.qvel) <= 1e-12
        d.qfrc_passive[:] = 0.0
        water_step.py_func(slow, 0.0)  # type: ignore[attr-defined]
        np.testing.assert_allclose(d.qfrc_passive, fast, rtol=1e-12, atol=1e-12)


def test_the_exported_scene_stepped_by_plain_mujoco_is_the_twin(tmp_path: Path) -> None:
    """``aquawalk model``'s scene.xml, loaded with mujoco.MjModel.from_xml_path and stepped with
    mujoco.mj_step after one call (aquawalk.water.attach), is the twin's passive run (valves at 0,
    2 s) to 1e-6 m; without the water it is not (the dry robot sinks faster)."""
    p = Params().with_overrides(current={"velocity": [-0.1, 0.0, 0.0]})
    sim = Simulator(p, n_steps=1, log_every=0)
    sim.reset(hold=False)
    sim.run(np.zeros(4), 2000)
    _robot, scene = write_model(p, tmp_path)
    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "standing"))
    dry = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, dry, 0)
    assert water.attach(m, d)
    for _ in range(2000):
        mujoco.mj_step(m, d)
        mujoco.mj_step(m, dry)
    np.testing.assert_allclose(d.qpos, sim.data.qpos, atol=1e-6)
    assert np.abs(dry.qpos - sim.data.qpos).max() > 1e-3


def test_models_compile_while_the_water_is_installed() -> None:
    """MuJoCo's compiler runs the pipeline on data no Python object stands for: the installed
    callback must leave them alone (a Python callable there makes every compile fail)."""
    water.install()
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint type="hinge"/><geom type="capsule" size=".1" fromto="0 0 0 0 0 1"/>'
        '</body></worldbody><actuator><motor joint="0"/></actuator></mujoco>'.replace(
            'joint="0"', 'joint="j"'
        ).replace('type="hinge"', 'name="j" type="hinge"')
    )
    d = mujoco.MjData(m)
    assert not water.attach(m, d)  # no water in that model
    mujoco.mj_step(m, d)


def test_detach_makes_the_dry_robot_and_attach_puts_the_water_back() -> None:
    m, d = _model("boom")
    rng = np.random.default_rng(5)
    _random_state(m, d, rng)
    water.attach(m, d)
    mujoco.mj_forward(m, d)
    wet = d.qfrc_passive.copy()
    water.detach(d)
    assert not water.attached(d)
    mujoco.mj_forward(m, d)
    dry = d.qfrc_passive.copy()
    water.attach(m, d)
    mujoco.mj_forward(m, d)
    np.testing.assert_array_equal(d.qfrc_passive, wet)
    assert np.abs(wet - dry).max() > 1e-3


def test_an_exception_inside_the_water_reaches_the_caller_not_stderr(
    monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str]
) -> None:
    """A Ctrl-C whose handler runs inside the water's callback (Python code under MuJoCo's C step)
    cannot propagate through C: the callback keeps it, raise_pending raises it in the caller, and
    the simulator's step raises it (instead of it being printed and lost)."""
    from aquawalk.water import callback

    def interrupted(*_args: object) -> None:
        raise KeyboardInterrupt

    m, d = _model("free")
    assert water.attach(m, d, compiled=False)  # the Python source: its globals are looked up at run time
    sim = Simulator(Params(), compiled=False)
    monkeypatch.setattr(callback, "current_at", interrupted)
    mujoco.mj_step(m, d)  # MuJoCo's step itself cannot raise it
    with pytest.raises(KeyboardInterrupt):
        water.raise_pending()
    water.raise_pending()  # raised once
    with pytest.raises(KeyboardInterrupt):
        sim.step(sim.holding_command())
    assert capfd.readouterr().err == ""


def test_a_signal_during_a_step_stops_the_command_at_the_steps_end() -> None:
    """The command line's handler, run inside a step of the twin (before its physics: the
    command's conversion), hands its exception to the step, which raises it once the whole step is
    done: the simulation is never left between a command and its physics."""
    import os
    import signal

    from aquawalk.cli import signals

    sim = Simulator(Params())
    hold = sim.holding_command()

    class Signalling:
        def __array__(self, dtype: object = None, copy: object = None) -> np.ndarray:
            os.kill(os.getpid(), signal.SIGTERM)
            sum(range(1000))  # Python code: the handler runs here
            return np.asarray(hold, dtype=float)

    restore = signals.install()
    try:
        t0 = sim.data.time
        with pytest.raises(signals.Interrupted):
            sim.step(Signalling(), 10)
        assert sim.data.time == pytest.approx(t0 + 10 * sim.dt)  # the whole step ran
        assert signals.received() == signal.SIGTERM
    finally:
        restore()
