"""Walking the user's own four-legged MJCF (``aquawalk walk --robot FILE.xml``; docs/quadruped.md,
Your own robot).

The file is read, checked and watered by :mod:`aquawalk.quadruped.user`; a floor is added
(``[body] friction``); the legs are named by where their feet are in the file's pose (front: ahead
of the base's origin along its x axis; left: along +y), one at each corner, and walked by the
same controller and run loop as the built-in quadruped (:class:`~aquawalk.quadruped.control.
QuadrupedController`, :func:`~aquawalk.quadruped.walk.walk_model`), with the kinematics taken
from MuJoCo's model (:class:`ModelKinematics`) and the motor commands from inverting its
actuators (:func:`~aquawalk.quadruped.control.actuator_controls`).

**The standing pose**, from the file alone: each leg's joints from the file's pose moved a tenth
of their range off a limit (a knee that rests straight at its limit is bent a little), the feet
put level at the height of the highest straight foot plus :data:`CROUCH` of the shortest leg's
depth, under where they are in the file's pose, by inverse kinematics; the base level at the height
that sets the feet on the floor. A foot's radius is that of a sphere geom centred on its site (0
if none: the site is the contact point).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..params import Params
from ..water import attach
from .control import IntArray, LegLayout
from .user import RobotModelError, UserRobot, load, water_spec
from .walk import QuadrupedRun, walk_model

FloatArray = NDArray[np.float64]
#: the standing feet raised above the highest straight foot by this share of the shortest leg
CROUCH = 0.15
#: inverse kinematics: damping (m), iterations, tolerance (m)
IK_DAMPING = 1e-3
IK_ITERATIONS = 30
IK_TOLERANCE = 1e-7


class ModelKinematics:
    """A leg's kinematics from MuJoCo's model on a scratch copy of the robot's data, the base at
    the origin and level: the foot site's position and Jacobian in the base's frame, and inverse
    kinematics by damped least squares within the joints' ranges, warm-started from the last
    solution of that leg."""

    def __init__(self, model: mujoco.MjModel, layout: LegLayout, qpos: FloatArray) -> None:
        self.model, self.layout = model, layout
        self.data = mujoco.MjData(model)
        self.data.qpos[:] = qpos
        free = int(model.body_jntadr[layout.base])
        adr = int(model.jnt_qposadr[free])
        self.data.qpos[adr : adr + 7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        self.jacp = np.zeros((3, model.nv))
        self._damping = IK_DAMPING**2 * np.eye(3)
        #: the leg and joint angles the scratch data's kinematics were last computed at
        self._at: tuple[int, FloatArray] | None = None
        self.last = [qpos[a].copy() for a in layout.qadr]
        self.range = []
        for a in layout.qadr:
            joints = [int(np.flatnonzero(model.jnt_qposadr == q)[0]) for q in a]
            lo = np.array([model.jnt_range[j, 0] if model.jnt_limited[j] else -np.inf for j in joints])
            hi = np.array([model.jnt_range[j, 1] if model.jnt_limited[j] else np.inf for j in joints])
            self.range.append((lo, hi))

    def _set(self, leg: int, angles: FloatArray) -> None:
        at = self._at
        if at is not None and at[0] == leg and np.array_equal(at[1], angles):
            return  # the scratch data is there already
        self.data.qpos[self.layout.qadr[leg]] = angles
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        self._at = (leg, np.array(angles, dtype=float))

    def forward(self, leg: int, angles: FloatArray) -> FloatArray:
        """The foot site in the base's frame (m) for the leg's joint angles (rad)."""
        self._set(leg, angles)
        return np.array(self.data.site_xpos[self.layout.sites[leg]], dtype=float)

    def jacobian(self, leg: int, angles: FloatArray) -> FloatArray:
        """``d foot / d angles`` (3 x n, m/rad) in the base's frame."""
        self._set(leg, angles)
        mujoco.mj_jacSite(self.model, self.data, self.jacp, None, self.layout.sites[leg])
        return np.array(self.jacp[:, self.layout.dadr[leg]], dtype=float)

    def inverse(self, leg: int, foot: FloatArray) -> FloatArray:
        """Joint angles (rad) that put the foot site at ``foot`` (base frame, m), or as near as
        the leg reaches."""
        q = self.last[leg].copy()
        lo, hi = self.range[leg]
        target = np.asarray(foot, dtype=float)
        for _ in range(IK_ITERATIONS):
            err = target - self.forward(leg, q)
            if float(err @ err) < IK_TOLERANCE**2:
                break
            mujoco.mj_jacSite(self.model, self.data, self.jacp, None, self.layout.sites[leg])
            j = self.jacp[:, self.layout.dadr[leg]]
            step = j.T @ np.linalg.solve(j @ j.T + self._damping, err)
            q = np.clip(q + step, lo, hi)
        self.last[leg] = q
        return q


def _corner(p: Path, feet: FloatArray) -> list[int]:
    """The legs' order fl, fr, hl, hr from their feet (base frame x, y), or RobotModelError."""
    order = []
    for front, left in ((True, True), (True, False), (False, True), (False, False)):
        found = [i for i, (x, y) in enumerate(feet) if (x > 0) == front and (y > 0) == left]
        if len(found) != 1:
            raise RobotModelError(
                p,
                f"walking needs four legs, one at each corner (front left, front right, hind left, "
                f"hind right) of the base; found {len(feet)} feet at "
                + ", ".join(f"({x:+.3f}, {y:+.3f})" for x, y in feet)
                + " m",
            )
        order.append(found[0])
    return order


def _actuators(p: Path, model: mujoco.MjModel, joints: list[int]) -> IntArray:
    out = []
    for j in joints:
        acts = [
            a
            for a in range(model.nu)
            if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[a, 0] == j
        ]
        if len(acts) != 1:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
            raise RobotModelError(
                p, f"joint {name!r} has {len(acts)} actuators: walking needs one on each leg joint"
            )
        out.append(acts[0])
    return np.array(out)


def _foot_radius(model: mujoco.MjModel, site: int) -> float:
    body = int(model.site_bodyid[site])
    for g in range(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body]):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE and np.allclose(
            model.geom_pos[g], model.site_pos[site], atol=1e-9
        ):
            return float(model.geom_size[g, 0])
    return 0.0


def watered_scene(robot: UserRobot, params: Params) -> mujoco.MjModel:
    """The robot's watered model with a floor (a plane ``floor`` at z = 0, ``[body] friction``)."""
    spec = water_spec(robot, params)
    mu = params.body.friction
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05], friction=[mu, 0.005, 0.0001]
    )
    try:
        return spec.compile()
    except Exception as err:
        raise RobotModelError(
            robot.path, f"the watered model does not compile: {' '.join(str(err).split())}"
        ) from None


def stand_user_robot(
    path: str | Path, params: Params
) -> tuple[mujoco.MjModel, mujoco.MjData, LegLayout, ModelKinematics, FloatArray]:
    """The user's robot watered, on its floor, in its standing pose (module docstring): model, data
    (after mj_forward, the water attached), layout, kinematics and the feet in the base's frame."""
    robot = load(path, params)
    model = watered_scene(robot, params)
    p = robot.path
    base = model.body(robot.base).id
    free = int(model.body_jntadr[base])
    legs_q = [np.array([model.joint(n).qposadr[0] for n in leg.joints]) for leg in robot.legs]
    legs_d = [np.array([model.joint(n).dofadr[0] for n in leg.joints]) for leg in robot.legs]
    joints = [[model.joint(n).id for n in leg.joints] for leg in robot.legs]
    sites = [model.site(leg.foot).id for leg in robot.legs]
    qpos = model.qpos0.copy()
    # the file's pose, straight, base at the origin: where the feet are, the legs' corners
    probe = LegLayout(
        base=base,
        base_dofs=(0, 0, 0),
        qadr=tuple(legs_q),
        dadr=tuple(legs_d),
        act=tuple(np.zeros(len(q), dtype=int) for q in legs_q),
        sites=tuple(sites),
        foot_radius=0.0,
        foot_geoms=frozenset(),
    )
    kin0 = ModelKinematics(model, probe, qpos)
    straight = np.array([kin0.forward(i, qpos[legs_q[i]]) for i in range(len(sites))])
    order = _corner(p, straight[:, :2])
    dof = int(model.jnt_dofadr[free])
    foot_bodies = {int(model.site_bodyid[s]) for s in sites}
    foot_geoms = frozenset(g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in foot_bodies)
    layout = LegLayout(
        base=base,
        base_dofs=(dof, dof + 1, dof + 2),
        qadr=tuple(legs_q[i] for i in order),
        dadr=tuple(legs_d[i] for i in order),
        act=tuple(_actuators(p, model, joints[i]) for i in order),
        sites=tuple(sites[i] for i in order),
        foot_radius=min(_foot_radius(model, sites[i]) for i in order),
        foot_geoms=foot_geoms,
    )
    # the standing pose: the joints a tenth of their range off a limit, the feet level below
    for i in order:
        for q, j in zip(legs_q[i], joints[i], strict=True):
            if model.jnt_limited[j]:
                lo, hi = model.jnt_range[j]
                qpos[q] = np.clip(qpos[q], lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
    kin = ModelKinematics(model, layout, qpos)
    depth = [float(-straight[i, 2]) for i in order]
    z_feet = float(np.max(straight[order, 2])) + CROUCH * min(depth)
    for leg, i in enumerate(order):
        target = np.array([straight[i, 0], straight[i, 1], z_feet])
        qpos[legs_q[i]] = kin.inverse(leg, target)
        reached = kin.forward(leg, qpos[legs_q[i]])
        if float(np.linalg.norm(reached - target)) > 1e-3:
            raise RobotModelError(
                p, f"the leg of foot {model.site(sites[i]).name!r} cannot reach its standing foothold"
            )
    adr = int(model.jnt_qposadr[free])
    qpos[adr : adr + 7] = (0.0, 0.0, -z_feet + layout.foot_radius, 1.0, 0.0, 0.0, 0.0)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    attach(model, data)
    mujoco.mj_forward(model, data)
    nominal = np.array([straight[i, :2] for i in order])
    kin.last = [qpos[a].copy() for a in layout.qadr]
    return model, data, layout, kin, nominal


def run_user_walk(
    path: str | Path,
    params: Params,
    duration_s: float,
    *,
    progress: Callable[[float], None] | None = None,
    standing: bool = False,
    seed: int = 0,
) -> QuadrupedRun:
    """Walk the user's MJCF ``path`` for ``duration_s`` s (the summary's ``robot``: the file's name;
    ``standing``: no step, ``seed``: the sensors' noise, as
    :func:`~aquawalk.quadruped.walk.walk_model`)."""
    model, data, layout, kin, nominal = stand_user_robot(path, params)
    return walk_model(
        model,
        data,
        params,
        layout,
        kin,
        nominal,
        duration_s,
        progress=progress,
        robot=Path(path).name,
        standing=standing,
        seed=seed,
    )


__all__ = ["CROUCH", "ModelKinematics", "run_user_walk", "stand_user_robot", "watered_scene"]
