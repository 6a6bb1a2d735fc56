"""Run logs as MCAP for the robotics tools (Foxglove, and what reads MCAP), written with ``foxglove-sdk``.

One message per log row on each channel, stamped with the run clock (t = 0 at the start, ns):

=====================  =========================  ====================================================
topic                  schema                     content (SI units)
=====================  =========================  ====================================================
``/tf``                foxglove.FrameTransforms   pose of every body of the twin in ``world``
                                                  (trunk, boom, legs): the robot in the 3D panel
``/robot``             foxglove.SceneUpdate       once: the robot's shapes, locked to the body frames
``/joint_states``      foxglove.JointStates       Q1, Q2 (rad), L1, L2 (m): position, and effort (N)
``/com``               foxglove.Point3InFrame     the trunk's centre of mass (x, 0, z) in ``world``
``/uzmp``              foxglove.Point3InFrame     the measured Uzmp on the floor (x, 0, 0)
``/balance``           JSON (aquawalk.Balance)       CoM x and z, the MPC's CoM, the Uzmp measured,
                                                  planned and its reference, the support region (m)
``/contact_forces``    JSON (aquawalk.ContactForces)      normal force under each heel and toe (N)
``/fluid_velocity``    JSON (aquawalk.FluidVelocity)      the current (world) and the sensed flow relative to
                                                  the trunk, x y z (m/s)
=====================  =========================  ====================================================

The file's metadata record ``aquawalk`` holds the provenance (version, commit, parameter digest,
seed). Column names are those of the CSV log (docs/logs.md).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..files import LatchedFile, atomic_path
from ..params import Params
from .runner import JOINTS, RunLog

#: JSON channels: topic -> {field: (log column, description with unit)}
JSON_CHANNELS: dict[str, dict[str, tuple[str, str]]] = {
    "/balance": {
        "com_x": ("x", "trunk centre of mass along x, m"),
        "com_z": ("z", "trunk centre of mass height, m"),
        "com_ref_x": ("com_ref_x", "the MPC's centre of mass along x, m"),
        "uzmp": ("uzmp_true", "Uzmp of the measured trunk motion (Eq 8), m"),
        "uzmp_plan": ("uzmp_plan", "Uzmp of the planner, m"),
        "uzmp_ref": ("uzmp_ref", "Uzmp reference, m"),
        "support_lower": ("support_true_lower", "rear edge of the feet on the floor, m"),
        "support_upper": ("support_true_upper", "front edge of the feet on the floor, m"),
    },
    "/contact_forces": {
        "touch_1_heel": ("touch_1_heel", "normal force under heel 1, N"),
        "touch_1_toe": ("touch_1_toe", "normal force under toe 1, N"),
        "touch_2_heel": ("touch_2_heel", "normal force under heel 2, N"),
        "touch_2_toe": ("touch_2_toe", "normal force under toe 2, N"),
    },
    "/fluid_velocity": {
        "current_x": ("current_x", "current along x, world frame, m/s"),
        "current_y": ("current_y", "current along y, world frame, m/s"),
        "current_z": ("current_z", "current along z, world frame, m/s"),
        "sensed_x": ("sensed_fluid_x", "sensed flow relative to the trunk along x, m/s"),
        "sensed_y": ("sensed_fluid_y", "sensed flow relative to the trunk along y, m/s"),
        "sensed_z": ("sensed_fluid_z", "sensed flow relative to the trunk along z, m/s"),
    },
}

#: the actuated joints in /joint_states, with the log column of their effort
JOINT_STATE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("Q1", "force_Q1"),
    ("Q2", "force_Q2"),
    ("L1", "force_L1"),
    ("L2", "force_L2"),
)

#: every topic of the file
TOPICS: tuple[str, ...] = ("/tf", "/robot", "/joint_states", "/com", "/uzmp", *JSON_CHANNELS)


def _json_schema(fields: Mapping[str, tuple[str, str]]) -> dict[str, Any]:
    props: dict[str, Any] = {"t": {"type": "number", "description": "run clock, s"}}
    props |= {k: {"type": ["number", "null"], "description": d} for k, (_, d) in fields.items()}
    return {"type": "object", "properties": props, "required": list(props)}


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _stamp(t: float) -> Any:
    from foxglove.messages import Timestamp

    ns = round(t * 1e9)
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _robot_entities(model: Any, body_names: list[str]) -> Any:
    """The visual geoms of the twin as scene primitives, each in its body's frame."""
    import mujoco
    from foxglove.messages import (
        Color,
        CubePrimitive,
        CylinderPrimitive,
        Pose,
        Quaternion,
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
            pose = Pose(
                position=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=Quaternion(x=float(q[1]), y=float(q[2]), z=float(q[3]), w=float(q[0])),
            )
            r, gg, bb, a = (float(c) for c in model.geom_rgba[g])
            color = Color(r=r, g=gg, b=bb, a=a)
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
                    timestamp=_stamp(0.0),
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

        from ..sim.model import compile_model

        self.mujoco = mujoco
        self.model = compile_model(params)
        self.data = mujoco.MjData(self.model)
        m, obj = self.model, mujoco.mjtObj
        self.body_names = [mujoco.mj_id2name(m, obj.mjOBJ_BODY, b) or f"body{b}" for b in range(1, m.nbody)]
        self.qadr = [int(m.jnt_qposadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, j)]) for j in JOINTS]
        self.q_cols = [log[j] for j in JOINTS]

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


def _json_channels(ctx: Any) -> dict[str, Any]:
    import foxglove

    return {
        topic: foxglove.Channel(
            topic,
            schema=foxglove.Schema(
                name=f"aquawalk.{topic.strip('/').title().replace('_', '')}",
                encoding="jsonschema",
                data=json.dumps(_json_schema(fields)).encode(),
            ),
            message_encoding="json",
            context=ctx,
        )
        for topic, fields in JSON_CHANNELS.items()
    }


#: rows written between two looks at the file's state (a failed write stops the loop)
_CHECK_EVERY = 256


def write_mcap(
    log: RunLog, path: str | Path, params: Params, metadata: Mapping[str, Any] | None = None
) -> Path:
    """Write ``log`` (a closed-loop run of the twin built from ``params``) as MCAP to ``path``.

    The writer writes through a :class:`~aquawalk.files.LatchedFile`: a failed write (a full
    disk) stops the writing and raises one :class:`OSError` naming ``path``, instead of the
    writer's error for every message after it; the partial file is removed."""
    import foxglove

    target = Path(path)
    kin = _Kinematics(params, log)
    ctx = foxglove.Context()
    with atomic_path(target) as tmp, open(tmp, "wb") as fh:
        sink = LatchedFile(fh, tmp)
        with foxglove.open_mcap(sink, context=ctx) as writer:
            _write_messages(ctx, sink, log, kin)
            if metadata and sink.error is None:
                writer.write_metadata(
                    "aquawalk", {str(k): "" if v is None else str(v) for k, v in metadata.items()}
                )
        sink.check()
    return target


def _write_messages(ctx: Any, sink: LatchedFile, log: RunLog, kin: _Kinematics) -> None:
    """Every message of ``log`` on the channels of :data:`TOPICS` (until a write of ``sink`` fails)."""
    from foxglove.channels import (
        FrameTransformsChannel,
        JointStatesChannel,
        Point3InFrameChannel,
        SceneUpdateChannel,
    )
    from foxglove.messages import JointState, JointStates, Point3, Point3InFrame

    tf = FrameTransformsChannel("/tf", context=ctx)
    robot = SceneUpdateChannel("/robot", context=ctx)
    joints = JointStatesChannel("/joint_states", context=ctx)
    com = Point3InFrameChannel("/com", context=ctx)
    uzmp = Point3InFrameChannel("/uzmp", context=ctx)
    channels = _json_channels(ctx)
    json_cols = {
        topic: {k: log[c] for k, (c, _) in fields.items()} for topic, fields in JSON_CHANNELS.items()
    }
    t_col, x_col, z_col, u_col = log["t"], log["x"], log["z"], log["uzmp_true"]
    js_cols = [(n, log[n], log[f]) for n, f in JOINT_STATE_COLUMNS]
    robot.log(_robot_entities(kin.model, kin.body_names), log_time=0)
    for k in range(t_col.size):
        if k % _CHECK_EVERY == 0 and sink.error is not None:
            return
        t = float(t_col[k])
        ns = round(t * 1e9)
        stamp = _stamp(t)
        tf.log(kin.transforms(k, stamp), log_time=ns)
        states = [JointState(name=n, position=float(p[k]), effort=float(f[k])) for n, p, f in js_cols]
        joints.log(JointStates(timestamp=stamp, joints=states), log_time=ns)
        point = Point3(x=float(x_col[k]), y=0.0, z=float(z_col[k]))
        com.log(Point3InFrame(timestamp=stamp, frame_id="world", point=point), log_time=ns)
        if math.isfinite(u_col[k]):
            foot = Point3(x=float(u_col[k]), y=0.0, z=0.0)
            uzmp.log(Point3InFrame(timestamp=stamp, frame_id="world", point=foot), log_time=ns)
        for topic, channel in channels.items():
            msg: dict[str, float | None] = {"t": t}
            msg |= {name: _num(col[k]) for name, col in json_cols[topic].items()}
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


__all__ = ["JSON_CHANNELS", "TOPICS", "read_mcap_channels", "write_mcap"]
