"""The quadruped's run log as MCAP, for Foxglove (``walk --robot quadruped|FILE.xml --log-format
mcap``), written with ``foxglove-sdk`` in the layout of the biped's (:mod:`aquawalk.experiments.
mcap_log`): the whole run, every message stamped with the run's wall-clock start plus the run
clock.

=======================  ========================  ==================================================
topic                    schema                    content (SI units, world frame)
=======================  ========================  ==================================================
``/tf``                  foxglove.FrameTransforms  pose of every body of the robot in ``world``
``/robot``               foxglove.SceneUpdate      once: the robot's shapes, locked to the body frames
``/scene/static``        foxglove.SceneUpdate      once: the floor and the footholds as committed
``/scene``               foxglove.SceneUpdate      each row: the current (an arrow above the trunk),
                                                   the support polygon of the feet in contact, the
                                                   CoM and its plan, the Uzmp of Eq 8 and its reference
``/events``              foxglove.Log              lift-offs and touch-downs of the plan, the fall or
                                                   the interruption
``/trunk`` ... ``/legs``  JSON (aquawalk.*)         the log's columns, grouped (:data:`LOG_CHANNELS`)
=======================  ========================  ==================================================

The file's metadata record ``aquawalk`` holds the provenance and ``start_time_utc``.
"""

from __future__ import annotations

import datetime
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..experiments.mcap_log import (
    ball_at,
    box_at,
    finite_or_none,
    json_channels,
    log_due_events,
    pose_at,
    rgba,
    robot_entities,
    timestamp_ns,
    turn_from_x,
)
from ..files import LatchedFile, atomic_path
from .design import LEGS
from .walk import COLUMNS, QuadrupedRun

LOG_CHANNELS: dict[str, tuple[str, ...]] = {
    "/trunk": ("x", "y", "z", "roll", "pitch", "yaw", "yaw_ref", "path_x", "path_y"),
    "/com": ("com_x", "com_y", "com_z", "com_xd", "com_yd", "com_x_ref", "com_y_ref"),
    "/uzmp": ("uzmp_x_ref", "uzmp_y_ref", "uzmp_x_true", "uzmp_y_true", "cop_x", "cop_y"),
    "/fluid": ("current_x", "current_y", "flow_x_est", "flow_y_est", "fluid_force_x", "fluid_force_y"),
    "/legs": tuple(c for c in COLUMNS if c.split("_", 1)[0] in LEGS),
}
ROBOT_TOPIC, STATIC_TOPIC, SCENE_TOPIC, EVENTS_TOPIC = "/robot", "/scene/static", "/scene", "/events"
TOPICS: tuple[str, ...] = ("/tf", ROBOT_TOPIC, STATIC_TOPIC, SCENE_TOPIC, EVENTS_TOPIC, *LOG_CHANNELS)
#: the current's arrow: length per m/s (m) and height above the trunk (m)
FLOW_ARROW_M_PER_MPS, FLOW_ARROW_ABOVE_M = 2.0, 0.3
_FLOOR, _FLOW, _SUPPORT = (0.45, 0.42, 0.35, 1.0), (0.1, 0.7, 0.95, 1.0), (0.2, 0.8, 0.3, 0.9)
_COM, _COM_REF = (0.9, 0.1, 0.1, 1.0), (0.9, 0.1, 0.1, 0.4)
_UZMP, _UZMP_REF = (0.6, 0.1, 0.8, 1.0), (0.6, 0.1, 0.8, 0.4)
_FOOTHOLD = (0.1, 0.1, 0.1, 0.5)
DOC = "docs/quadruped.md"


def events(run: QuadrupedRun) -> list[tuple[float, str, str]]:
    """``(t, level, text)`` of the run's events in time order: each planned lift-off and
    touch-down within the run, the fall or the interruption."""
    end = float(run.log["t"][-1]) if run.log["t"].size else 0.0
    out: list[tuple[float, str, str]] = []
    for i, swings in enumerate(run.plan.swings):
        for s in swings:
            if s.t_lift <= end:
                out.append((s.t_lift, "INFO", f"{LEGS[i]} lifts off"))
            if s.t_land <= end:
                out.append(
                    (s.t_land, "INFO", f"{LEGS[i]} touches down at ({s.end[0]:.3f}, {s.end[1]:.3f}) m")
                )
    if run.summary.get("fell"):
        out.append((float(run.summary["fall_time_s"]), "ERROR", f"fell: {run.summary['fall_reason']}"))
    if run.summary.get("interrupted"):
        out.append((end, "WARNING", "interrupted"))
    return sorted(out, key=lambda e: e[0])


def _static(run: QuadrupedRun, stamp: Any) -> Any:
    from foxglove.messages import SceneEntity, SceneUpdate

    log = run.log
    xs = np.concatenate([log[f"{k}_foot_x"] for k in LEGS])
    ys = np.concatenate([log[f"{k}_foot_y"] for k in LEGS])
    lo, hi = (float(np.nanmin(xs)), float(np.nanmax(xs))) if xs.size else (0.0, 0.0)
    blo, bhi = (float(np.nanmin(ys)), float(np.nanmax(ys))) if ys.size else (0.0, 0.0)
    floor = box_at(
        0.5 * (lo + hi), 0.5 * (blo + bhi), -0.005, hi - lo + 1.0, bhi - blo + 1.0, 0.01, rgba(*_FLOOR)
    )
    end = float(log["t"][-1]) if log["t"].size else 0.0
    holds = [
        box_at(s.end[0], s.end[1], 0.001, 0.03, 0.03, 0.002, rgba(*_FOOTHOLD))
        for sw in run.plan.swings
        for s in sw
        if s.t_land <= end
    ]
    return SceneUpdate(
        entities=[
            SceneEntity(timestamp=stamp, frame_id="world", id="floor", cubes=[floor]),
            SceneEntity(timestamp=stamp, frame_id="world", id="footholds", cubes=holds),
        ]
    )


def _row_scene(log: Mapping[str, Any], k: int, stamp: Any) -> Any:
    from foxglove.messages import (
        ArrowPrimitive,
        LinePrimitive,
        LinePrimitiveLineType,
        Point3,
        SceneEntity,
        SceneUpdate,
    )

    def v(name: str) -> float:
        return float(log[name][k])

    x, y, z = v("x"), v("y"), v("z")
    cur = (v("current_x"), v("current_y"), 0.0)
    speed = math.hypot(cur[0], cur[1])
    arrows = []
    if speed > 1e-4:
        length = FLOW_ARROW_M_PER_MPS * speed
        arrows.append(
            ArrowPrimitive(
                pose=pose_at(x, y, z + FLOW_ARROW_ABOVE_M, turn_from_x([c / speed for c in cur])),
                shaft_length=0.75 * length,
                shaft_diameter=0.015,
                head_length=0.25 * length,
                head_diameter=0.04,
                color=rgba(*_FLOW),
            )
        )
    feet = [(v(f"{leg}_foot_x"), v(f"{leg}_foot_y")) for leg in LEGS if v(f"{leg}_contact") > 0.0]
    if len(feet) > 2:  # the polygon's corners in order around their centre
        cx, cy = np.mean(feet, axis=0)
        feet.sort(key=lambda p: math.atan2(p[1] - cy, p[0] - cx))
    lines = []
    if len(feet) >= 2:
        pts = [Point3(x=px, y=py, z=0.003) for px, py in feet]
        kind = LinePrimitiveLineType.LineLoop if len(feet) > 2 else LinePrimitiveLineType.LineStrip
        lines.append(
            LinePrimitive(
                type=kind, pose=pose_at(0.0, 0.0, 0.0), thickness=0.01, points=pts, color=rgba(*_SUPPORT)
            )
        )
    com = [ball_at(v("com_x"), v("com_y"), v("com_z"), 0.05, rgba(*_COM))]
    com.append(ball_at(v("com_x_ref"), v("com_y_ref"), v("com_z"), 0.035, rgba(*_COM_REF)))
    uzmp = [ball_at(v("uzmp_x_ref"), v("uzmp_y_ref"), 0.01, 0.02, rgba(*_UZMP_REF))]
    if math.isfinite(v("uzmp_x_true")) and math.isfinite(v("uzmp_y_true")):
        uzmp.append(ball_at(v("uzmp_x_true"), v("uzmp_y_true"), 0.01, 0.03, rgba(*_UZMP)))
    return SceneUpdate(
        entities=[
            SceneEntity(timestamp=stamp, frame_id="world", id="flow", arrows=arrows),
            SceneEntity(timestamp=stamp, frame_id="world", id="support_polygon", lines=lines),
            SceneEntity(timestamp=stamp, frame_id="world", id="com", spheres=com),
            SceneEntity(timestamp=stamp, frame_id="world", id="uzmp", spheres=uzmp),
        ]
    )


def write_quadruped_mcap(
    run: QuadrupedRun,
    path: str | Path,
    metadata: Mapping[str, Any] | None = None,
    *,
    start_unix_s: float | None = None,
) -> Path:
    """Write the quadruped's ``run`` (with its ``model`` and ``qpos``) as MCAP to ``path``; a failed
    write raises one :class:`OSError` naming ``path`` and removes the partial file."""
    import foxglove
    from foxglove.channels import FrameTransformsChannel, LogChannel, SceneUpdateChannel
    from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Vector3

    if run.model is None or run.qpos is None:
        raise ValueError("the run carries no model and poses")
    log = run.log
    t_col = log["t"]
    if start_unix_s is None:
        start_unix_s = time.time() - (float(t_col[-1]) if t_col.size else 0.0)
    start_ns = round(start_unix_s * 1e9)
    model = run.model
    data = mujoco.MjData(model)
    names = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}" for b in range(1, model.nbody)
    ]
    meta = {str(k): "" if v is None else str(v) for k, v in (metadata or {}).items()}
    meta["start_time_utc"] = datetime.datetime.fromtimestamp(start_unix_s, datetime.UTC).isoformat()
    pending = events(run)
    target = Path(path)
    ctx = foxglove.Context()
    with atomic_path(target) as tmp, open(tmp, "wb") as fh:
        sink = LatchedFile(fh, tmp)
        with foxglove.open_mcap(sink, context=ctx) as writer:
            tf = FrameTransformsChannel("/tf", context=ctx)
            robot = SceneUpdateChannel(ROBOT_TOPIC, context=ctx)
            static = SceneUpdateChannel(STATIC_TOPIC, context=ctx)
            scene = SceneUpdateChannel(SCENE_TOPIC, context=ctx)
            log_channel = LogChannel(EVENTS_TOPIC, context=ctx)
            channels = json_channels(ctx, LOG_CHANNELS, "aquawalk.quadruped.", DOC)
            stamp0 = timestamp_ns(start_ns)
            robot.log(robot_entities(model, names, stamp0), log_time=start_ns)
            static.log(_static(run, stamp0), log_time=start_ns)
            for k in range(t_col.size):
                if sink.error is not None:
                    break
                t = float(t_col[k])
                ns = start_ns + round(t * 1e9)
                stamp = timestamp_ns(ns)
                log_due_events(log_channel, pending, t, k == t_col.size - 1, start_ns)
                data.qpos[:] = run.qpos[k]
                mujoco.mj_kinematics(model, data)
                transforms = [
                    FrameTransform(
                        timestamp=stamp,
                        parent_frame_id="world",
                        child_frame_id=name,
                        translation=Vector3(
                            x=float(data.xpos[b][0]), y=float(data.xpos[b][1]), z=float(data.xpos[b][2])
                        ),
                        rotation=Quaternion(
                            x=float(data.xquat[b][1]),
                            y=float(data.xquat[b][2]),
                            z=float(data.xquat[b][3]),
                            w=float(data.xquat[b][0]),
                        ),
                    )
                    for b, name in enumerate(names, start=1)
                ]
                tf.log(FrameTransforms(transforms=transforms), log_time=ns)
                scene.log(_row_scene(log, k, stamp), log_time=ns)
                for topic, channel in channels.items():
                    msg: dict[str, float | None] = {"t": t}
                    msg |= {c: finite_or_none(float(log[c][k])) for c in LOG_CHANNELS[topic]}
                    channel.log(msg, log_time=ns)
            if sink.error is None:
                writer.write_metadata("aquawalk", meta)
        sink.check()
    return target
