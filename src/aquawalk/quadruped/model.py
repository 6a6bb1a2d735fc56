"""MJCF of the built-in quadruped twin, generated from :class:`~aquawalk.params.Params`
(``[quadruped]``; the design in docs/quadruped.md), watered by :mod:`aquawalk.water` as the biped is.

Layout as the biped's (:mod:`aquawalk.sim.model`): ``robot.xml`` (the robot, its water) and
``scene.xml`` (floor, light, the current, the keyframe ``standing``) that includes it.

Names:

- bodies ``trunk`` (hull and float) and, per leg ``k`` in ``fl fr hl hr`` (front/hind,
  left/right), ``{k}_hip`` (abduction link), ``{k}_thigh``, ``{k}_shank`` (with the foot);
- joints: ``x``, ``y``, ``z`` (slides of the trunk along the world's axes; qpos = the hull
  centre's position) and ``orientation`` (a ball at the hull centre; qpos its quaternion), then per
  leg ``{k}_abduction`` (about the trunk's x, positive: the foot outwards), ``{k}_hip`` and
  ``{k}_knee`` (about -y, positive: the foot forwards; the knee bends negative);
- actuators: one motor per leg joint, named as the joint (ctrl in [-1, 1], a fraction of the stall
  torque, see :class:`~aquawalk.params.quadruped.QuadrupedActuatorParams`);
- sensors: ``imu_quat`` (framequat), ``imu_gyro``, ``imu_accel`` at site ``imu`` (the trunk's
  centre of mass); ``flow_sensor_velocity`` (velocimeter at site ``flow_sensor`` on the nose, where
  the fluid-velocity sensor's sphere is mounted); ``{joint}_pos``, ``{joint}_vel``,
  ``{joint}_torque``; ``{k}_foot_touch`` (touch at site ``{k}_foot``); then the experimenter's
  ``{k}_foot_contact`` (contact with the floor: found, force, position) and ``{k}_foot_pos``.

Why three slides and a ball rather than a free joint: the trunk's added mass differs by a factor
of three between its axes (docs/quadruped.md), and MuJoCo's joint armature is one number per
joint; on the slides it is one per world axis (exact while the trunk is level), where a free joint
would make it isotropic. The links' added masses are in their body masses (isotropic, their
cross-flow values), as the biped's legs'; buoyancy is ``gravcomp`` (the net weight of each body
``(m - rho V) g``) and, the trunk's centre of buoyancy being above its centre of mass, the lift's
moment about it (:mod:`aquawalk.water.law`).
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Mapping
from pathlib import Path

import mujoco

from ..errors import ParameterError
from ..params import Params
from ..sim.model import noslip_attribute, scene_floor, scene_look
from ..water.law import KIND_BOX, KIND_CYLINDER
from ..water.mjcf import body_elements, current_elements
from .design import LEGS, Body, leg_bodies, leg_side, link_added_mass, trunk_body

TIMESTEP_S = 0.001
INTEGRATOR = "implicitfast"
#: the elliptic cone and impratio of the biped (docs/simulation.md, Contact)
IMPRATIO = 10.0
#: the leg joints of one leg, in qpos order
LEG_JOINTS: tuple[str, ...] = ("abduction", "hip", "knee")


def joint_names() -> tuple[str, ...]:
    """The leg joints (and actuators) in qpos order: ``fl_abduction, fl_hip, fl_knee, fr_...``."""
    return tuple(f"{k}_{j}" for k in LEGS for j in LEG_JOINTS)


def _f(x: float) -> str:
    return f"{x:.9g}"


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def standing_height(params: Params) -> float:
    """Height of the hull centre above the floor in the standing pose (feet under the hips)."""
    q, leg = params.quadruped, params.quadruped.leg
    drop = leg.thigh_length * math.cos(leg.stand_hip) + leg.shank_length * math.cos(
        leg.stand_hip + leg.stand_knee
    )
    return -q.hip_z + drop + leg.foot_radius


def standing_pose(params: Params) -> dict[str, float]:
    """The leg joints' angles of the standing pose."""
    leg = params.quadruped.leg
    return {
        f"{k}_{j}": v
        for k in LEGS
        for j, v in zip(LEG_JOINTS, (0.0, leg.stand_hip, leg.stand_knee), strict=True)
    }


def water_record(b: Body, rho: float, g: float) -> dict[str, object]:
    """One body's water coefficients (:data:`aquawalk.water.law.WATER_COEFFICIENTS`) from its design."""
    morison = tuple(rho * b.volume_m3 + m for m in b.added_mass_kg)
    return {
        "kind": KIND_CYLINDER if b.cylinder else KIND_BOX,
        "linear": b.linear,
        "quadratic": b.quadratic,
        "morison": morison,
        "angular_linear": b.angular_linear,
        "angular_quadratic": b.angular_quadratic,
        "buoyancy": b.buoyancy_n(rho, g),
        "cob": b.cob,
    }


def carried_gravcomp(mass_kg: float, volume_m3: float, added_kg: float, rho: float) -> float:
    """``gravcomp`` of a body that carries the added mass ``added_kg`` in its body mass: the added
    mass is in the body's mass and not in its weight, ``(m + m') g gc = (rho V + m') g``."""
    return (rho * volume_m3 + added_kg) / (mass_kg + added_kg)


def water_bodies(params: Params) -> dict[str, dict[str, object]]:
    """The water's coefficients of every body (:data:`aquawalk.water.law.WATER_COEFFICIENTS`)."""
    rho, g = params.fluid.density, params.fluid.gravity
    out = {"trunk": water_record(trunk_body(params), rho, g)}
    for k in LEGS:
        for b in leg_bodies(params, leg_side(k)[1]):
            out[f"{k}_{b.name}"] = water_record(b, rho, g)
    return out


def _check(params: Params) -> None:
    q = params.quadruped
    if q.hip_y + q.leg.hip_link_length <= q.leg.thigh_radius:
        raise ParameterError("quadruped.hip_y", q.hip_y, "the thighs of a left and a right leg would overlap")


def robot_xml(params: Params, *, held: Mapping[str, float] | None = None) -> str:
    """The robot file: bodies, joints, motors, sensors and the water.

    ``held`` (tests and checks): leg joint name -> angle (rad) held by a near-hard joint equality.
    """
    _check(params)
    q, rho = params.quadruped, params.fluid.density
    trunk = trunk_body(params)
    z0 = standing_height(params)
    lines = ['<mujoco model="aquawalk_quadruped">', '  <compiler angle="radian" autolimits="true"/>']
    lines += [
        "  <!-- The water: added mass and buoyancy are in the armatures, inertias and gravcomp below; drag,",
        "       the Morison term, the buoyancy's moment and the current are aquawalk's passive-force",
        "       callback (mjcb_passive), which reads the <custom> fields aquawalk_water_* and",
        "       aquawalk_current: m = mujoco.MjModel.from_xml_path('scene.xml'); d = mujoco.MjData(m);",
        "       aquawalk.water.attach(m, d); then mujoco.mj_step(m, d) steps it in water",
        "       (docs/quadruped.md, docs/simulation.md). -->",
    ]
    lines += _defaults(params)
    add = lines.append
    add("  <worldbody>")
    gc = rho * trunk.volume_m3 / trunk.mass_kg
    inertia = tuple(a + b for a, b in zip(trunk.inertia, trunk.added_inertia, strict=True))
    add(f'    <body name="trunk" childclass="quadruped" pos="0 0 {_f(z0)}" gravcomp="{_f(gc)}">')
    for axis, name, m in (("1 0 0", "x", 0), ("0 1 0", "y", 1), ("0 0 1", "z", 2)):
        ref = f' ref="{_f(z0)}"' if name == "z" else ""
        add(
            f'      <joint name="{name}" type="slide" axis="{axis}" limited="false"{ref} '
            f'armature="{_f(trunk.added_mass_kg[m])}"/>'
        )
    add('      <joint name="orientation" type="ball" limited="false"/>')
    add(f'      <inertial pos="{_v(*trunk.com)}" mass="{_f(trunk.mass_kg)}" diaginertia="{_v(*inertia)}"/>')
    add(
        '      <geom name="hull" class="visual" type="box" '
        f'size="{_v(q.hull_length / 2, q.hull_width / 2, q.hull_height / 2)}"/>'
    )
    add(
        f'      <geom name="float" class="visual" type="box" pos="0 0 {_f(q.float_elevation)}" '
        f'size="{_v(q.float_length / 2, q.float_width / 2, q.float_thickness / 2)}" rgba="0.95 0.8 0.1 1"/>'
    )
    add(f'      <site name="imu" pos="{_v(*trunk.com)}" size="0.01"/>')
    add(f'      <site name="flow_sensor" pos="{_v(q.hull_length / 2, 0.0, 0.0)}" size="0.01"/>')
    for k in LEGS:
        lines += _leg(params, k)
    add("    </body>")
    add("  </worldbody>")
    if held:
        names = joint_names()
        add("  <equality>")
        for name, value in held.items():
            if name not in names:
                raise ParameterError("held", name, f"must be a leg joint ({', '.join(names)})")
            add(
                f'    <joint joint1="{name}" polycoef="{_f(value)} 0 0 0 0" solref="0.002 1" '
                'solimp="0.9999 0.9999 0.001 0.5 2"/>'
            )
        add("  </equality>")
    lines += _actuators(params)
    lines += _sensors()
    lines += body_elements(water_bodies(params))
    add("</mujoco>")
    return "\n".join(lines) + "\n"


def _defaults(params: Params) -> list[str]:
    leg, mu = params.quadruped.leg, params.body.friction
    return [
        f'  <option timestep="{_f(TIMESTEP_S)}" integrator="{INTEGRATOR}" '
        f'gravity="0 0 {_f(-params.fluid.gravity)}" '
        f'density="0" viscosity="0" cone="elliptic" impratio="{_f(IMPRATIO)}"{noslip_attribute(params)}/>',
        "  <default>",
        '    <default class="quadruped">',
        '      <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.85 0.85 0.9 1"/>',
        '      <joint limited="true" damping="0"/>',
        '      <default class="visual"><geom group="2"/></default>',
        f'      <default class="foot"><geom type="sphere" size="{_f(leg.foot_radius)}" contype="0" '
        'conaffinity="1" '
        f'condim="3" friction="{_f(mu)} 0.005 0.0001" group="3" rgba="0.2 0.2 0.8 1"/></default>',
        '      <default class="motor">'
        '<general gaintype="fixed" biastype="affine" ctrlrange="-1 1"/></default>',
        "    </default>",
        "  </default>",
    ]


def _body_lines(pad: str, b: Body) -> list[str]:
    """The inertial and gravcomp of a link (its added mass in its body mass)."""
    added = link_added_mass(b)
    mass = b.mass_kg + added
    s = mass / b.mass_kg  # the added mass spread as the body's own
    return [
        f'{pad}<inertial pos="{_v(*b.com)}" mass="{_f(mass)}" '
        f'diaginertia="{_v(*(s * i for i in b.inertia))}"/>',
    ]


def _leg(params: Params, k: str) -> list[str]:
    q, leg, rho = params.quadruped, params.quadruped.leg, params.fluid.density
    sx, sy = leg_side(k)
    hip, thigh, shank = leg_bodies(params, sy)
    lines: list[str] = []
    add = lines.append

    def gc(b: Body) -> str:
        return _f(carried_gravcomp(b.mass_kg, b.volume_m3, link_added_mass(b), rho))

    add(f'      <body name="{k}_hip" pos="{_v(sx * q.hip_x, sy * q.hip_y, q.hip_z)}" gravcomp="{gc(hip)}">')
    add(
        f'        <joint name="{k}_abduction" type="hinge" axis="{_f(sy)} 0 0" '
        f'range="{_v(-leg.abduction_range, leg.abduction_range)}"/>'
    )
    lines += _body_lines("        ", hip)
    add(
        f'        <geom name="{k}_hip" class="visual" type="cylinder" size="{_f(leg.hip_link_radius)}" '
        f'fromto="0 0 0 0 {_f(sy * leg.hip_link_length)} 0"/>'
    )
    add(f'        <body name="{k}_thigh" pos="0 {_f(sy * leg.hip_link_length)} 0" gravcomp="{gc(thigh)}">')
    add(
        f'          <joint name="{k}_hip" type="hinge" axis="0 -1 0" '
        f'range="{_v(-leg.hip_range, leg.hip_range)}"/>'
    )
    lines += _body_lines("          ", thigh)
    add(
        f'          <geom name="{k}_thigh" class="visual" type="capsule" size="{_f(leg.thigh_radius)}" '
        f'fromto="0 0 0 0 0 {_f(-leg.thigh_length)}"/>'
    )
    add(f'          <body name="{k}_shank" pos="0 0 {_f(-leg.thigh_length)}" gravcomp="{gc(shank)}">')
    add(
        f'            <joint name="{k}_knee" type="hinge" axis="0 -1 0" '
        f'range="{_v(leg.knee_min, leg.knee_max)}"/>'
    )
    lines += _body_lines("            ", shank)
    add(
        f'            <geom name="{k}_shank" class="visual" type="capsule" size="{_f(leg.shank_radius)}" '
        f'fromto="0 0 0 0 0 {_f(-leg.shank_length)}"/>'
    )
    add(f'            <geom name="{k}_foot" class="foot" pos="0 0 {_f(-leg.shank_length)}"/>')
    add(
        f'            <site name="{k}_foot" type="sphere" pos="0 0 {_f(-leg.shank_length)}" '
        f'size="{_f(1.2 * leg.foot_radius)}" group="4"/>'
    )
    add("          </body>")
    add("        </body>")
    add("      </body>")
    return lines


def _actuators(params: Params) -> list[str]:
    a = params.quadruped.actuator
    limits = {
        "abduction": (a.abduction_max_torque, a.abduction_max_speed),
        "hip": (a.hip_max_torque, a.hip_max_speed),
        "knee": (a.knee_max_torque, a.knee_max_speed),
    }
    lines = [
        "  <actuator>",
        "    <!-- each joint's motor: torque = T_max (ctrl - qvel / w_max), within +-T_max: a DC motor's",
        "         torque-speed line, full torque at stall, none at the no-load speed w_max -->",
    ]
    for name in joint_names():
        t, w = limits[name.split("_", 1)[1]]
        lines.append(
            f'    <general name="{name}" class="motor" joint="{name}" gainprm="{_f(t)}" '
            f'biasprm="0 0 {_f(-t / w)}" forcerange="{_v(-t, t)}"/>'
        )
    lines.append("  </actuator>")
    return lines


def _sensors() -> list[str]:
    lines = ["  <sensor>"]
    add = lines.append
    add('    <framequat name="imu_quat" objtype="site" objname="imu"/>')
    add('    <gyro name="imu_gyro" site="imu"/>')
    add('    <accelerometer name="imu_accel" site="imu"/>')
    add('    <velocimeter name="flow_sensor_velocity" site="flow_sensor"/>')
    for kind, tag in (("pos", "jointpos"), ("vel", "jointvel")):
        for name in joint_names():
            add(f'    <{tag} name="{name}_{kind}" joint="{name}"/>')
    for name in joint_names():
        add(f'    <actuatorfrc name="{name}_torque" actuator="{name}"/>')
    for k in LEGS:
        add(f'    <touch name="{k}_foot_touch" site="{k}_foot"/>')
    # the experimenter's (truth), as the biped's run log reads them
    for k in LEGS:
        add(
            f'    <contact name="{k}_foot_contact" geom1="floor" geom2="{k}_foot" data="found force pos" '
            'reduce="netforce"/>'
        )
        add(f'    <framepos name="{k}_foot_pos" objtype="site" objname="{k}_foot"/>')
    add("  </sensor>")
    return lines


def scene_xml(params: Params, robot_file: str = "robot.xml") -> str:
    """The scene: the robot, the floor, the current, a camera and the keyframe ``standing``."""
    cur = params.current
    current = "\n".join(current_elements(cur.velocity, cur.pulses))
    pose = standing_pose(params)
    qpos = [0.0, 0.0, standing_height(params), 1.0, 0.0, 0.0, 0.0] + [pose[n] for n in joint_names()]
    mu = params.body.friction
    return f"""<mujoco model="aquawalk_quadruped_scene">
  <include file="{robot_file}"/>
{current}
{scene_look((0.0, 0.0, 0.3), 1.0, 120.0, -20.0)}
  <worldbody>
{scene_floor(mu)}
    <camera name="side" mode="fixed" pos="0.5 -1.6 0.6" xyaxes="1 0.3 0 -0.1 0.3 1"/>
  </worldbody>
  <keyframe>
    <!-- standing: the feet under the hips (qpos: x y z, the trunk's quaternion,
         {" ".join(joint_names())}) -->
    <key name="standing" qpos="{_v(*qpos)}"/>
  </keyframe>
</mujoco>
"""


def buoyancy_lever(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, float, float]:
    """The whole robot's centre of buoyancy minus its centre of (dry) mass, world axes, m, in
    ``data``'s pose (after ``mj_forward``): each water body's lift ``rho V g`` at its centre of
    buoyancy against each body's dry weight (its body mass less the added mass it carries)."""
    import numpy as np

    from ..water import model_water

    water = model_water(model)
    if water is None:
        raise ValueError("the model carries no water")
    g = -float(model.opt.gravity[2])
    lift, cob = 0.0, np.zeros(3)
    weight, com = 0.0, np.zeros(3)
    for k, name in enumerate(water.names):
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        b = water.bodies[k]
        rot = data.xmat[body].reshape(3, 3)
        lift += float(b["buoyancy"])
        cob += float(b["buoyancy"]) * (data.xipos[body] + rot @ b["cob"])
        # dry weight: what is not buoyancy nor the carried added mass in the body's gravcomp
        dry = float(model.body_mass[body]) * g * (1.0 - float(model.body_gravcomp[body])) + float(
            b["buoyancy"]
        )
        weight += dry
        com += dry * data.xipos[body]
    d = cob / lift - com / weight
    return float(d[0]), float(d[1]), float(d[2])


def write_model(params: Params, out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``out_dir/robot.xml`` and ``out_dir/scene.xml``; return their paths."""
    from ..files import write_text_atomic

    out = Path(out_dir)
    return (
        write_text_atomic(out / "robot.xml", robot_xml(params)),
        write_text_atomic(out / "scene.xml", scene_xml(params)),
    )


def compile_model(params: Params, *, held: Mapping[str, float] | None = None) -> mujoco.MjModel:
    """The scene compiled in memory (a copy of a cached compilation); ``held``: see :func:`robot_xml`."""
    return copy.copy(_compile(scene_xml(params), robot_xml(params, held=held)))


def standing_model(params: Params) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The scene compiled, its water attached, in the keyframe ``standing`` (after ``mj_forward``)."""
    from ..water import attach

    model = compile_model(params)
    data = mujoco.MjData(model)
    attach(model, data)
    mujoco.mj_resetDataKeyframe(model, data, model.key("standing").id)
    mujoco.mj_forward(model, data)
    return model, data


@functools.lru_cache(maxsize=8)
def _compile(scene: str, robot: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(scene, {"robot.xml": robot.encode()})


__all__ = [
    "LEG_JOINTS",
    "buoyancy_lever",
    "carried_gravcomp",
    "compile_model",
    "joint_names",
    "robot_xml",
    "scene_xml",
    "standing_height",
    "standing_model",
    "standing_pose",
    "water_bodies",
    "water_record",
    "write_model",
]
