"""Run logs as MCAP for the robotics tools (Foxglove, and what reads MCAP), written with ``foxglove-sdk``.

The whole run: every column of the CSV log (docs/logs.md) on a JSON channel under its own name,
the robot and its world in the 3D panel, the run's events in the Log panel. Every message is
stamped with the run's wall-clock start plus the run clock (``log_time`` and the messages'
``timestamp``, ns since 1970 UTC); the JSON messages also carry the run clock itself as ``t`` (s).

=======================  ========================  ==================================================
topic                    schema                    content (SI units)
=======================  ========================  ==================================================
``/tf``                  foxglove.FrameTransforms  pose of every body of the twin in ``world``
``/robot``               foxglove.SceneUpdate      once: the robot's shapes, locked to the body frames
``/scene/static``        foxglove.SceneUpdate      once: the floor and the footstep plan (the
                                                   footholds, each planned stance's sole reference)
``/scene``               foxglove.SceneUpdate      each row: the flow (an arrow scaled by the
                                                   current), the support region (measured and
                                                   planned), the CoM and its reference, the Uzmp and
                                                   its reference, the soles' references
``/events``              foxglove.Log              pushes of water (start, end), steps (lift-off,
                                                   touch-down) and the fall or the interruption
``/trunk`` ... ``/estimates``  JSON (aquawalk.*)   the log's columns, grouped (:data:`LOG_CHANNELS`)
=======================  ========================  ==================================================

The file's metadata record ``aquawalk`` holds the provenance (version, commit, parameter digest,
seed) and ``start_time_utc``.
"""

from __future__ import annotations

import datetime
import json
import math
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..files import LatchedFile, atomic_path
from ..params import Params
from .runner import LoopRun, RunLog

#: JSON channels of the log's columns: topic -> the CSV columns it carries (each a field of the
#: same name; every message also has ``t``). A column of the log in none of them goes to
#: :data:`OTHER_TOPIC`, so that every column is in the file.
LOG_CHANNELS: dict[str, tuple[str, ...]] = {
    "/trunk": ("x", "z", "xd", "zd", "xdd", "pitch", "pitch_rate", "lean", "boom_pitch_moment"),
    "/joints": ("Q1", "Q2", "L1", "L2", "ankle1", "ankle2", "force_Q1", "force_Q2", "force_L1", "force_L2"),
    "/feet": ("foot_1_x", "foot_1_z", "foot_2_x", "foot_2_z", "sole_1_tilt", "sole_2_tilt"),
    "/contact_forces": (
        "touch_1_heel", "touch_1_toe", "touch_2_heel", "touch_2_toe",
        "cop_x", "cop_contact_x", "support_true_lower", "support_true_upper",
    ),
    "/fluid": (
        "current_x", "current_y", "current_z", "sensed_fluid_x", "sensed_fluid_y", "sensed_fluid_z",
        "fluid_force_x",
    ),
    "/balance": (
        "uzmp_true", "com_ref_x", "com_ref_xd", "com_ref_xdd", "uzmp_plan", "uzmp_ref", "uzmp_aux_offset",
        "support_lower", "support_upper", "cop_target", "pitch_residual",
    ),
    "/references": (
        "Q1_ref", "Q2_ref", "L1_ref", "L2_ref", "ankle1_ref", "ankle2_ref",
        "foot_1_ref_x", "foot_1_ref_z", "foot_2_ref_x", "foot_2_ref_z", "foot_1_stance", "foot_2_stance",
    ),
    "/commands": (
        "force_id_Q1", "force_id_Q2", "force_id_L1", "force_id_L2", "wrench_error_x", "wrench_error_z",
    ),
    "/estimates": ("fluid_world_est_x", "com_x_est", "dcm_x_est", "fluid_force_x_est", "fluid_force_x_obs"),
}  # fmt: skip
#: the channel of the log's columns that :data:`LOG_CHANNELS` does not place
OTHER_TOPIC = "/log_other"

#: the scene's topics and the events'
ROBOT_TOPIC, STATIC_TOPIC, SCENE_TOPIC, EVENTS_TOPIC = "/robot", "/scene/static", "/scene", "/events"

#: length of the flow's arrow per m/s of the current, m (a push of 0.2 m/s: a 0.4 m arrow)
FLOW_ARROW_M_PER_MPS = 2.0
#: height of the flow's arrow above the trunk's centre of mass, m
FLOW_ARROW_ABOVE_M = 0.35
#: a current slower than this draws no arrow, m/s
FLOW_ARROW_MIN_MPS = 1e-4
#: the floor drawn: half length beyond the run's extent and half width, m
FLOOR_MARGIN_M, FLOOR_HALF_WIDTH_M = 1.0, 0.4

#: scene entities: the static ones (``/scene/static``) and those of each row (``/scene``)
STATIC_ENTITIES: tuple[str, ...] = ("floor", "footstep_plan")
SCENE_ENTITIES: tuple[str, ...] = ("flow", "support_region", "support_plan", "com", "uzmp", "foot_refs")


#: every topic of a file of the run log's columns
TOPICS: tuple[str, ...] = ("/tf", ROBOT_TOPIC, STATIC_TOPIC, SCENE_TOPIC, EVENTS_TOPIC, *LOG_CHANNELS)


def channel_columns(columns: Sequence[str]) -> dict[str, tuple[str, ...]]:
    """The JSON channels of a log with ``columns``: topic -> the columns it carries (those of
    :data:`LOG_CHANNELS` the log has, and the rest on :data:`OTHER_TOPIC`)."""
    have = set(columns)
    out = {topic: tuple(c for c in cols if c in have) for topic, cols in LOG_CHANNELS.items()}
    placed = {c for cols in out.values() for c in cols}
    rest = tuple(c for c in columns if c not in placed and c != "t")
    if rest:
        out[OTHER_TOPIC] = rest
    return out


def json_schema(fields: Sequence[str], doc: str = "docs/logs.md") -> dict[str, Any]:
    """The JSON schema of a channel of log columns (``doc``: where the columns are described)."""
    props: dict[str, Any] = {"t": {"type": "number", "description": "run clock, s"}}
    props |= {k: {"type": ["number", "null"], "description": f"log column {k} ({doc})"} for k in fields}
    return {"type": "object", "properties": props, "required": list(props)}


def json_channels(
    ctx: Any, groups: Mapping[str, Sequence[str]], schema_prefix: str, doc: str = "docs/logs.md"
) -> dict[str, Any]:
    """A JSON channel per topic of ``groups`` (topic -> the log columns it carries), its schema
    named ``schema_prefix`` + the topic in title case (``doc``: where the columns are described)."""
    import foxglove

    return {
        topic: foxglove.Channel(
            topic,
            schema=foxglove.Schema(
                name=f"{schema_prefix}{topic.strip('/').title().replace('_', '')}",
                encoding="jsonschema",
                data=json.dumps(json_schema(cols, doc)).encode(),
            ),
            message_encoding="json",
            context=ctx,
        )
        for topic, cols in groups.items()
    }


def log_due_events(
    channel: Any, pending: list[tuple[float, str, str]], t: float, last: bool, start_ns: int
) -> None:
    """Log (and take from ``pending``, in time order) the events ``(t_s, level, text)`` due by the
    run time ``t`` (s), or all that are left at the ``last`` row, each stamped at its own time."""
    from foxglove.messages import Log, LogLevel

    levels = {"INFO": LogLevel.Info, "WARNING": LogLevel.Warning, "ERROR": LogLevel.Error}
    while pending and (pending[0][0] <= t or last):
        te, level, text = pending.pop(0)
        ens = start_ns + round(te * 1e9)
        channel.log(
            Log(timestamp=timestamp_ns(ens), level=levels[level], message=text, name="aquawalk"), log_time=ens
        )


def finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def timestamp_ns(ns: int) -> Any:
    from foxglove.messages import Timestamp

    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def rgba(r: float, g: float, b: float, a: float = 1.0) -> Any:
    from foxglove.messages import Color

    return Color(r=r, g=g, b=b, a=a)


def pose_at(x: float, y: float, z: float, q: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)) -> Any:
    """A pose at (x, y, z), orientation ``q`` = (w, x, y, z)."""
    from foxglove.messages import Pose, Quaternion, Vector3

    return Pose(position=Vector3(x=x, y=y, z=z), orientation=Quaternion(w=q[0], x=q[1], y=q[2], z=q[3]))


def box_at(x: float, y: float, z: float, sx: float, sy: float, sz: float, color: Any) -> Any:
    from foxglove.messages import CubePrimitive, Vector3

    return CubePrimitive(pose=pose_at(x, y, z), size=Vector3(x=sx, y=sy, z=sz), color=color)


def ball_at(x: float, y: float, z: float, d: float, color: Any) -> Any:
    from foxglove.messages import SpherePrimitive, Vector3

    return SpherePrimitive(pose=pose_at(x, y, z), size=Vector3(x=d, y=d, z=d), color=color)


def turn_from_x(u: Sequence[float]) -> tuple[float, float, float, float]:
    """The quaternion (w, x, y, z) that turns +x onto the unit vector ``u`` (the shortest turn)."""
    w, x, y, z = 1.0 + u[0], 0.0, -u[2], u[1]
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n < 1e-9:  # u is -x: half a turn about z
        return (0.0, 0.0, 0.0, 1.0)
    return (w / n, x / n, y / n, z / n)


def robot_entities(model: Any, body_names: list[str], stamp: Any) -> Any:
    """The visual geoms of the twin as scene primitives, each in its body's frame."""
    import mujoco
    from foxglove.messages import (
        CubePrimitive,
        CylinderPrimitive,
        SceneEntity,
        SceneUpdate,
        SpherePrimitive,
        Vector3,
    )

    entities = []
    g_type = mujoco.mjtGeom
    for b, name in enumerate(body_names, start=1):
        cubes, cylinders, spheres = [], [], []
        for g in range(model.ngeom):
            if int(model.geom_bodyid[g]) != b or int(model.geom_group[g]) > 2 or model.geom_rgba[g][3] == 0:
                continue
            p, q, s = model.geom_pos[g], model.geom_quat[g], model.geom_size[g]
            pose = pose_at(
                float(p[0]), float(p[1]), float(p[2]), (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
            )
            color = rgba(*(float(c) for c in model.geom_rgba[g]))
            kind = int(model.geom_type[g])
            if kind == g_type.mjGEOM_BOX:
                size = Vector3(x=2 * float(s[0]), y=2 * float(s[1]), z=2 * float(s[2]))
                cubes.append(CubePrimitive(pose=pose, size=size, color=color))
            elif kind in (g_type.mjGEOM_CYLINDER, g_type.mjGEOM_CAPSULE):
                length = 2 * float(s[1]) + (2 * float(s[0]) if kind == g_type.mjGEOM_CAPSULE else 0.0)
                size = Vector3(x=2 * float(s[0]), y=2 * float(s[0]), z=length)
                cylinders.append(CylinderPrimitive(pose=pose, size=size, color=color))
            elif kind == g_type.mjGEOM_SPHERE:
                d = 2 * float(s[0])
                spheres.append(SpherePrimitive(pose=pose, size=Vector3(x=d, y=d, z=d), color=color))
        if cubes or cylinders or spheres:
            entities.append(
                SceneEntity(
                    timestamp=stamp,
                    frame_id=name,
                    id=name,
                    frame_locked=True,
                    cubes=cubes,
                    cylinders=cylinders,
                    spheres=spheres,
                )
            )
    return SceneUpdate(entities=entities)


class _Kinematics:
    """The twin's body poses for a row of the log (its joint angles through ``mj_kinematics``)."""

    def __init__(self, params: Params, log: RunLog) -> None:
        import mujoco

        from ..sim.model import compile_model, joint_names, joint_qpos_index

        self.mujoco = mujoco
        self.model = compile_model(params)
        self.data = mujoco.MjData(self.model)
        m, obj = self.model, mujoco.mjtObj
        self.body_names = [mujoco.mj_id2name(m, obj.mjOBJ_BODY, b) or f"body{b}" for b in range(1, m.nbody)]
        joints = [j for j in joint_names(params) if j in log.columns]  # the log names them the same
        self.qadr = [joint_qpos_index(m, j) for j in joints]
        self.q_cols = [log[j] for j in joints]

    def transforms(self, k: int, stamp: Any) -> Any:
        from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Vector3

        for a, col in zip(self.qadr, self.q_cols, strict=True):
            self.data.qpos[a] = col[k]
        self.mujoco.mj_kinematics(self.model, self.data)
        out = []
        for b, name in enumerate(self.body_names, start=1):
            p, q = self.data.xpos[b], self.data.xquat[b]
            out.append(
                FrameTransform(
                    timestamp=stamp,
                    parent_frame_id="world",
                    child_frame_id=name,
                    translation=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                    rotation=Quaternion(x=float(q[1]), y=float(q[2]), z=float(q[3]), w=float(q[0])),
                )
            )
        return FrameTransforms(transforms=out)


# ---- the scene: colours (r, g, b, a)
_FLOOR = (0.45, 0.42, 0.35, 1.0)
_FOOT = {1: (0.85, 0.55, 0.2, 0.45), 2: (0.2, 0.55, 0.85, 0.45)}
_FLOW = (0.1, 0.7, 0.95, 1.0)
_SUPPORT, _SUPPORT_PLAN = (0.2, 0.8, 0.3, 0.6), (0.95, 0.8, 0.1, 0.6)
_COM, _COM_REF = (0.9, 0.1, 0.1, 1.0), (0.9, 0.1, 0.1, 0.4)
_UZMP, _UZMP_REF = (0.6, 0.1, 0.8, 1.0), (0.6, 0.1, 0.8, 0.4)
_FOOT_REF = (0.1, 0.1, 0.1, 0.6)


def footholds(log: RunLog) -> list[tuple[int, float, float]]:
    """The footstep plan as the run carried it out: ``(foot, t_s, x_m)`` of each planned stance,
    its sole-centre reference (``foot_k_ref_x``) where it begins: each foot's first, and the
    touch-down of each step (:func:`~aquawalk.experiments.video.swings`)."""
    from .video import swings

    t = log["t"]
    rows: list[tuple[int, int]] = []
    for k in (1, 2):
        stance, ref = log[f"foot_{k}_stance"], log[f"foot_{k}_ref_x"]
        first = np.flatnonzero((stance > 0.5) & np.isfinite(ref))
        if first.size:
            rows.append((k, int(first[0])))
    rows += [(k, land) for k, _lift, land in swings(log) if land is not None]
    out = [(k, float(t[i]), float(log[f"foot_{k}_ref_x"][i])) for k, i in rows]
    return sorted((e for e in out if math.isfinite(e[2])), key=lambda e: (e[1], e[0]))


def _static_scene(params: Params, log: RunLog, stamp: Any) -> Any:
    from foxglove.messages import SceneEntity, SceneUpdate

    leg = params.robot.leg
    sole, half_y = leg.heel + leg.toe, params.robot.hip_spacing / 2
    xs = np.concatenate([log["x"], log["foot_1_x"], log["foot_2_x"]])
    xs = xs[np.isfinite(xs)]
    lo, hi = (float(xs.min()), float(xs.max())) if xs.size else (0.0, 0.0)
    length = hi - lo + 2 * FLOOR_MARGIN_M
    floor = box_at(0.5 * (lo + hi), 0.0, -0.005, length, 2 * FLOOR_HALF_WIDTH_M, 0.01, rgba(*_FLOOR))
    plan = [
        box_at(x, half_y if k == 1 else -half_y, 0.001, sole, 0.04, 0.002, rgba(*_FOOT[k]))
        for k, _t, x in footholds(log)
    ]
    return SceneUpdate(
        entities=[
            SceneEntity(timestamp=stamp, frame_id="world", id="floor", cubes=[floor]),
            SceneEntity(timestamp=stamp, frame_id="world", id="footstep_plan", cubes=plan),
        ]
    )


def _row_scene(log_cols: Mapping[str, Any], k: int, stamp: Any, half_y: float) -> Any:
    """The scene of row ``k``: the flow, the support regions, the CoM, the Uzmp, the soles' references."""
    from foxglove.messages import ArrowPrimitive, SceneEntity, SceneUpdate

    def v(name: str) -> float:
        return float(log_cols[name][k])

    def fin(*xs: float) -> bool:
        return all(math.isfinite(x) for x in xs)

    x, z = v("x"), v("z")
    cur = (v("current_x"), v("current_y"), v("current_z"))
    speed = math.sqrt(sum(c * c for c in cur)) if fin(*cur) else 0.0
    arrows = []
    if speed > FLOW_ARROW_MIN_MPS and fin(x, z):
        length = FLOW_ARROW_M_PER_MPS * speed
        q = turn_from_x([c / speed for c in cur])
        arrows.append(
            ArrowPrimitive(
                pose=pose_at(x, 0.0, z + FLOW_ARROW_ABOVE_M, q),
                shaft_length=0.75 * length,
                shaft_diameter=0.015,
                head_length=0.25 * length,
                head_diameter=0.04,
                color=rgba(*_FLOW),
            )
        )

    def region(lo: float, hi: float, z0: float, colour: tuple[float, ...]) -> list[Any]:
        if not fin(lo, hi) or hi < lo:
            return []
        return [box_at(0.5 * (lo + hi), 0.0, z0, max(hi - lo, 1e-4), 2 * half_y + 0.06, 0.003, rgba(*colour))]

    com = [ball_at(x, 0.0, z, 0.05, rgba(*_COM))] if fin(x, z) else []
    if fin(v("com_ref_x"), z):
        com.append(ball_at(v("com_ref_x"), 0.0, z, 0.035, rgba(*_COM_REF)))
    uzmp = [ball_at(v("uzmp_true"), 0.0, 0.01, 0.03, rgba(*_UZMP))] if fin(v("uzmp_true")) else []
    if fin(v("uzmp_ref")):
        uzmp.append(ball_at(v("uzmp_ref"), 0.0, 0.01, 0.02, rgba(*_UZMP_REF)))
    feet = [
        ball_at(v(f"foot_{i}_ref_x"), y, v(f"foot_{i}_ref_z") + 0.01, 0.02, rgba(*_FOOT_REF))
        for i, y in ((1, half_y), (2, -half_y))
        if fin(v(f"foot_{i}_ref_x"), v(f"foot_{i}_ref_z"))
    ]
    measured = region(v("support_true_lower"), v("support_true_upper"), 0.002, _SUPPORT)
    planned = region(v("support_lower"), v("support_upper"), 0.006, _SUPPORT_PLAN)
    return SceneUpdate(
        entities=[
            SceneEntity(timestamp=stamp, frame_id="world", id="flow", arrows=arrows),
            SceneEntity(timestamp=stamp, frame_id="world", id="support_region", cubes=measured),
            SceneEntity(timestamp=stamp, frame_id="world", id="support_plan", cubes=planned),
            SceneEntity(timestamp=stamp, frame_id="world", id="com", spheres=com),
            SceneEntity(timestamp=stamp, frame_id="world", id="uzmp", spheres=uzmp),
            SceneEntity(timestamp=stamp, frame_id="world", id="foot_refs", spheres=feet),
        ]
    )


#: the scene of a row needs these columns
SCENE_COLUMNS: tuple[str, ...] = (
    "x", "z", "current_x", "current_y", "current_z", "support_true_lower", "support_true_upper",
    "support_lower", "support_upper", "com_ref_x", "uzmp_true", "uzmp_ref",
    "foot_1_ref_x", "foot_1_ref_z", "foot_2_ref_x", "foot_2_ref_z",
)  # fmt: skip


# ---- the events
def run_events(
    log: RunLog, params: Params, fall: tuple[str, str | None] | None = None, interrupted: bool = False
) -> list[tuple[float, str, str]]:
    """The run's events, ``(t_s, level, message)`` in time order, level one of foxglove's
    ``INFO``, ``WARNING``, ``ERROR``: each push of water of ``params.current`` (its start and
    end) within the run, each step (its lift-off and touch-down,
    :func:`~aquawalk.experiments.video.swings`), the fall (``fall``: reason and message) or the
    interruption."""
    from .video import swings

    t = log["t"]
    if t.size == 0:
        return []
    t_end = float(t[-1])
    events: list[tuple[float, str, str]] = []
    cur = params.current
    for k in range(cur.n_pulses):
        t0, dur = cur.pulse_start[k], cur.pulse_duration[k]
        peak = (cur.pulse_peak_x[k], cur.pulse_peak_y[k], cur.pulse_peak_z[k])
        if t0 <= t_end:
            events.append(
                (
                    t0,
                    "WARNING",
                    f"push {k + 1}: the water pushed to ({peak[0]:+.3f}, {peak[1]:+.3f}, "
                    f"{peak[2]:+.3f}) m/s, rising over {cur.pulse_rise[k]:.2f} s, for {dur:.2f} s",
                )
            )
        if t0 + dur <= t_end:
            events.append((t0 + dur, "INFO", f"push {k + 1} ends"))
    leg = params.robot.leg
    sole_ahead = 0.5 * (leg.toe - leg.heel)  # the sole's centre ahead of the ankle, m
    for n, (foot, lift, land) in enumerate(swings(log), start=1):
        x = float(log[f"foot_{foot}_x"][lift]) + sole_ahead
        events.append(
            (float(t[lift]), "INFO", f"step {n}: foot {foot} lifts off, sole centre at x = {x:.3f} m")
        )
        if land is not None:
            xl = float(log[f"foot_{foot}_x"][land]) + sole_ahead
            planned = float(log[f"foot_{foot}_ref_x"][land])
            events.append(
                (
                    float(t[land]),
                    "INFO",
                    f"step {n}: foot {foot} touches down, sole centre at x = {xl:.3f} m "
                    f"(planned {planned:.3f} m)",
                )
            )
    if fall is not None:
        reason, message = fall
        events.append((t_end, "ERROR", f"fell ({reason})" + (f": {message}" if message else "")))
    elif interrupted:
        events.append((t_end, "WARNING", "interrupted: the log ends here"))
    return sorted(events, key=lambda e: e[0])


def mcap_run_options(run: LoopRun | None) -> dict[str, Any]:
    """The keywords of :func:`write_mcap` that the :class:`~aquawalk.experiments.runner.LoopRun`
    of the log gives (none for None): its wall-clock start, its fall, its interruption."""
    if run is None:
        return {}
    return {
        "start_unix_s": run.started_unix_s or None,
        "fall": (run.fall_reason or "unknown", run.fall_message) if run.fell else None,
        "interrupted": run.interrupted,
    }


#: rows written between two looks at the file's state (a failed write stops the loop)
_CHECK_EVERY = 256


def write_mcap(
    log: RunLog,
    path: str | Path,
    params: Params,
    metadata: Mapping[str, Any] | None = None,
    *,
    start_unix_s: float | None = None,
    fall: tuple[str, str | None] | None = None,
    interrupted: bool = False,
) -> Path:
    """Write ``log`` (a closed-loop run of the twin built from ``params``) as MCAP to ``path``.

    ``start_unix_s``: the run's wall-clock start (s since 1970 UTC; :attr:`LoopRun.started_unix_s`);
    None: the time of writing less the log's duration. ``fall``: the reason and message of the
    run's fall, ``interrupted`` a run stopped by a signal (an event each).

    The writer writes through a :class:`~aquawalk.files.LatchedFile`: a failed write (a full
    disk) stops the writing and raises one :class:`OSError` naming ``path``, instead of the
    writer's error for every message after it; the partial file is removed."""
    import foxglove

    target = Path(path)
    if start_unix_s is None:
        start_unix_s = time.time() - (float(log["t"][-1]) if len(log["t"]) else 0.0)
    start_ns = round(start_unix_s * 1e9)
    kin = _Kinematics(params, log)
    events = run_events(log, params, fall, interrupted)
    meta = {str(k): "" if v is None else str(v) for k, v in (metadata or {}).items()}
    meta["start_time_utc"] = datetime.datetime.fromtimestamp(start_unix_s, datetime.UTC).isoformat()
    ctx = foxglove.Context()
    with atomic_path(target) as tmp, open(tmp, "wb") as fh:
        sink = LatchedFile(fh, tmp)
        with foxglove.open_mcap(sink, context=ctx) as writer:
            _write_messages(ctx, sink, log, kin, params, start_ns, events)
            if sink.error is None:
                writer.write_metadata("aquawalk", meta)
        sink.check()
    return target


def _write_messages(
    ctx: Any,
    sink: LatchedFile,
    log: RunLog,
    kin: _Kinematics,
    params: Params,
    start_ns: int,
    events: list[tuple[float, str, str]],
) -> None:
    """Every message of ``log`` on the channels of :data:`TOPICS` (until a write of ``sink`` fails)."""
    from foxglove.channels import FrameTransformsChannel, LogChannel, SceneUpdateChannel

    tf = FrameTransformsChannel("/tf", context=ctx)
    robot = SceneUpdateChannel(ROBOT_TOPIC, context=ctx)
    static = SceneUpdateChannel(STATIC_TOPIC, context=ctx)
    scene = SceneUpdateChannel(SCENE_TOPIC, context=ctx)
    log_channel = LogChannel(EVENTS_TOPIC, context=ctx)
    groups = channel_columns(log.columns)
    channels = json_channels(ctx, groups, "aquawalk.")
    json_cols = {topic: [(c, log[c]) for c in cols] for topic, cols in groups.items()}
    scene_cols = {c: log[c] for c in SCENE_COLUMNS}
    half_y = params.robot.hip_spacing / 2
    t_col = log["t"]
    stamp0 = timestamp_ns(start_ns)
    robot.log(robot_entities(kin.model, kin.body_names, stamp0), log_time=start_ns)
    static.log(_static_scene(params, log, stamp0), log_time=start_ns)
    pending = list(events)
    for k in range(t_col.size):
        if k % _CHECK_EVERY == 0 and sink.error is not None:
            return
        t = float(t_col[k])
        ns = start_ns + round(t * 1e9)
        stamp = timestamp_ns(ns)
        log_due_events(log_channel, pending, t, k == t_col.size - 1, start_ns)
        tf.log(kin.transforms(k, stamp), log_time=ns)
        scene.log(_row_scene(scene_cols, k, stamp, half_y), log_time=ns)
        for topic, channel in channels.items():
            msg: dict[str, float | None] = {"t": t}
            msg |= {name: finite_or_none(col[k]) for name, col in json_cols[topic]}
            channel.log(msg, log_time=ns)


def read_mcap_channels(path: str | Path) -> dict[str, int]:
    """``topic: message count`` of an MCAP file, from its summary (read with the ``mcap`` library)."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    if summary is None or summary.statistics is None:
        return {}
    counts = summary.statistics.channel_message_counts
    return {ch.topic: int(counts.get(cid, 0)) for cid, ch in summary.channels.items()}


__all__ = [
    "FLOW_ARROW_M_PER_MPS",
    "LOG_CHANNELS",
    "OTHER_TOPIC",
    "SCENE_ENTITIES",
    "STATIC_ENTITIES",
    "TOPICS",
    "channel_columns",
    "footholds",
    "mcap_run_options",
    "read_mcap_channels",
    "run_events",
    "write_mcap",
]
