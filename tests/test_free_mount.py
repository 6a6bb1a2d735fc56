"""The free mount: pitch free, actuated ankles, flat soles, the measured centre of pressure."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from aquawalk import water
from aquawalk.analysis import analyze
from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.recover import run_recover
from aquawalk.experiments.runner import RunLog, run_closed_loop
from aquawalk.experiments.walk import gait_start_x
from aquawalk.interface import TELEMETRY_LAYOUT, Telemetry
from aquawalk.params import Params
from aquawalk.planning.gait import Gait
from aquawalk.robot import net_weight_n, trunk_box_height, trunk_pitch_hydrodynamics
from aquawalk.sim.model import FREE_ACTUATORS, FREE_JOINT_NAMES, compile_model
from aquawalk.sim.simulator import Simulator

FREE = Params().with_overrides(robot={"mount": "free"})


def _stand(params: Params, duration_s: float, config: ControllerConfig | None = None) -> RunLog:
    gait = Gait.standing(params.gait, duration_s, x=gait_start_x(params))
    run = run_closed_loop(params, params, gait, duration_s, config)
    assert not run.fell, run.fall_message
    return run.log


def test_the_free_model_has_pitch_ankles_and_the_boom_models_masses() -> None:
    m = compile_model(FREE)
    names = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt))
    assert names == FREE_JOINT_NAMES
    acts = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, j) for j in range(m.nu))
    assert acts == FREE_ACTUATORS
    pitch = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "pitch")
    hydro = trunk_pitch_hydrodynamics(FREE)
    # strip theory on the 0.2 x 0.4 m box: J' = (4.2 * 0.16 + 4.2 * 0.04) / 12
    assert hydro.added_inertia_kgm2 == pytest.approx(4.2 * 0.2 / 12)
    assert m.dof_armature[m.jnt_dofadr[pitch]] == pytest.approx(hydro.added_inertia_kgm2)
    trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk")
    h, length = trunk_box_height(FREE), FREE.robot.trunk_length
    rigid = FREE.body.mass * (length * length + h * h) / 12.0  # a box's pitch inertia about its CoM
    assert m.body_inertia[trunk][1] == pytest.approx(rigid) == pytest.approx(4 * 0.2 / 12)
    # the sole plates come out of the rods: the same net weight and apparent mass as the boom mount
    boom = compile_model(Params())
    net = (m.body_mass * (1 - m.body_gravcomp)).sum()
    # (gravcomp is written with 9 significant digits)
    assert net == pytest.approx((boom.body_mass * (1 - boom.body_gravcomp)).sum(), rel=1e-9)
    assert net * 9.8 == pytest.approx(net_weight_n(FREE), rel=1e-9)
    assert m.body_mass.sum() == pytest.approx(boom.body_mass.sum(), rel=1e-12)


def test_limp_robot_tips_at_the_underwater_pendulum_rate() -> None:
    """Hips and ankles limp (no torque), leg cylinders holding: the robot falls over its soles.

    The trunk's centre of mass sits on the hip axis, so with limp hips gravity gives the trunk no
    pitching moment: it stays level while the legs fall, and the fall is the robot's lean. Its
    growth rate is the underwater pendulum's (``analyze``'s ``pendulum_rate_per_s`` = 2.19 1/s)
    slowed by the water's damping: Eq 6 linearized with X_u gives s^2 + (X_u/(m+m')) s - w^2 = 0,
    s = 1.33 1/s = 0.61 w; the legs' mass and drag (not in the trunk-only pendulum) slow it a little
    more. Measured 0.65 w: asserted within [0.5, 0.8] w.
    """
    sim = Simulator(FREE, n_steps=1, log_every=0, copy_readings=False)
    m = sim.model
    for name in ("Q1", "Q2", "ankle1", "ankle2"):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        m.actuator_gainprm[j, 0] = 0.0
        m.actuator_biasprm[j, :] = 0.0
    u = sim.holding_command()
    sim.reset({"xd": 0.005})
    sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in ("leg1_toe", "leg2_toe")]
    limit = FREE.outcome.pitch_limit_rad
    t, x, lean = [], [], []
    for _ in range(3000):
        sim.step(u, 4)
        ankle = float(np.mean(sim.data.site_xpos[sites, 0])) - FREE.robot.leg.toe
        t.append(sim.time)
        x.append(float(sim.data.qpos[0]) - ankle)
        # the runner's lean: the hip's angle from the vertical over the middle of the soles
        mid = ankle + 0.5 * (FREE.robot.leg.toe - FREE.robot.leg.heel)
        lean.append(math.atan2(float(sim.data.qpos[0]) - mid, float(sim.data.qpos[1])))
        if abs(lean[-1]) > limit:
            break
    assert abs(lean[-1]) > limit, "the limp robot did not tip"
    assert abs(float(sim.data.qpos[2])) < 1e-6  # the trunk stayed level: the fall is the lean
    xa, ta = np.array(x), np.array(t)
    sel = (xa > 0.005) & (xa < 0.05)
    rate = float(np.polyfit(ta[sel], np.log(xa[sel]), 1)[0])
    w = analyze(FREE, None).pendulum_rate_per_s
    assert 0.5 * w < rate < 0.8 * w
    # and the time to tip: the linear fall x = (v0 / s) sinh(s t) to the lean limit, within 30 %
    x_lim = FREE.body.com_height * math.sin(limit) + 0.5 * (FREE.robot.leg.toe - FREE.robot.leg.heel)
    predicted = math.asinh(x_lim * rate / 0.005) / rate
    assert t[-1] == pytest.approx(predicted, rel=0.3)


def test_measured_cop_is_the_contact_forces_cop() -> None:
    log = _stand(FREE, 2.0)
    measured, contact = log["cop_x"], log["cop_contact_x"]
    on = np.isfinite(measured) & np.isfinite(contact)
    assert on.mean() > 0.9
    # load cells (noise 0.05 N each against 40 N) at the heel and toe points: within 1 mm
    assert np.abs(measured[on] - contact[on]).max() < 1e-3
    # and it really moves: not a constant that matches trivially
    assert np.ptp(contact[on]) > 2e-3


def test_cop_moves_downstream_by_the_moment_balance_in_a_steady_current() -> None:
    """Standing in a steady -0.03 m/s current (Eq 24's limit: 0.34 m/s) the measured CoP moves with
    the flow by sum(F_i z_i) / N: each body's fluid force times its height over the net normal
    force (static moment balance about the floor), from the model's own forces."""
    # a small current: the paper's planner has no fluid term, so the CoM stays where it stands and
    # the whole shift is the CoP's (12 mm here; at -0.05 m/s, 25 mm, the CoP needed is at the heel's
    # edge and the robot tips back, docs/control.md)
    cfg = ControllerConfig(reaction=False, strategy="paper")
    still = _stand(FREE, 4.0, cfg)
    flow = FREE.with_overrides(current={"velocity": [-0.03, 0.0, 0.0]})
    gait = Gait.standing(flow.gait, 4.0, x=gait_start_x(flow))
    run = run_closed_loop(flow, flow, gait, 4.0, cfg)
    assert not run.fell
    # the plant's own forces at the end of the run: fluid force on every body at its height
    sim = Simulator(flow, n_steps=1, log_every=0)
    sim.reset()
    moment = 0.0
    # rebuild the final state in a fresh simulator and evaluate the fluid forces there
    d = sim.data
    log = run.log
    fin = {n: float(log[n][-1]) for n in ("x", "z", "Q1", "Q2", "L1", "L2", "pitch", "ankle1", "ankle2")}
    sim.reset(fin | {"xd": float(log["xd"][-1]), "zd": float(log["zd"][-1])})
    mujoco.mj_forward(sim.model, d)  # the water of this state (MuJoCo's passive forces)
    for w, b in zip(water.body_wrenches(d, sim.water.bodies.size), sim.water.bodies["body"], strict=True):
        moment += float(w[0]) * float(d.xipos[b, 2])
    normal = float(np.mean(log["touch_1_heel"][-250:] + log["touch_1_toe"][-250:]))
    normal += float(np.mean(log["touch_2_heel"][-250:] + log["touch_2_toe"][-250:]))
    expected_shift = moment / normal
    # the net weight's line (where the still-water CoP is) moves with the CoM between the runs
    w = sim.model.body_mass * (1 - sim.model.body_gravcomp)
    x_w_flow = float((w * d.xipos[:, 0]).sum() / w.sum())
    sim.reset({n: float(still[n][-1]) for n in fin})
    mujoco.mj_forward(sim.model, d)
    x_w_still = float((w * d.xipos[:, 0]).sum() / w.sum())
    shift = float(np.nanmean(log["cop_x"][-250:])) - float(np.nanmean(still["cop_x"][-250:]))
    assert expected_shift < -0.008  # downstream, and large enough to measure
    assert shift - (x_w_flow - x_w_still) == pytest.approx(expected_shift, rel=0.1)


def test_boom_mount_stands_without_leaning_on_the_boom() -> None:
    log = _stand(Params(), 6.0)
    t = log["t"]
    moment = log["boom_pitch_moment"][t > 2.0]
    assert np.sqrt(np.mean(moment**2)) < 0.2  # N m (it was 2.1 with the CoP at the toes)
    assert np.all(np.isfinite(moment)) and np.abs(moment).max() > 0.0


def test_free_robot_stands_upright_with_flat_soles() -> None:
    log = _stand(FREE, 3.0)
    assert np.abs(log["pitch"]).max() < 0.02
    assert np.abs(log["sole_1_tilt"]).max() < 0.02 and np.abs(log["sole_2_tilt"]).max() < 0.02
    assert np.all(log["boom_pitch_moment"] == 0.0)


def test_a_push_past_what_the_soles_can_carry_tips_the_free_robot() -> None:
    # -0.3 m/s: 17.7 N of drag at 0.7 m is 12 N m against at most 40 N x 0.07 m = 2.8 N m of sole
    params = FREE.with_overrides(
        current={
            "pulse_start": [0.5],
            "pulse_rise": [0.3],
            "pulse_duration": [3.0],
            "pulse_peak_x": [-0.3],
            "pulse_peak_y": [0.0],
            "pulse_peak_z": [0.0],
        }
    )
    res = run_recover(params, duration_s=5.0, config=ControllerConfig(reaction=False))
    assert res.run.fell and res.run.fall_reason in {"tipped", "foot_rolled"}


def test_sim_check_passes_on_the_free_mount() -> None:
    from aquawalk.cli.sim_check import failures
    from aquawalk.sim.checks import run_checks

    assert failures(run_checks(FREE)) == []


def test_limp_robot_falls_tipped_in_the_run_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    """The same limp robot (hips and ankles without torque, leg valves at the holding command, a
    5 mm/s nudge forward) in the experiments' loop: it falls with ``fall_reason`` "tipped", its lean
    growing at 0.5-0.8 of ``pendulum_rate_per_s`` (the factor of the test above), and at the time
    that growth gives for the lean limit (within 20 %; measured 4.61 s against 4.08 s)."""
    from aquawalk.experiments import runner

    class LimpSimulator(Simulator):
        def __init__(self, *args: object, **kwargs: object) -> None:
            super().__init__(*args, **kwargs)  # type: ignore[arg-type]
            for name in ("Q1", "Q2", "ankle1", "ankle2"):
                j = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
                self.model.actuator_gainprm[j, 0] = 0.0
                self.model.actuator_biasprm[j, :] = 0.0

        def reset(self, q_init: dict[str, float] | None = None, *, hold: bool = True) -> object:  # type: ignore[override]
            return super().reset({"xd": 0.005, **(q_init or {})}, hold=hold)

    hold = Simulator(FREE, n_steps=1, log_every=0).holding_command()

    class Holding:
        """The valves at the holding command, no feedback (a LoopController)."""

        period = FREE.control.period_s
        telemetry = Telemetry.of_record(np.full(1, np.nan, dtype=TELEMETRY_LAYOUT.dtype))
        references_known = False

        def reset(self, readings: object, com_x: float = 0.0) -> None:
            pass

        def step(self, r: object) -> np.ndarray:
            return hold

    monkeypatch.setattr(runner, "Simulator", LimpSimulator)
    run = runner.run_loop(FREE, Holding(), 10.0)
    assert run.fell and run.fall_reason == "tipped", run.fall_message
    log = run.log
    t, x = log["t"], log["x"] - 0.5 * (log["foot_1_x"] + log["foot_2_x"])  # the CoM ahead of the ankles
    sel = (x > 0.005) & (x < 0.05)
    rate = float(np.polyfit(t[sel], np.log(x[sel]), 1)[0])
    w = analyze(FREE, None).pendulum_rate_per_s
    assert 0.5 * w < rate < 0.8 * w
    limit = FREE.outcome.pitch_limit_rad
    x_lim = FREE.body.com_height * math.sin(limit) + 0.5 * (FREE.robot.leg.toe - FREE.robot.leg.heel)
    # the nudge's share of the growing mode: x = v0 (e^(s1 t) - e^(s2 t)) / (s1 - s2), with s1 s2 = -w^2
    # (Eq 6 linearized: s^2 + (X_u / (m + m')) s - w^2 = 0) and s1 the fitted rate
    s2 = -(w**2) / rate
    assert run.duration_s == pytest.approx(math.log(x_lim * (rate - s2) / 0.005) / rate, rel=0.2)
