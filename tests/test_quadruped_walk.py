"""The quadruped's walking controller (docs/quadruped.md, The controller): its leg kinematics
against MuJoCo's, the crawl and trot plans, the whole robot's pendulum, the contact-force QP,
and the closed loop on the twin: straight, turning, in a cross-current, and a current it cannot
stand (it must fall, or the fall detector proves nothing)."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from aquawalk.cli.main import main
from aquawalk.hydro import UnderwaterPendulum
from aquawalk.params import Params
from aquawalk.quadruped import design
from aquawalk.quadruped import model as qm
from aquawalk.quadruped.control import contact_forces, whole_robot
from aquawalk.quadruped.design import LEGS
from aquawalk.quadruped.gait import GaitPlan
from aquawalk.quadruped.kinematics import LegKinematics
from aquawalk.quadruped.walk import COLUMNS, distance_outside_support, inside_support, run_quadruped_walk

QUAD = Params().with_overrides(robot={"model": "quadruped"})


def _gait(**gait: object) -> Params:
    return QUAD.with_overrides(quadruped={"gait": gait})


def _standing() -> tuple[mujoco.MjModel, mujoco.MjData]:
    return qm.standing_model(QUAD)


# ------------------------------------------------------------------------------- kinematics
def test_leg_kinematics_match_mujoco_and_invert() -> None:
    m, d = _standing()
    kin = LegKinematics(QUAD)
    rng = np.random.default_rng(3)
    trunk = m.body("trunk").id
    for leg, k in enumerate(LEGS):
        adr = [m.joint(f"{k}_{j}").qposadr[0] for j in ("abduction", "hip", "knee")]
        for _ in range(5):
            q = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.6, 0.6), rng.uniform(-1.8, -0.3)])
            d.qpos[adr] = q
            mujoco.mj_kinematics(m, d)
            rot = d.xmat[trunk].reshape(3, 3)
            site = rot.T @ (d.site_xpos[m.site(f"{k}_foot").id] - d.xpos[trunk])
            np.testing.assert_allclose(kin.forward(leg, q), site, atol=1e-12)
            # the Jacobian against central differences of the forward map
            h = 1e-6
            fd = np.column_stack(
                [(kin.forward(leg, q + h * e) - kin.forward(leg, q - h * e)) / (2 * h) for e in np.eye(3)]
            )
            np.testing.assert_allclose(kin.jacobian(leg, q), fd, atol=1e-8)
            # the inverse gives back the angles (the knee bent backward, as the model's range)
            np.testing.assert_allclose(kin.inverse(leg, kin.forward(leg, q)), q, atol=1e-9)


# ------------------------------------------------------------------------------------- plan
def _swinging(plan: GaitPlan, t: float) -> set[str]:
    return {k for i, k in enumerate(LEGS) if plan.swing_at(t, i) is not None}


def test_crawl_lifts_one_leg_at_a_time_and_the_reference_stays_inside_the_feet_down() -> None:
    params = _gait(gait="crawl")
    plan = GaitPlan(params, 12.0)
    g = params.quadruped.gait
    times = np.arange(0.0, 12.0, 0.005)
    seen: set[str] = set()
    ref = plan.uzmp_reference(times)
    for n, t in enumerate(times):
        up = _swinging(plan, float(t))
        assert len(up) <= 1
        seen |= up
        down = [i for i, k in enumerate(LEGS) if k not in up]
        feet = np.array([plan.foothold(float(t), i) for i in down])
        assert inside_support(ref[n], feet), (t, ref[n], feet)
    assert seen == set(LEGS)
    # each leg lands one cycle's travel ahead of its last foothold (straight path)
    for sw in plan.swings:
        later = [s for s in sw if s.t_lift > g.start_s + g.crawl_cycle_s]
        for a, b in itertools.pairwise(later):
            assert b.end[0] - a.end[0] == pytest.approx(g.speed * g.crawl_cycle_s, abs=1e-12)
            assert b.end[1] == pytest.approx(a.end[1], abs=1e-12)


def test_trot_swings_the_diagonal_pairs() -> None:
    plan = GaitPlan(_gait(gait="trot"), 8.0)
    pairs = set()
    for t in np.arange(0.0, 8.0, 0.005):
        up = frozenset(_swinging(plan, float(t)))
        if up:
            pairs.add(up)
    assert pairs == {frozenset({"fl", "hr"}), frozenset({"fr", "hl"})}


def test_turning_plan_turns_the_footholds_with_the_path() -> None:
    params = _gait(gait="crawl", yaw_rate=0.2)
    plan = GaitPlan(params, 20.0)
    g = params.quadruped.gait
    # a foothold planned at mid-stance: the nominal feet turned by the path's heading there
    for i, sw in enumerate(plan.swings):
        s = sw[5]
        mid = s.t_land + 0.5 * (plan.cycle_s - plan.swing_s)
        x, y, yaw = (float(v) for v in plan.path.at(mid))
        assert yaw == pytest.approx(g.yaw_rate * (mid - g.start_s))
        c, sn = math.cos(yaw), math.sin(yaw)
        nx, ny = plan.nominal[i]
        assert s.end == pytest.approx((x + c * nx - sn * ny, y + sn * nx + c * ny), abs=1e-12)


# ----------------------------------------------------------------------------- the pendulum
def test_lateral_added_mass_and_the_pendulum_along_y() -> None:
    uip = UnderwaterPendulum.from_params(Params())
    assert uip.lateral_added_mass is None
    np.testing.assert_array_equal(uip.apparent_mass_xy, [uip.apparent_mass_kg] * 2)
    import dataclasses

    aniso = dataclasses.replace(
        uip, lateral_added_mass=3.0, lateral_linear_damping=30.0, lateral_quadratic_damping=200.0
    )
    y = aniso.along_y()
    assert y.apparent_mass_kg == pytest.approx(aniso.mass + 3.0)
    assert (y.linear_damping, y.quadratic_damping) == (30.0, 200.0)
    back = y.along_y()
    for name in ("added_mass", "lateral_added_mass", "linear_damping", "lateral_linear_damping"):
        assert getattr(back, name) == pytest.approx(getattr(aniso, name), rel=1e-14)
    # the 3-D Uzmp along y is the planar Uzmp of the pendulum seen along y
    c, cd, cdd, vf = 0.02, 0.05, -0.3, 0.12
    p = aniso.uzmp_xy((0.0, c), (0.0, cd), (0.0, cdd), (0.0, vf))
    assert p[1] == pytest.approx(float(y.uzmp(c, cd, cdd, vf)), rel=1e-13)
    # and along x nothing changed
    assert aniso.uzmp_xy((c, 0.0), (cd, 0.0), (cdd, 0.0), (vf, 0.0))[0] == pytest.approx(
        float(uip.uzmp(c, cd, cdd, vf)), rel=1e-13
    )
    with pytest.raises(ValueError, match="lateral_added_mass"):
        dataclasses.replace(uip, lateral_added_mass=-1.0)


def test_whole_robot_pendulum_weighs_what_the_design_says() -> None:
    m, d = _standing()
    robot = whole_robot(m, d, QUAD)
    # (the model's buoyancy is its gravcomp, written to the MJCF with 9 significant digits)
    assert robot.net_weight_n == pytest.approx(design.summary(QUAD).net_weight_n, rel=1e-8)
    trunk = m.body("trunk").id
    assert robot.pendulum.com_height == pytest.approx(d.subtree_com[trunk][2])
    # symmetric robot: drag along x and y both positive, the CoM on the trunk's centre line
    assert robot.pendulum.linear_damping > 0 and robot.pendulum.linear_damping_xy[1] > 0
    assert abs(robot.com_offset[1]) < 1e-9


def test_distance_outside_the_support() -> None:
    square = np.array([[0.2, 0.15], [0.2, -0.15], [-0.2, 0.15], [-0.2, -0.15]])
    assert distance_outside_support(np.array([0.05, -0.1]), square) == 0.0
    assert distance_outside_support(np.array([0.3, 0.0]), square) == pytest.approx(0.1)
    assert distance_outside_support(np.array([0.23, 0.19]), square) == pytest.approx(0.05)  # the corner
    # two feet: the segment between them; one foot: the point; collinear feet: their span
    diagonal = square[[0, 3]]
    assert distance_outside_support(np.array([0.0, 0.0]), diagonal) == pytest.approx(0.0, abs=1e-15)
    assert distance_outside_support(np.array([-0.15, 0.2]), diagonal) == pytest.approx(0.25)
    assert distance_outside_support(np.array([0.2, 0.25]), square[:1]) == pytest.approx(0.1)
    line = np.array([[0.0, 0.0], [0.1, 0.0], [0.3, 0.0]])
    assert distance_outside_support(np.array([0.2, 0.02]), line) == pytest.approx(0.02)
    assert inside_support(np.array([0.2005, 0.0]), square) and not inside_support(
        np.array([0.202, 0.0]), square
    )


# --------------------------------------------------------------------------- contact forces
SQUARE = np.array([[0.2, 0.15, 0.0], [0.2, -0.15, 0.0], [-0.2, 0.15, 0.0], [-0.2, -0.15, 0.0]])
COM = np.array([0.0, 0.0, 0.25])


def test_contact_forces_give_the_wrench_and_share_the_weight() -> None:
    w = np.array([3.0, -2.0, 40.0, 0.5, -0.8, 0.2])
    f = contact_forces(SQUARE, COM, w, mu=0.5)
    moment = sum(np.cross(p - COM, fk) for p, fk in zip(SQUARE, f, strict=True))
    np.testing.assert_allclose(f.sum(axis=0), w[:3], atol=1e-3)
    np.testing.assert_allclose(moment, w[3:], atol=1e-3)
    f0 = contact_forces(SQUARE, COM, np.array([0.0, 0.0, 40.0, 0.0, 0.0, 0.0]), mu=0.5)
    np.testing.assert_allclose(f0[:, 2], 10.0, atol=1e-3)


def test_contact_forces_stay_inside_the_friction_pyramids() -> None:
    mu = 0.3
    f = contact_forces(SQUARE, COM, np.array([30.0, 0.0, 40.0, 0.0, 0.0, 0.0]), mu=mu)
    assert np.all(f[:, 2] >= 1.0 - 1e-6)
    assert np.all(np.abs(f[:, :2]) <= mu * f[:, 2, None] + 1e-6)
    # what friction can give, it gives: the pyramids' total, not the 30 N asked
    assert f[:, 0].sum() == pytest.approx(mu * f[:, 2].sum(), rel=1e-3)


# ---------------------------------------------------------------------------- closed loops
@pytest.mark.slow
@pytest.mark.parametrize(("gait", "duration"), [("crawl", 8.0), ("trot", 6.0)])
def test_walks_straight_at_the_commanded_speed(gait: str, duration: float) -> None:
    run = run_quadruped_walk(_gait(gait=gait), duration)
    s = run.summary
    assert not s["fell"]
    assert s["mean_speed_mps"] == pytest.approx(0.1, rel=0.1)
    assert s["heading_error_rad"] < 0.1
    assert s["com_plan_max_error_m"] < 0.02
    assert s["max_abs_roll_rad"] < 0.1
    if gait == "crawl":  # a crawl always has three feet down around the Uzmp
        assert s["uzmp_inside_support_fraction"] > 0.95
    # every lift-off and touch-down the plan makes, the foot's contact makes within 50 ms, and no
    # contact changes anywhere else; with the sensors' noise a foot may bounce as it lands (two
    # more changes in those 50 ms), with ideal sensors it makes exactly one (measured: the foot
    # leaves the floor 20-40 ms after its planned lift-off, the servo lifting it against the lag
    # of its joints, and touches 20-30 ms before its planned landing)
    ideal = run_quadruped_walk(
        _gait(gait=gait).with_overrides(quadruped={"sensor": {"ideal": True}}), duration
    )
    for r, exact in ((run, False), (ideal, True)):
        t = r.log["t"]
        inner = (t > 0.05) & (t < t[-1] - 0.05)  # the first row is before the first step
        for k in LEGS:
            stance, contact = r.log[f"{k}_stance"], r.log[f"{k}_contact"]
            plan_at = [i for i in np.flatnonzero(np.diff(stance)) + 1 if inner[i]]
            touch_at = [i for i in np.flatnonzero(np.diff(contact)) + 1 if inner[i]]
            assert len(plan_at) >= 4
            for i in plan_at:
                near = [j for j in touch_at if abs(t[j] - t[i]) <= 0.05]
                assert near and contact[near[-1]] == stance[i], (k, t[i], exact)
                assert len(near) == 1 or (not exact and len(near) % 2 == 1), (k, t[i], len(near))
            for j in touch_at:
                assert any(abs(t[j] - t[i]) <= 0.05 for i in plan_at), (k, t[j], exact)


@pytest.mark.slow
def test_turns_at_the_commanded_rate() -> None:
    params = _gait(gait="crawl", yaw_rate=0.1)
    run = run_quadruped_walk(params, 10.0)
    s = run.summary
    assert not s["fell"]
    yaw_end = float(run.log["yaw"][-1])
    assert yaw_end == pytest.approx(0.1 * (float(run.log["t"][-1]) - 1.0), abs=0.05)
    assert s["heading_error_rad"] < 0.1
    # the track is the arc walked, not its chord
    assert s["distance_m"] == pytest.approx(0.1 * 9.0, rel=0.1)


@pytest.mark.slow
def test_cross_current_leans_upstream_without_drifting_away() -> None:
    params = QUAD.with_overrides(current={"velocity": [0.0, 0.15, 0.0]})
    run = run_quadruped_walk(params, 10.0)
    s = run.summary
    assert not s["fell"]
    assert s["lateral_drift_m"] < 0.1
    assert s["mean_speed_mps"] == pytest.approx(0.1, rel=0.1)
    # the water pushes toward +y: over whole crawl cycles the planned CoM leans toward -y, into
    # the current, by what puts the Uzmp (Eq 8 with the current) back on the reference: -Uzmp_aux
    m, d = _standing()
    aux = whole_robot(m, d, params).pendulum.uzmp_aux_xy((0.0, 0.15))
    t = run.log["t"]
    cycles = (t >= 3.0) & (t < 9.0)
    lean = float(np.mean(run.log["com_y_ref"][cycles]))
    assert aux[1] > 0.005
    assert lean == pytest.approx(-aux[1], rel=0.2)
    # in still water the sway averages out over the same whole cycles
    still = run_quadruped_walk(QUAD, 5.0)
    ts = still.log["t"]
    assert abs(np.mean(still.log["com_y_ref"][(ts >= 1.0) & (ts < 5.0)])) < 0.1 * aux[1]


@pytest.mark.slow
def test_a_current_beyond_its_reach_tips_it() -> None:
    params = QUAD.with_overrides(current={"velocity": [0.0, 1.0, 0.0]})
    s = run_quadruped_walk(params, 3.0).summary
    assert s["fell"]
    assert "tilted" in s["fall_reason"]


@pytest.mark.slow
def test_an_interrupted_walk_keeps_what_it_ran() -> None:
    def stop(t: float) -> None:
        if t > 0.5:
            raise KeyboardInterrupt

    run = run_quadruped_walk(QUAD, 5.0, progress=stop)
    assert run.summary["interrupted"]
    assert 0.5 <= run.log["t"][-1] < 0.6
    assert not run.summary["fell"]


# ---------------------------------------------------------------------------------- the CLI
@pytest.mark.slow
def test_cli_walk_quadruped_writes_its_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "q"
    code = main(["walk", "--robot", "quadruped", "--gait", "trot", "--duration", "1.5", "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["gait"] == "trot" and summary["robot"] == "quadruped"
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    assert header == list(COLUMNS)
    assert (out / "top_view.png").stat().st_size > 10_000
    assert "did not fall" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--gait", "trot"], "--gait"),
        (["--yaw-rate", "0.1"], "--yaw-rate"),
        (["--robot", "quadruped", "--steps", "3"], "--steps"),
        (["--robot", "quadruped", "--method", "preview"], "--method"),
        (["--robot", "quadruped", "--speed", "5"], "--speed"),
        (["--robot", "quadruped", "--yaw-rate", "nan"], "--yaw-rate"),
    ],
)
def test_cli_walk_refuses_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], names: str
) -> None:
    assert main(["walk", "--out", str(tmp_path / "x"), "--duration", "1", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and names in err[0], err
    assert not (tmp_path / "x" / "summary.json").exists()


@pytest.mark.parametrize("duration", [0.005, 0.008])
def test_a_run_of_two_log_rows_has_a_true_uzmp(duration: float) -> None:
    """Two or three log rows (a run stopped within 12 ms): the true Uzmp is computed (its velocity's
    gradient needs two samples, its smoothing window is cut to the rows there are), so the
    summary's support numbers are finite; these runs raised a NumPy error before."""

    with np.errstate(all="raise"):
        run = run_quadruped_walk(Params().with_overrides(robot={"model": "quadruped"}), duration)
    assert 2 <= run.log["t"].size <= 3
    assert np.all(np.isfinite(run.log["uzmp_x_true"])) and np.all(np.isfinite(run.log["uzmp_y_true"]))
    assert math.isfinite(run.summary["uzmp_outside_support_p95_m"])


def test_the_moving_average_keeps_the_length_of_a_short_series() -> None:
    """A window longer than the series: the centred mean of the samples within it, as long as the
    series (NumPy's "same" convolution would return the window's length)."""
    from aquawalk.experiments.smoothing import smoothed

    np.testing.assert_allclose(smoothed(np.array([0.0, 1.0, 2.0]), 5), [1.0, 1.0, 1.0])
    np.testing.assert_allclose(smoothed(np.array([0.0, 3.0]), 4), [1.5, 1.5])
    x = np.arange(10.0) ** 2
    np.testing.assert_allclose(smoothed(x, 3)[1:-1], (x[:-2] + x[1:-1] + x[2:]) / 3)
    np.testing.assert_allclose(smoothed(x, 3)[[0, -1]], [(x[0] + x[1]) / 2, (x[-2] + x[-1]) / 2])
