"""``aquawalk walk --robot quadruped``: the quadruped walks on the twin, in 3-D.

The run: the built-in quadruped's model (:mod:`aquawalk.quadruped.model`) with the water in
MuJoCo's step (:func:`aquawalk.water.attach`), from the keyframe ``standing``, the controller of
:mod:`aquawalk.quadruped.control` at every physics step (1 kHz), the gait of
:mod:`aquawalk.quadruped.gait`, the current of ``[current]`` (its x and y: from any heading).

The log (a row every :data:`LOG_PERIOD_S`; columns in :data:`COLUMNS`, docs/quadruped.md) and the
summary (:func:`summarize`). A fall ends the run: the trunk rolled or pitched beyond
:data:`FALL_TILT_RAD`, the hull centre below half its standing height, or anything but a foot
touching the floor.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterable
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from ..experiments.smoothing import smoothed
from ..params import Params
from ..water.callback import body_wrenches, model_water, water_state
from .control import Kinematics, LegLayout, QuadrupedController, builtin_layout
from .design import LEGS
from .gait import GaitPlan, Path, nominal_feet
from .kinematics import LegKinematics
from .model import standing_model

FloatArray = NDArray[np.float64]

LOG_PERIOD_S = 0.004
FALL_TILT_RAD = 0.6
#: the true CoM's acceleration in the logged Uzmp (Eq 8) is smoothed over this window, s
UZMP_ACCEL_WINDOW_S = 0.02

#: the log's columns: SI units (m, m/s, rad, N); world frame, x forward, y left, z up
COLUMNS: tuple[str, ...] = (
    "t",
    "x", "y", "z", "roll", "pitch", "yaw", "yaw_ref",
    "com_x", "com_y", "com_z", "com_xd", "com_yd", "com_x_ref", "com_y_ref",
    "uzmp_x_ref", "uzmp_y_ref", "uzmp_x_true", "uzmp_y_true", "cop_x", "cop_y",
    "path_x", "path_y",
    "current_x", "current_y", "flow_x_est", "flow_y_est", "fluid_force_x", "fluid_force_y",
    *(f"{k}_{c}" for k in LEGS for c in ("stance", "contact", "fz", "foot_x", "foot_y", "foot_z")),
)  # fmt: skip


@dataclasses.dataclass
class QuadrupedRun:
    """One run: the log (column -> array), the summary, the plan, wall time."""

    log: dict[str, FloatArray]
    summary: dict[str, Any]
    plan: GaitPlan
    params: Params
    wall_time_s: float
    #: the model run and its ``qpos`` at each row of the log (rows x nq): the poses of every body
    #: (the MCAP log's 3-D scene, :mod:`aquawalk.quadruped.mcap_log`)
    model: mujoco.MjModel | None = None
    qpos: FloatArray | None = None


def _euler(quat: FloatArray) -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad, Z-Y-X) of a unit quaternion ``(w, x, y, z)``."""
    w, x, y, z = (float(v) for v in quat)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def run_quadruped_walk(
    params: Params,
    duration_s: float,
    *,
    progress: Callable[[float], None] | None = None,
    standing: bool = False,
    seed: int = 0,
) -> QuadrupedRun:
    """Walk the built-in quadruped for ``duration_s`` simulated seconds (see the module);
    ``standing``: it stands the whole run, its four feet down (``aquawalk recover``); ``seed``:
    its sensors' noise (:mod:`aquawalk.quadruped.sensing`)."""
    model, data = standing_model(params)
    layout = builtin_layout(model, params)
    return walk_model(
        model,
        data,
        params,
        layout,
        LegKinematics(params),
        nominal_feet(params),
        duration_s,
        progress=progress,
        standing=standing,
        seed=seed,
    )


def walk_model(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    params: Params,
    layout: LegLayout,
    kinematics: Kinematics,
    nominal: FloatArray,
    duration_s: float,
    *,
    progress: Callable[[float], None] | None = None,
    robot: str = "quadruped",
    standing: bool = False,
    seed: int = 0,
) -> QuadrupedRun:
    """Walk a four-legged model standing in ``data`` (after mj_forward, the water attached, a geom
    ``floor``) for ``duration_s`` s: ``layout`` and ``kinematics`` its legs, ``nominal`` (4, 2)
    its feet in the base's frame (x, y, m) when standing; ``robot`` names it in the summary;
    ``standing``: no step the whole run (the nominal path never starts); ``seed``: the sensors'
    noise."""
    horizon = params.mpc.prediction_horizon * params.mpc.dt
    path = Path(0.0, 0.0, math.inf) if standing else None
    plan = GaitPlan(params, duration_s + horizon + 2.0, path=path, nominal=nominal)
    ctl = QuadrupedController(model, data, params, plan, layout, kinematics, seed)
    ctl.robot_name = robot
    water = model_water(model)
    n_water = 0 if water is None else int(water.bodies.size)
    floor = model.geom("floor").id
    feet = set(layout.foot_geoms)
    contact_geoms = foot_geoms_by_leg(model, layout)
    sites = list(layout.sites)
    trunk = layout.base
    stand = float(data.xpos[trunk][2])
    every = max(1, round(LOG_PERIOD_S / model.opt.timestep))
    n_ticks = round(duration_s / model.opt.timestep)
    rows: list[list[float]] = []
    poses: list[FloatArray] = []
    fall: tuple[float, str] | None = None
    interrupted = False
    start = time.perf_counter()
    try:
        for k in range(n_ticks):
            t = float(data.time)
            ctl.step(t)
            # the pose the step's kinematics (the row's xpos, sites, CoM) were computed from
            q_before = data.qpos.copy()
            mujoco.mj_step(model, data)
            if k % every == 0:
                rows.append(_row(model, data, ctl, plan, t, (floor, contact_geoms), sites, trunk, n_water))
                poses.append(q_before)
                if progress is not None:
                    progress(t)
            fall = _fell(model, data, floor, feet, trunk, stand)
            if fall is not None:
                rows.append(
                    _row(
                        model,
                        data,
                        ctl,
                        plan,
                        float(data.time),
                        (floor, contact_geoms),
                        sites,
                        trunk,
                        n_water,
                    )
                )
                poses.append(q_before)
                break
    except KeyboardInterrupt:  # Ctrl-C and the signals of aquawalk.cli.signals: keep what was run
        interrupted = True
    wall = time.perf_counter() - start
    plan.sync_swings()  # the footholds as committed
    n = min(len(rows), len(poses))  # an interruption may fall between a row and its pose
    rows, poses = rows[:n], poses[:n]
    table = np.array(rows, dtype=float).reshape(-1, len(COLUMNS))
    log = {c: table[:, i].copy() for i, c in enumerate(COLUMNS)}
    _true_uzmp(log, ctl)
    summary = summarize(log, params, ctl, duration_s, fall)
    summary["seed"] = seed
    summary["sensors"] = "ideal" if params.quadruped.sensor.ideal else "noisy"
    summary["wall_time_s"] = wall
    summary["interrupted"] = interrupted
    qpos = np.array(poses, dtype=float).reshape(-1, model.nq)
    return QuadrupedRun(log, summary, plan, params, wall, model, qpos)


def _row(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ctl: QuadrupedController,
    plan: GaitPlan,
    t: float,
    contacts: tuple[int, list[frozenset[int]]],
    sites: list[int],
    trunk: int,
    n_water: int,
) -> list[float]:
    roll, pitch, yaw = _euler(data.xquat[trunk])
    mujoco.mj_subtreeVel(model, data)
    com = data.subtree_com[trunk]
    comv = data.subtree_linvel[trunk]
    ref = plan.uzmp_reference(t)[0]
    px, py, _ = plan.path.at(t)
    flow = water_state(data)[0]["velocity"]
    wrench = body_wrenches(data, n_water)
    fx, fy = float(wrench[:, 0].sum()), float(wrench[:, 1].sum())
    fz = []
    cop_num = np.zeros(2)
    legs: list[float] = []
    floor, by_leg = contacts
    for i, (found, f, pos) in enumerate(foot_contacts(model, data, floor, by_leg)):
        fz.append(f)
        if found:
            cop_num += f * pos[:2]
        foot = data.site_xpos[sites[i]]
        legs += [float(ctl.stance[i]), float(found), f, float(foot[0]), float(foot[1]), float(foot[2])]
    total = sum(fz)
    cop = cop_num / total if total > 1e-9 else (math.nan, math.nan)
    return [
        t,
        *(float(v) for v in data.xpos[trunk]),
        roll, pitch, yaw, ctl.yaw_ref,
        *(float(v) for v in com), float(comv[0]), float(comv[1]),
        float(ctl.com_ref[0]), float(ctl.com_ref[1]),
        float(ref[0]), float(ref[1]), math.nan, math.nan, float(cop[0]), float(cop[1]),
        float(px), float(py),
        float(flow[0]), float(flow[1]), float(ctl.flow[0]), float(ctl.flow[1]), fx, fy,
        *legs,
    ]  # fmt: skip


def foot_geoms_by_leg(model: mujoco.MjModel, layout: LegLayout) -> list[frozenset[int]]:
    """Per leg, the foot geoms (of ``layout.foot_geoms``) on the foot site's body."""
    return [
        frozenset(g for g in layout.foot_geoms if model.geom_bodyid[g] == model.site_bodyid[s])
        for s in layout.sites
    ]


def foot_contacts(
    model: mujoco.MjModel, data: mujoco.MjData, floor: int, by_leg: list[frozenset[int]]
) -> list[tuple[bool, float, FloatArray]]:
    """Per leg: in contact with the floor, the floor's vertical force on the foot (N, summed over
    its contacts, ``mj_contactForce`` turned to the world) and where (the force-weighted mean of
    the contact points, m)."""
    out: list[tuple[bool, float, FloatArray]] = [(False, 0.0, np.zeros(3)) for _ in by_leg]
    local = np.zeros(6)
    for k in range(data.ncon):
        c = data.contact[k]
        g1, g2 = int(c.geom1), int(c.geom2)
        other = g2 if g1 == floor else g1 if g2 == floor else -1
        for i, geoms in enumerate(by_leg):
            if other in geoms:
                mujoco.mj_contactForce(model, data, k, local)
                fz = abs(float(np.asarray(c.frame).reshape(3, 3)[:, 2] @ local[:3]))
                _, f0, p0 = out[i]
                out[i] = (True, f0 + fz, p0 + fz * np.asarray(c.pos))
    return [(found, f, p / f if f > 0.0 else p) for found, f, p in out]


def _true_uzmp(log: dict[str, FloatArray], ctl: QuadrupedController) -> None:
    """``uzmp_x_true``, ``uzmp_y_true``: Eq 8 in x and y of the whole robot's pendulum on the
    true CoM motion and current, the CoM's acceleration the gradient of its velocity smoothed over
    :data:`UZMP_ACCEL_WINDOW_S`."""
    t = log["t"]
    if t.size < 2:  # a velocity's gradient needs two samples
        return
    w = max(1, round(UZMP_ACCEL_WINDOW_S / LOG_PERIOD_S))
    c = np.column_stack([log["com_x"], log["com_y"]])
    cd = np.column_stack([log["com_xd"], log["com_yd"]])
    cdd = np.column_stack([smoothed(np.gradient(cd[:, a], t), w) for a in range(2)])
    vf = np.column_stack([log["current_x"], log["current_y"]])
    u = ctl.robot.pendulum.uzmp_xy(c, cd, cdd, vf)
    log["uzmp_x_true"], log["uzmp_y_true"] = u[:, 0], u[:, 1]


def _fell(
    model: mujoco.MjModel, data: mujoco.MjData, floor: int, feet: set[int], trunk: int, stand: float
) -> tuple[float, str] | None:
    roll, pitch, _ = _euler(data.xquat[trunk])
    t = float(data.time)
    if abs(roll) > FALL_TILT_RAD or abs(pitch) > FALL_TILT_RAD:
        return t, f"trunk tilted (roll {roll:.2f} rad, pitch {pitch:.2f} rad)"
    if data.xpos[trunk][2] < 0.5 * stand:
        return t, f"trunk down to {data.xpos[trunk][2]:.3f} m"
    # the contacts' geom pairs as one array (no per-contact object: this runs every tick)
    pairs = data.contact.geom
    on_floor = pairs[(pairs[:, 0] == floor) | (pairs[:, 1] == floor)]
    for other in on_floor[on_floor != floor]:
        if int(other) not in feet:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(other)) or f"geom {other}"
            return t, f"{name} touched the floor"
    return None


#: a point this close to the support polygon (m) counts as inside (a segment or a point, for two
#: feet or one, has no inside)
SUPPORT_TOLERANCE_M = 1e-3


def _segment_distance(point: FloatArray, a: FloatArray, b: FloatArray) -> float:
    ab = b - a
    s = 0.0 if float(ab @ ab) == 0.0 else float(np.clip((point - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + s * ab)))


def distance_outside_support(point: FloatArray, feet: FloatArray) -> float:
    """How far ``point`` (x, y) lies outside the convex hull of ``feet`` (n, 2), m (0 inside; for
    one or two feet, or collinear ones, its distance to the point or segment; inf with no feet)."""
    if len(feet) == 0 or not np.all(np.isfinite(point)):
        return math.inf
    if len(feet) >= 3:
        try:
            hull = ConvexHull(feet)
        except QhullError:
            pass
        else:
            if np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= 0.0):
                return 0.0
            ring = feet[hull.vertices]
            return min(_segment_distance(point, ring[k], ring[(k + 1) % len(ring)]) for k in range(len(ring)))
    a = feet[0]
    b = feet[np.argmax(np.linalg.norm(feet - feet[0], axis=1))]
    return _segment_distance(point, a, b)


def inside_support(point: FloatArray, feet: FloatArray) -> bool:
    """Whether ``point`` (x, y) lies in the convex hull of ``feet`` (n, 2), within
    :data:`SUPPORT_TOLERANCE_M`."""
    return distance_outside_support(point, feet) <= SUPPORT_TOLERANCE_M


def uzmp_outside_support(log: dict[str, FloatArray], rows: Iterable[int]) -> list[float]:
    """How far the Uzmp of the true motion lies outside the feet in contact (m,
    :func:`distance_outside_support`; inf where it is not finite), at each of ``rows`` with a foot
    on the floor (rows with none, as the robot settles at the start, are left out)."""
    out: list[float] = []
    for r in rows:
        on = [k for k in LEGS if log[f"{k}_contact"][r] > 0.0]
        if not on:
            continue
        pts = np.array([[log[f"{k}_foot_x"][r], log[f"{k}_foot_y"][r]] for k in on])
        out.append(distance_outside_support(np.array([log["uzmp_x_true"][r], log["uzmp_y_true"][r]]), pts))
    return out


def _wrap(a: FloatArray) -> FloatArray:
    return np.asarray((a + np.pi) % (2.0 * np.pi) - np.pi)


def summarize(
    log: dict[str, FloatArray],
    params: Params,
    ctl: QuadrupedController,
    duration_s: float,
    fall: tuple[float, str] | None,
) -> dict[str, Any]:
    """The run's summary (keys in docs/quadruped.md, The run's outputs)."""
    g = params.quadruped.gait
    t = log["t"]
    yaw_path = ctl.plan.path.at(t)[2] if t.size else t
    # the trunk from the nominal path, across the nominal heading; the drift: its mean over the
    # last gait cycle (the sway of the gait averages out)
    dx, dy = log["x"] - log["path_x"], log["y"] - log["path_y"]
    lateral = -np.sin(yaw_path) * dx + np.cos(yaw_path) * dy
    outside = uzmp_outside_support(log, range(t.size))
    walked = t >= g.start_s
    heading = _wrap(log["yaw"] - log["yaw_ref"])
    if t.size == 0:
        return {
            "robot": ctl.robot_name,
            "gait": g.gait,
            "planner_method": ctl.method,
            "duration_s": duration_s,
            "simulated_s": 0.0,
            "fell": False,
        }
    start_xy = np.array([log["x"][0], log["y"][0]])
    end_xy = np.array([log["x"][-1], log["y"][-1]])
    elapsed = round(float(t[-1] - t[0]), 9)
    walking = float(t[-1]) - g.start_s  # s stepped (the run stands still before start_s)
    # the trunk's track, sampled once a gait cycle from the end back (the gait's sway averages
    # out): its length is the distance walked, on a straight path or a turn
    step = max(1, round(ctl.plan.cycle_s / float(np.median(np.diff(t))))) if t.size > 1 else 1
    picks = np.arange(t.size - 1, -1, -step)[::-1]
    picks = np.concatenate([[0], picks]) if picks[0] != 0 else picks
    track = float(np.sum(np.hypot(np.diff(log["x"][picks]), np.diff(log["y"][picks]))))
    return {
        "robot": ctl.robot_name,
        "gait": g.gait,
        "planner_method": ctl.method,
        "speed_command_mps": g.speed,
        "yaw_rate_command_radps": g.yaw_rate,
        "start_s": g.start_s,
        "current_mps": [float(v) for v in params.current.velocity[:2]],
        "duration_s": duration_s,
        "simulated_s": elapsed,
        "fell": fall is not None,
        "fall_time_s": None if fall is None else round(fall[0], 9),
        "fall_reason": None if fall is None else fall[1],
        "distance_m": track,
        "displacement_m": float(np.linalg.norm(end_xy - start_xy)),
        "mean_speed_mps": track / walking if walking > 0 else 0.0,
        "max_abs_roll_rad": float(np.max(np.abs(log["roll"]))),
        "max_abs_pitch_rad": float(np.max(np.abs(log["pitch"]))),
        "heading_error_rad": float(np.max(np.abs(heading[walked]))) if np.any(walked) else 0.0,
        "final_heading_error_rad": float(heading[-1]),
        "lateral_drift_m": float(abs(np.mean(lateral[t >= t[-1] - ctl.plan.cycle_s]))),
        "max_lateral_offset_m": float(np.max(np.abs(lateral))),
        "com_plan_max_error_m": float(
            np.max(np.hypot(log["com_x"] - log["com_x_ref"], log["com_y"] - log["com_y_ref"]))
        ),
        "uzmp_inside_support_fraction": (
            float(np.mean(np.array(outside) <= SUPPORT_TOLERANCE_M)) if outside else math.nan
        ),
        "uzmp_outside_support_max_m": float(np.max(outside)) if outside else math.nan,
        "uzmp_outside_support_p95_m": float(np.percentile(outside, 95)) if outside else math.nan,
        "n_steps": int(sum(1 for sw in ctl.plan.swings for s in sw if s.t_land <= float(t[-1]))),
    }
