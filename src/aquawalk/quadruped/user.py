"""A user's own legged robot (``--robot FILE.xml``): its MJCF checked, its legs found, its water
added (docs/quadruped.md, Your own robot).

The file must have a floating base (a free joint on a child of the world), feet (sites whose names
end in ``foot``, or the sites named in ``[robot] feet``) and actuators on joints. Each leg is the
chain of joints from the base down to its foot's body (the kinematic tree, by the bodies' parents);
it needs at least 3 joints.

The water of every body below the world, from its geoms (in the body's frame), with the quadruped's
own estimates (:mod:`.design`): a box as the trunk's envelope (DNV-RP-C205 added mass per axis
through ``box_added_mass``, drag ``1/2 rho C_d A`` per face with ``quadruped.trunk_drag_coefficient``);
a cylinder as a leg link (``C_m = 1`` across, ``1/2 rho C_d d l`` with
``quadruped.leg.drag_coefficient``, nothing axial); a capsule as a cylinder and a sphere (the shank
and its foot); a sphere or an ellipsoid as the foot (``C_m = 0.5``, ``C_d = 0.47`` on its section);
a mesh as its bounding box. A geom tilted in its body adds its per-axis values projected on the
body's axes (``R^2 d``). Rotational damping by the strip estimate (:func:`.design.strip_rotation`)
on the box that bounds the body's geoms; linear drag the quadratic times
``quadruped.linear_drag_speed``. As the quadruped's links, each body carries its added mass (the
largest of its three axes) in its body mass and inertia, and buoyancy in ``gravcomp``
(:func:`.model.carried_gravcomp`); the displaced volume (``[robot] displaced_volume_m3``; 0, the
default: the geoms' total) is shared over the bodies in proportion to their geoms' volumes, its lift at
their volumes' centroid. A body the file already waters (a ``<custom>`` field
``aquawalk_water_<body>``) keeps its field, mass and ``gravcomp``; the displaced volume is then the
other bodies'.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..errors import AquawalkError
from ..identify.added_mass_table import box_added_mass, cylinder_added_mass
from ..params import Params
from ..water.mjcf import BODY_FIELD_PREFIX, CURRENT_FIELD, coefficient_floats, current_floats, userdata_size
from .design import SPHERE_CD, SPHERE_CM, Body, strip_rotation
from .model import carried_gravcomp, water_record

FloatArray = NDArray[np.float64]
#: the suffix of a foot's site name, when ``[robot] feet`` is empty
FOOT_SUFFIX = "foot"


class RobotModelError(AquawalkError, ValueError):
    """The robot's MJCF cannot be a walking robot (no floating base, a foot missing, a leg short of
    joints, an actuator on no joint), or MuJoCo cannot read it."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"--robot {path}: {problem}")


@dataclasses.dataclass(frozen=True)
class Leg:
    """One leg: its foot's site and the joints from the base down to it (base first)."""

    foot: str
    joints: tuple[str, ...]


@dataclasses.dataclass(frozen=True)
class UserRobot:
    """A checked user model: its spec (watered by :func:`water_spec`), the base and the legs."""

    path: Path
    spec: mujoco.MjSpec
    model: mujoco.MjModel  # the file compiled as given (dry)
    base: str
    legs: tuple[Leg, ...]


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(model, kind, i) or f"#{i}"


def load(path: str | Path, params: Params) -> UserRobot:
    """Read and check the robot's MJCF ``path``; :class:`RobotModelError` names the first problem."""
    p = Path(path)
    if not p.is_file():
        raise RobotModelError(p, "no such file")
    try:
        spec = mujoco.MjSpec.from_file(str(p))
    except Exception as err:  # MuJoCo's parser: its own message
        raise RobotModelError(p, f"not a valid MJCF: {_one_line(str(err))}") from None
    joints = {j.name for j in spec.joints if j.name}
    for k, act in enumerate(spec.actuators):
        label = act.name or f"#{k}"
        if act.trntype not in (mujoco.mjtTrn.mjTRN_JOINT, mujoco.mjtTrn.mjTRN_JOINTINPARENT):
            kind = act.trntype.name.removeprefix("mjTRN_").lower()
            raise RobotModelError(p, f"actuator {label!r} is on no joint (its transmission is a {kind})")
        if act.target not in joints:
            target = f"joint {act.target!r}, which the model does not have" if act.target else "no joint"
            raise RobotModelError(p, f"actuator {label!r} is on no joint (its target is {target})")
    try:
        model = spec.compile()
    except Exception as err:
        raise RobotModelError(p, f"MuJoCo cannot compile it: {_one_line(str(err))}") from None
    base = _base(p, model)
    legs = tuple(_leg(p, model, base, foot) for foot in _feet(p, model, params.robot.feet))
    return UserRobot(p, spec, model, _name(model, mujoco.mjtObj.mjOBJ_BODY, base), legs)


def _base(p: Path, model: mujoco.MjModel) -> int:
    free = [
        int(model.jnt_bodyid[j])
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE and model.body_parentid[model.jnt_bodyid[j]] == 0
    ]
    if not free:
        raise RobotModelError(p, "no floating base: no child of the world has a free joint")
    if len(free) > 1:
        names = ", ".join(_name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in free)
        raise RobotModelError(p, f"more than one floating base ({names}): the file must hold one robot")
    return free[0]


def _feet(p: Path, model: mujoco.MjModel, given: tuple[str, ...]) -> list[int]:
    if given:
        out = []
        for name in given:
            s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
            if s < 0:
                raise RobotModelError(
                    p, f"foot {name!r} (robot.feet) not found: the model has no site of that name"
                )
            out.append(s)
        return out
    out = [s for s in range(model.nsite) if _name(model, mujoco.mjtObj.mjOBJ_SITE, s).endswith(FOOT_SUFFIX)]
    if not out:
        raise RobotModelError(
            p, f"no foot found: no site's name ends in {FOOT_SUFFIX!r} (name the feet in robot.feet)"
        )
    return out


def _leg(p: Path, model: mujoco.MjModel, base: int, site: int) -> Leg:
    foot = _name(model, mujoco.mjtObj.mjOBJ_SITE, site)
    chain: list[int] = []
    body = int(model.site_bodyid[site])
    while body not in (base, 0):
        chain.append(body)
        body = int(model.body_parentid[body])
    if body != base:
        raise RobotModelError(p, f"foot {foot!r} is not on the floating base's tree")
    joints = [
        _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        for b in reversed(chain)
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])
    ]
    if len(joints) < 3:
        found = f" ({', '.join(joints)})" if joints else ""
        raise RobotModelError(
            p,
            f"the leg of foot {foot!r} has {len(joints)} joint(s){found}: a leg needs at least 3",
        )
    return Leg(foot, tuple(joints))


@dataclasses.dataclass
class _Geometry:
    """A body's geoms, summed in its frame."""

    volume: float = 0.0
    moment: FloatArray = dataclasses.field(default_factory=lambda: np.zeros(3))  # volume-weighted centroid
    added: FloatArray = dataclasses.field(default_factory=lambda: np.zeros(3))
    quadratic: FloatArray = dataclasses.field(default_factory=lambda: np.zeros(3))
    low: FloatArray = dataclasses.field(default_factory=lambda: np.full(3, np.inf))
    high: FloatArray = dataclasses.field(default_factory=lambda: np.full(3, -np.inf))


def _geom_water(
    model: mujoco.MjModel, g: int, params: Params
) -> tuple[float, FloatArray, FloatArray, FloatArray]:
    """A geom's volume, added mass, quadratic drag (its own axes) and half extents (its own axes)."""
    rho = params.fluid.density
    t, size = int(model.geom_type[g]), model.geom_size[g]
    half_box = 0.5 * rho * params.quadruped.trunk_drag_coefficient
    half_rod = 0.5 * rho * params.quadruped.leg.drag_coefficient
    gt = mujoco.mjtGeom
    if t in (gt.mjGEOM_BOX, gt.mjGEOM_MESH):
        h = np.array(size[:3] if t == gt.mjGEOM_BOX else model.geom_aabb[g][3:6], dtype=float)
        ex, ey, ez = 2.0 * h
        added = np.array(
            [
                box_added_mass(ex, ey, ez, rho),
                box_added_mass(ey, ex, ez, rho),
                box_added_mass(ez, ex, ey, rho),
            ]
        )
        return ex * ey * ez, added, half_box * np.array([ey * ez, ex * ez, ex * ey]), h
    if t in (gt.mjGEOM_CYLINDER, gt.mjGEOM_CAPSULE):
        r, length = float(size[0]), 2.0 * float(size[1])
        v_rod = math.pi * r * r * length
        across = cylinder_added_mass(2.0 * r, length, rho)
        q = half_rod * 2.0 * r * length
        axial, v, half_len = 0.0, v_rod, length / 2
        if t == gt.mjGEOM_CAPSULE:  # the two caps: a sphere
            v_ball = 4.0 / 3.0 * math.pi * r**3
            across += SPHERE_CM * rho * v_ball
            axial = SPHERE_CM * rho * v_ball
            q += 0.5 * rho * SPHERE_CD * math.pi * r * r
            v, half_len = v + v_ball, half_len + r
        return v, np.array([across, across, axial]), np.array([q, q, 0.0]), np.array([r, r, half_len])
    if t in (gt.mjGEOM_SPHERE, gt.mjGEOM_ELLIPSOID):
        a = np.array([size[0]] * 3 if t == gt.mjGEOM_SPHERE else size[:3], dtype=float)
        v = 4.0 / 3.0 * math.pi * float(np.prod(a))
        section = math.pi * np.array([a[1] * a[2], a[0] * a[2], a[0] * a[1]])
        return v, np.full(3, SPHERE_CM * rho * v), 0.5 * rho * SPHERE_CD * section, a
    return 0.0, np.zeros(3), np.zeros(3), np.zeros(3)  # planes, height fields: no volume


def _geometry(model: mujoco.MjModel, params: Params) -> list[_Geometry]:
    out = [_Geometry() for _ in range(model.nbody)]
    for g in range(model.ngeom):
        v, added, quad, half = _geom_water(model, g, params)
        if v <= 0.0:
            continue
        b = out[int(model.geom_bodyid[g])]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        r = rot.reshape(3, 3)
        pos = np.array(model.geom_pos[g], dtype=float)
        b.volume += v
        b.moment += v * pos
        b.added += (r * r) @ added  # diag(R diag(d) R^T)
        b.quadratic += (r * r) @ quad
        reach = np.abs(r) @ half
        b.low, b.high = np.minimum(b.low, pos - reach), np.maximum(b.high, pos + reach)
    return out


def _vec3(x: FloatArray) -> tuple[float, float, float]:
    return (float(x[0]), float(x[1]), float(x[2]))


def watered_bodies(robot: UserRobot, params: Params) -> dict[str, Body]:
    """The water's design of each body the file does not water itself (body name -> its
    :class:`~aquawalk.quadruped.design.Body`, in the body's frame, the added mass per body axis)."""
    model = robot.model
    given = {
        n.name[len(BODY_FIELD_PREFIX) :] for n in robot.spec.numerics if n.name.startswith(BODY_FIELD_PREFIX)
    }
    geometry = _geometry(model, params)
    names = [_name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)]
    ours = [b for b in range(1, model.nbody) if names[b] not in given and geometry[b].volume > 0.0]
    total = sum(geometry[b].volume for b in ours)
    if not ours:
        raise RobotModelError(
            robot.path, "no body has a geom with a volume (box, cylinder, capsule, sphere, ellipsoid, mesh)"
        )
    displaced = params.robot.displaced_volume_m3 if params.robot.displaced_volume_m3 > 0.0 else total
    vc = params.quadruped.linear_drag_speed
    out: dict[str, Body] = {}
    for b in ours:
        geo = geometry[b]
        if model.body_mass[b] <= 0.0:
            raise RobotModelError(
                robot.path, f"body {names[b]!r} has geoms but no mass: the water needs its mass"
            )
        com = np.array(model.body_ipos[b], dtype=float)
        cob = geo.moment / geo.volume - com
        quad, added = _vec3(geo.quadratic), _vec3(geo.added)
        lin = _vec3(geo.quadratic * vc)
        _, ang_lin, ang_quad = strip_rotation(_vec3(geo.high - geo.low), added, lin, quad)
        out[names[b]] = Body(
            name=names[b],
            mass_kg=float(model.body_mass[b]),
            volume_m3=displaced * geo.volume / total,
            com=_vec3(com),
            cob=_vec3(cob),
            inertia=_vec3(model.body_inertia[b]),
            added_mass_kg=added,
            added_inertia=(0.0, 0.0, 0.0),
            cylinder=False,
            linear=lin,
            quadratic=quad,
            angular_linear=ang_lin,
            angular_quadratic=ang_quad,
        )
    return out


def carried_added_mass(b: Body) -> float:
    """The added mass a body carries in its body mass (isotropic in MuJoCo): its largest axis's."""
    return max(b.added_mass_kg)


def water_spec(robot: UserRobot, params: Params) -> mujoco.MjSpec:
    """The robot's spec with its water: each watered body's mass, inertia and ``gravcomp`` (its
    added mass carried, its buoyancy), its ``<custom>`` coefficients, the current and
    ``nuserdata``."""
    rho, g = params.fluid.density, params.fluid.gravity
    spec, model = robot.spec, robot.model
    bodies = watered_bodies(robot, params)
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO
    for name, b in bodies.items():
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        sb = spec.body(name)
        added = carried_added_mass(b)
        s = (b.mass_kg + added) / b.mass_kg
        sb.explicitinertial = True
        sb.mass = b.mass_kg + added
        sb.ipos = np.array(model.body_ipos[i], dtype=float)
        sb.iquat = np.array(model.body_iquat[i], dtype=float)
        sb.inertia = s * np.array(model.body_inertia[i], dtype=float)
        sb.fullinertia = np.full(6, np.nan)
        sb.gravcomp = carried_gravcomp(b.mass_kg, b.volume_m3, added, rho)
        spec.add_numeric(name=f"{BODY_FIELD_PREFIX}{name}", data=coefficient_floats(water_record(b, rho, g)))
    n_water = sum(1 for n in spec.numerics if n.name.startswith(BODY_FIELD_PREFIX))
    spec.nuserdata = max(int(spec.nuserdata), userdata_size(n_water))
    if not any(n.name == CURRENT_FIELD for n in spec.numerics):
        cur = params.current
        spec.add_numeric(name=CURRENT_FIELD, data=current_floats(cur.velocity, cur.pulses))
    return spec


def watered_xml(path: str | Path, params: Params) -> tuple[UserRobot, str]:
    """The checked robot and its watered MJCF (compiled once to be sure MuJoCo accepts it)."""
    robot = load(path, params)
    xml = water_spec(robot, params).to_xml()
    try:
        mujoco.MjModel.from_xml_string(xml)
    except Exception as err:
        raise RobotModelError(
            robot.path, f"the watered model does not compile: {_one_line(str(err))}"
        ) from None
    return robot, xml


def write_model(path: str | Path, params: Params, out_dir: str | Path) -> Path:
    """Write ``out_dir/robot.xml``, the watered copy of the robot's MJCF ``path``; return its path."""
    from ..files import write_text_atomic

    _, xml = watered_xml(path, params)
    return write_text_atomic(Path(out_dir) / "robot.xml", xml)


__all__ = [
    "FOOT_SUFFIX",
    "Leg",
    "RobotModelError",
    "UserRobot",
    "carried_added_mass",
    "load",
    "water_spec",
    "watered_bodies",
    "watered_xml",
    "write_model",
]
