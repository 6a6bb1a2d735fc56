"""MJCF of the planar biped on its boom, generated from :class:`~aquawalk.params.Params`.

Layout after mujoco_menagerie: ``robot.xml`` (the robot, with ``<default>`` classes) and
``scene.xml`` (floor, light, sky) that ``<include>``\\s it. :func:`compile_model` is a pure
function of the parameters, so that a controller can build its own model from the parameters
it believes and call ``mj_inverse`` on it (Eq 15).

Names (see :mod:`aquawalk.robot` for frames and signs):

- bodies ``trunk`` (with ``boom`` welded to it), ``leg{i}_upper`` (barrel), ``leg{i}_lower``
  (rod + foot), i in {1, 2};
- joints ``x``, ``z`` (slides of the trunk, world frame; qpos = trunk centre-of-mass position),
  ``Q{i}`` (hinge about -y: Q > 0 swings the foot forward), ``L{i}`` (slide along the leg;
  qpos = hip-to-sole distance in m); qpos order ``x, z, Q1, L1, Q2, L2``;
- actuators ``Q1, Q2, L1, L2`` (in that order; ctrl = valve command in [-1, 1]);
- contact geoms and touch sites ``leg{i}_heel``, ``leg{i}_toe``; floor geom ``floor``;
- sensors, in this order in ``sensordata``: ``imu_accel`` (3, accelerometer at the trunk),
  ``{Q1,Q2,L1,L2}_pos``, ``{...}_vel``, ``{...}_force`` (actuator force, N), then the touch
  sensors ``leg1_heel_touch``, ``leg1_toe_touch``, ``leg2_heel_touch``, ``leg2_toe_touch`` (N).

Hydrodynamic mass and buoyancy (in the model, never a force from the last acceleration: that is
unstable when m' is close to m, see docs/simulation.md):

- trunk and boom: dry mass in the body, ``gravcomp = 1 - lambda``; their added mass in the
  ``armature`` of the slides (x: ``body.added_mass + boom.added_mass``; z: the trunk's scaled by
  ``robot.trunk_added_mass_z_ratio``, plus the boom's);
- each leg part: mass ``m + m'`` in the body, ``gravcomp = 1 - m lambda / (m + m')`` so that its
  net weight stays ``m g lambda``; inertia that of a thin rod of that mass.

Damping and the Morison inertia of a time-varying current are applied as forces by
:mod:`aquawalk.sim.hydrodynamics`; MuJoCo's own fluid model is off (density 0).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from collections.abc import Mapping
from pathlib import Path

import mujoco

from ..errors import ParameterError
from ..params import Params
from ..robot import (
    actuator_constants,
    check_robot,
    mass_properties,
    standing_leg_length,
    trunk_pitch_hydrodynamics,
)
from . import thrusters

#: Integrator: the cylinders are stiff velocity sources (damping A^2/K_c), handled implicitly.
INTEGRATOR = "implicitfast"
DEFAULT_TIMESTEP_S = 0.001
#: Elliptic friction cone with a frictional-to-normal impedance ratio of 10: with MuJoCo's
#: defaults (pyramidal, impratio 1) a standing foot loaded by a -0.2 m/s current (about 10 N of a
#: 32 N friction capacity) crept 20 mm in 5 s; with these, 2 mm (measured, docs/simulation.md).
IMPRATIO = 10.0
_SENSOR_SITE_SCALE = 1.5
#: Joint names in qpos order on the boom mount (one-coordinate joints: qpos index = position here).
JOINT_NAMES: tuple[str, ...] = (
    "x",
    "z",
    "Q1",
    "L1",
    "Q2",
    "L2",
)
#: Joint names in qpos order on the free mount: the trunk's pitch and the two ankles added.
FREE_JOINT_NAMES: tuple[str, ...] = ("x", "z", "pitch", "Q1", "L1", "ankle1", "Q2", "L2", "ankle2")
#: Actuators (ctrl order) of each mount; the free mount's ankles come after the four cylinders.
BOOM_ACTUATORS: tuple[str, ...] = ("Q1", "Q2", "L1", "L2")
FREE_ACTUATORS: tuple[str, ...] = ("Q1", "Q2", "L1", "L2", "ankle1", "ankle2")


def joint_names(params: Params) -> tuple[str, ...]:
    """The model's joints in qpos (and qvel) order for ``robot.mount``."""
    return FREE_JOINT_NAMES if params.robot.mount == "free" else JOINT_NAMES


def actuator_names(params: Params) -> tuple[str, ...]:
    """The model's actuators in ctrl order for ``robot.mount``."""
    return FREE_ACTUATORS if params.robot.mount == "free" else BOOM_ACTUATORS


def _f(x: float) -> str:
    return f"{x:.9g}"


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _rod_inertia(mass: float, length: float, diameter: float) -> str:
    """Diagonal inertia of a solid cylinder along z about its centre of mass."""
    r2 = (0.5 * diameter) ** 2
    transverse = mass * (3.0 * r2 + length * length) / 12.0
    axial = max(0.5 * mass * r2, 1e-9)
    return _v(max(transverse, 1e-9), max(transverse, 1e-9), axial)


@dataclasses.dataclass(frozen=True)
class _Dims:
    """The masses, inertias and lengths :func:`robot_xml` writes (from the parameters)."""

    trunk_h: float
    trunk_inertia: str
    boom_len: float
    boom_inertia: str
    m_up: float
    m_foot: float
    m_lo: float
    gc_up: float
    gc_lo: float
    leg_d: float
    l0: float

    @classmethod
    def of(cls, params: Params) -> _Dims:
        r, leg, body = params.robot, params.robot.leg, params.body
        mp = mass_properties(params)
        trunk_h = 2.0 * (r.height - body.com_height)
        trunk_inertia = _v(
            body.mass * (r.width**2 + trunk_h**2) / 12.0,
            body.mass * (r.trunk_length**2 + trunk_h**2) / 12.0,
            body.mass * (r.trunk_length**2 + r.width**2) / 12.0,
        )
        boom_len = max(r.boom.wetted_length, 1e-3)
        m_up = mp.upper_leg_mass_kg + mp.upper_leg_added_mass_kg
        # free mount: the sole plate (its own body below the ankle) takes robot.leg.foot_mass out of
        # the rod + foot's dry mass; its net weight m g lambda is kept by its gravcomp (no added mass)
        m_foot = min(leg.foot_mass, 0.5 * mp.lower_leg_mass_kg) if r.mount == "free" else 0.0
        m_lo_dry = mp.lower_leg_mass_kg - m_foot
        m_lo = m_lo_dry + mp.lower_leg_added_mass_kg
        return cls(
            trunk_h=trunk_h,
            trunk_inertia=trunk_inertia,
            boom_len=boom_len,
            boom_inertia=_rod_inertia(max(r.boom.mass, 1e-6), boom_len, r.boom.diameter),
            m_up=m_up,
            m_foot=m_foot,
            m_lo=m_lo,
            gc_up=1.0 - mp.upper_leg_mass_kg * leg.buoyancy_factor / m_up if m_up > 0 else 0.0,
            gc_lo=1.0 - m_lo_dry * leg.buoyancy_factor / m_lo if m_lo > 0 else 0.0,
            leg_d=max(leg.diameter, 0.005),
            l0=standing_leg_length(params),
        )


def robot_xml(params: Params, *, locked: Mapping[str, float] | None = None) -> str:
    """The robot file (``robot.xml``): bodies, joints, actuators, sensors, default classes, and
    its water (:mod:`aquawalk.water.mjcf`).

    ``locked`` (for tests and checks): joint name -> value held by a near-hard equality
    constraint (impedance 0.9999), e.g. ``{"z": 0.7, "Q1": 0.0}``.
    """
    from ..water.mjcf import body_elements
    from .hydrodynamics import water_bodies

    check_robot(params)
    dims = _Dims.of(params)
    lines = ['<mujoco model="aquawalk_biped">', '  <compiler angle="radian" autolimits="true"/>']
    lines += _water_comment()
    lines += _visual_lines()
    lines += _defaults(params)
    lines += _trunk(params, dims)
    for i, y in ((1, params.robot.hip_spacing / 2), (2, -params.robot.hip_spacing / 2)):
        lines += _leg(params, dims, i, y)
    lines += ["    </body>", "  </worldbody>"]
    lines += _contacts_and_locks(params, dims, locked)
    lines += _actuators(params)
    lines += _sensors(params)
    lines += body_elements(water_bodies(params))
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


#: the offscreen framebuffer of the scene, pixels: room for every video the toolkit renders
#: (:data:`aquawalk.experiments.video.WIDTH` x ``HEIGHT``) and for ``mujoco.Renderer(m, 480, 800)``
#: or a 1080p frame
OFFSCREEN_WIDTH, OFFSCREEN_HEIGHT = 1920, 1080

#: colour of the slider-crank MuJoCo draws for each hip cylinder (``<visual><rgba slidercrank>``):
#: the transmission's 1 m (``robot.actuator.hip_rod_length``) rod is no part of the robot's body,
#: so it is hidden (alpha 0); an alpha of 1 shows it again
SLIDERCRANK_RGBA = (0.5, 0.3, 0.8, 0.0)


def _water_comment() -> list[str]:
    """The comment at the top of ``robot.xml`` that says where the water is (docs/simulation.md)."""
    return [
        "  <!-- The water: added mass and buoyancy are in the inertias and gravcomp below; drag, the",
        "       Morison term and the current are not MuJoCo's own fluid model (density 0) but aquawalk's",
        "       passive-force callback (mjcb_passive), which reads the <custom> fields aquawalk_water_*",
        "       and aquawalk_current and adds each body's wrench to qfrc_passive at every mj_step:",
        "         m = mujoco.MjModel.from_xml_path('scene.xml'); d = mujoco.MjData(m)",
        "         aquawalk.water.attach(m, d)   # then mujoco.mj_step(m, d) steps it in water",
        "       Without attach, added mass and buoyancy stay, and drag, Morison and the current go",
        "       (docs/simulation.md). The hips' slider-crank rods (the transmissions of actuators Q1, Q2)",
        "       have alpha 0 in <visual><rgba slidercrank>: MuJoCo draws a transmission whatever the",
        "       geom and actuator groups shown; set that alpha to 1 to see them. -->",
    ]


def noslip_attribute(params: Params) -> str:
    """The ``<option>`` attribute of ``[robot] contact_noslip_iterations`` (none when 0, MuJoCo's
    default): the no-slip solver run after the main one removes the soft friction's creep."""
    n = params.robot.contact_noslip_iterations
    return f' noslip_iterations="{n}"' if n > 0 else ""


def _visual_lines() -> list[str]:
    """``<visual>`` of the robot: the slider-crank rods hidden (:data:`SLIDERCRANK_RGBA`)."""
    return ["  <visual>", f'    <rgba slidercrank="{_v(*SLIDERCRANK_RGBA)}"/>', "  </visual>"]


def _defaults(params: Params) -> list[str]:
    """``<option>`` and the default classes."""
    rc, mu = params.robot.leg.contact_radius, params.body.friction
    a = params.robot.actuator
    lines: list[str] = []
    add = lines.append
    add(
        f'  <option timestep="{_f(DEFAULT_TIMESTEP_S)}" integrator="{INTEGRATOR}" '
        f'gravity="0 0 {_f(-params.fluid.gravity)}" density="0" viscosity="0" '
        f'cone="elliptic" impratio="{_f(IMPRATIO)}"{noslip_attribute(params)}/>'
    )
    add("  <default>")
    add('    <default class="biped">')
    add('      <geom contype="0" conaffinity="0" group="2" density="0"/>')
    add('      <joint limited="true"/>')
    add('      <default class="visual"><geom group="2" rgba="0.85 0.55 0.2 1"/></default>')
    add(
        f'      <default class="foot_contact"><geom type="sphere" size="{_f(rc)}" contype="0" '
        f'conaffinity="1" condim="3" friction="{_f(mu)} 0.005 0.0001" group="3" rgba="0.2 0.2 0.8 1"/>'
        "</default>"
    )
    add(
        f'      <default class="touch"><site type="sphere" size="{_f(rc * _SENSOR_SITE_SCALE)}" '
        'group="4"/></default>'
    )
    add('      <default class="cylinder">')
    add(
        '        <general dyntype="filter" gaintype="fixed" biastype="affine" ctrlrange="-1 1" '
        f'dynprm="{_f(a.valve_time_constant)}"/>'
    )
    add("      </default>")
    add("    </default>")
    add("  </default>")
    return lines


def _trunk(params: Params, dims: _Dims) -> list[str]:
    """The trunk (its slides, on the free mount its pitch) and the boom; the trunk's body stays open."""
    r, body = params.robot, params.body
    mp = mass_properties(params)
    z0 = body.com_height
    free = r.mount == "free"
    gc_trunk = 1.0 - body.buoyancy_factor
    gc_boom = 1.0 - r.boom.buoyancy_factor
    trunk_h, trunk_inertia, boom_len, boom_inertia = (
        dims.trunk_h,
        dims.trunk_inertia,
        dims.boom_len,
        dims.boom_inertia,
    )
    lines: list[str] = []
    add = lines.append
    add("  <worldbody>")
    add(f'    <body name="trunk" childclass="biped" pos="0 0 {_f(z0)}" gravcomp="{_f(gc_trunk)}">')
    arm_x = mp.trunk_added_mass_x_kg + mp.boom_added_mass_kg
    add(f'      <joint name="x" type="slide" axis="1 0 0" limited="false" armature="{_f(arm_x)}"/>')
    add(
        f'      <joint name="z" type="slide" axis="0 0 1" limited="false" ref="{_f(z0)}" '
        f'armature="{_f(mp.trunk_added_mass_z_kg + mp.boom_added_mass_kg)}"/>'
    )
    if free:
        # the boom holds only the sagittal plane: the trunk pitches about y at its centre of mass
        # (pitch > 0 leans the top forward); the water's added pitch inertia is the armature
        pitch_hydro = trunk_pitch_hydrodynamics(params)
        add(
            '      <joint name="pitch" type="hinge" axis="0 1 0" limited="false" '
            f'armature="{_f(pitch_hydro.added_inertia_kgm2)}"/>'
        )
    add(f'      <inertial pos="0 0 0" mass="{_f(body.mass)}" diaginertia="{trunk_inertia}"/>')
    add(
        '      <geom name="trunk" class="visual" type="box" '
        f'size="{_v(r.trunk_length / 2, r.width / 2, trunk_h / 2)}" rgba="0.9 0.9 0.9 1"/>'
    )
    add('      <site name="imu" pos="0 0 0" size="0.01"/>')
    lines.extend(thrusters.site_lines(params))  # none unless [thrust] enabled
    boom_y = r.width / 2 + boom_len / 2
    add(f'      <body name="boom" pos="0 {_f(boom_y)} 0" gravcomp="{_f(gc_boom)}">')
    add(f'        <inertial pos="0 0 0" mass="{_f(max(r.boom.mass, 1e-6))}" diaginertia="{boom_inertia}"/>')
    add(
        '        <geom name="boom" class="visual" type="cylinder" '
        f'size="{_v(max(r.boom.diameter, 0.005) / 2, boom_len / 2)}" zaxis="0 1 0" rgba="0.6 0.6 0.6 1"/>'
    )
    add("      </body>")
    return lines


def _leg(params: Params, dims: _Dims, i: int, y: float) -> list[str]:
    """Leg ``i`` at ``y``: barrel, rod, sole (on the free mount the ankle and its sole plate)."""
    r, leg = params.robot, params.robot.leg
    a = r.actuator
    free = r.mount == "free"
    rc, l0 = leg.contact_radius, dims.l0
    m_up, m_lo, m_foot, leg_d = dims.m_up, dims.m_lo, dims.m_foot, dims.leg_d
    gc_up, gc_lo, gc_foot = dims.gc_up, dims.gc_lo, 1.0 - leg.buoyancy_factor
    lines: list[str] = []
    add = lines.append
    hz = r.hip_offset_z
    # Fig 10 slider: cylinder fixed on the trunk along x, pin at radius r on the leg.
    add(
        f'      <site name="hip{i}_slider" pos="{_v(-a.hip_rod_length, y, hz - a.hip_lever_arm)}" '
        'zaxis="1 0 0" size="0.005"/>'
    )
    add(f'      <body name="leg{i}_upper" pos="{_v(0.0, y, hz)}" gravcomp="{_f(gc_up)}">')
    add(
        f'        <joint name="Q{i}" type="hinge" axis="0 -1 0" range="{_v(-leg.max_angle, leg.max_angle)}"/>'
    )
    add(
        f'        <inertial pos="0 0 {_f(-leg.upper_length / 2)}" mass="{_f(max(m_up, 1e-6))}" '
        f'diaginertia="{_rod_inertia(max(m_up, 1e-6), leg.upper_length, leg_d)}"/>'
    )
    add(
        f'        <geom name="leg{i}_barrel" class="visual" type="capsule" size="{_f(leg_d * 0.75)}" '
        f'fromto="0 0 0 0 0 {_f(-leg.upper_length)}"/>'
    )
    add(f'        <site name="hip{i}_crank" pos="0 0 {_f(-a.hip_lever_arm)}" size="0.005"/>')
    add(f'        <body name="leg{i}_lower" pos="0 0 {_f(-l0)}" gravcomp="{_f(gc_lo)}">')
    add(
        f'          <joint name="L{i}" type="slide" axis="0 0 -1" ref="{_f(l0)}" '
        f'range="{_v(leg.min_length, leg.max_length)}"/>'
    )
    add(
        f'          <inertial pos="0 0 {_f(leg.lower_length / 2)}" mass="{_f(max(m_lo, 1e-6))}" '
        f'diaginertia="{_rod_inertia(max(m_lo, 1e-6), leg.lower_length, leg_d)}"/>'
    )
    add(
        f'          <geom name="leg{i}_rod" class="visual" type="capsule" size="{_f(leg_d / 2)}" '
        f'fromto="0 0 {_f(rc)} 0 0 {_f(leg.lower_length)}" rgba="0.7 0.7 0.75 1"/>'
    )
    foot_len = leg.heel + leg.toe
    pad = "          "
    if free:
        # the ankle: a hinge at the sole's ankle point (the leg's kinematics are the boom
        # mount's), about -y like Q (a positive angle lifts the toe relative to the leg)
        pad = "            "
        foot_inertia = _v(
            m_foot * (0.04**2 + rc**2) / 12.0,
            m_foot * (foot_len**2 + rc**2) / 12.0,
            m_foot * (foot_len**2 + 0.04**2) / 12.0,
        )
        add(f'          <body name="leg{i}_foot" pos="0 0 0" gravcomp="{_f(gc_foot)}">')
        add(
            f'            <joint name="ankle{i}" type="hinge" axis="0 -1 0" '
            f'range="{_v(-a.ankle_range, a.ankle_range)}"/>'
        )
        add(
            f'            <inertial pos="{_v((leg.toe - leg.heel) / 2, 0.0, rc)}" mass="{_f(m_foot)}" '
            f'diaginertia="{foot_inertia}"/>'
        )
    add(
        f'{pad}<geom name="leg{i}_foot" class="visual" type="box" '
        f'size="{_v(foot_len / 2, 0.02, rc / 2)}" pos="{_v((leg.toe - leg.heel) / 2, 0.0, rc)}"/>'
    )
    for part, px in (("heel", -leg.heel), ("toe", leg.toe)):
        add(f'{pad}<geom name="leg{i}_{part}" class="foot_contact" pos="{_v(px, 0.0, rc)}"/>')
        add(f'{pad}<site name="leg{i}_{part}" class="touch" pos="{_v(px, 0.0, rc)}"/>')
    if free:
        add("          </body>")
    add("        </body>")
    add("      </body>")
    return lines


def _contacts_and_locks(params: Params, dims: _Dims, locked: Mapping[str, float] | None) -> list[str]:
    """The legs' excluded contacts and the locked joints' equalities."""
    free = params.robot.mount == "free"
    z0, l0 = params.body.com_height, dims.l0
    lines: list[str] = []
    add = lines.append
    add('  <contact><exclude body1="leg1_lower" body2="leg2_lower"/></contact>')
    if free:
        add('  <contact><exclude body1="leg1_foot" body2="leg2_foot"/></contact>')
    if locked:
        add("  <equality>")
        names = joint_names(params)
        ref = {"x": 0.0, "z": z0, "Q1": 0.0, "Q2": 0.0, "L1": l0, "L2": l0}
        ref.update(pitch=0.0, ankle1=0.0, ankle2=0.0)
        for name, value in locked.items():
            if name not in names:
                raise ParameterError("locked", name, f"must be a joint name ({', '.join(names)})")
            # MuJoCo's joint equality holds q - qpos0 = polycoef[0]; qpos0 is the joint's ref
            add(
                f'    <joint joint1="{name}" polycoef="{_f(value - ref[name])} 0 0 0 0" solref="0.002 1" '
                'solimp="0.9999 0.9999 0.001 0.5 2"/>'
            )
        add("  </equality>")
    return lines


def _actuators(params: Params) -> list[str]:
    """The cylinders (the hips' slider-cranks of Fig 10, the legs'), the free mount's ankles and
    the thrusters."""
    a = params.robot.actuator
    act = actuator_constants(params)
    free = params.robot.mount == "free"
    lines: list[str] = []
    add = lines.append
    add("  <actuator>")
    for i in (1, 2):
        c = act[f"Q{i}"]
        add(
            f'    <general name="Q{i}" class="cylinder" cranksite="hip{i}_crank" slidersite="hip{i}_slider" '
            f'cranklength="{_f(a.hip_rod_length)}" gainprm="{_f(c.max_force_n)}" '
            f'biasprm="0 0 {_f(-c.damping_nspm)}" forcerange="{_v(-c.max_force_n, c.max_force_n)}"/>'
        )
    for i in (1, 2):
        c = act[f"L{i}"]
        add(
            f'    <general name="L{i}" class="cylinder" joint="L{i}" gainprm="{_f(c.max_force_n)}" '
            f'biasprm="0 0 {_f(-c.damping_nspm)}" forcerange="{_v(-c.max_force_n, c.max_force_n)}"/>'
        )
    if free:
        # each ankle: a rotary actuator with the cylinders' law, torque = T (u_spool - w / w_max)
        # clamped to +-T (u in [-1, 1] through the same first-order valve)
        t_max, w_max = a.ankle_max_torque, a.ankle_max_speed
        for i in (1, 2):
            add(
                f'    <general name="ankle{i}" class="cylinder" joint="ankle{i}" gainprm="{_f(t_max)}" '
                f'biasprm="0 0 {_f(-t_max / w_max)}" forcerange="{_v(-t_max, t_max)}"/>'
            )
    lines.extend(thrusters.actuator_lines(params))  # none unless [thrust] enabled
    add("  </actuator>")
    return lines


def _sensors(params: Params) -> list[str]:
    """The prototype's sensors (Fig 9), then the experimenter's (the run log's truth columns)."""
    free = params.robot.mount == "free"
    lines: list[str] = []
    add = lines.append
    add("  <sensor>")
    add('    <accelerometer name="imu_accel" site="imu"/>')
    for name in ("Q1", "Q2", "L1", "L2"):
        add(f'    <jointpos name="{name}_pos" joint="{name}"/>')
    for name in ("Q1", "Q2", "L1", "L2"):
        add(f'    <jointvel name="{name}_vel" joint="{name}"/>')
    for name in ("Q1", "Q2", "L1", "L2"):
        add(f'    <actuatorfrc name="{name}_force" actuator="{name}"/>')
    for i in (1, 2):
        for part in ("heel", "toe"):
            add(f'    <touch name="leg{i}_{part}_touch" site="leg{i}_{part}"/>')
    if free:
        # appended after the boom mount's sensors, so that their addresses stay the same
        add('    <jointpos name="pitch_pos" joint="pitch"/>')
        add('    <gyro name="imu_gyro" site="imu"/>')
        for name in ("ankle1", "ankle2"):
            add(f'    <jointpos name="{name}_pos" joint="{name}"/>')
        for name in ("ankle1", "ankle2"):
            add(f'    <jointvel name="{name}_vel" joint="{name}"/>')
        for name in ("ankle1", "ankle2"):
            add(f'    <actuatorfrc name="{name}_force" actuator="{name}"/>')
    # the experimenter's sensors (the run log's truth columns; the controller never reads them)
    add('    <contact name="floor_contact" geom1="floor" data="found force pos" reduce="netforce"/>')
    for i in (1, 2):
        sole = f"leg{i}_foot" if free else f"leg{i}_lower"
        add(
            f'    <contact name="foot{i}_contact" geom1="floor" subtree2="leg{i}_lower" '
            'data="found force pos" reduce="netforce"/>'
        )
        add(f'    <framepos name="foot{i}_ankle" objtype="xbody" objname="{sole}"/>')
        add(f'    <framexaxis name="foot{i}_axis" objtype="xbody" objname="{sole}"/>')
        for part in ("heel", "toe"):
            add(f'    <framepos name="leg{i}_{part}_pos" objtype="site" objname="leg{i}_{part}"/>')
    if not free:
        add('    <torque name="boom_moment" site="imu"/>')
    add("  </sensor>")
    return lines


#: the stretch of floor the scene's camera frames, m (the paper's walk: 54 s at about 0.02 m/s)
WALK_FRAMED_M = 1.0
#: distance of the scene's side camera from the plane of motion, m
CAMERA_DISTANCE_M = 2.4
#: depth and half length of the water volume drawn in the scene (visual only), m
WATER_DEPTH_M = 1.5
WATER_HALF_LENGTH_M = 3.0


def scene_look(center: tuple[float, float, float], extent: float, azimuth: float, elevation: float) -> str:
    """A scene's ``<statistic>``, ``<visual>`` (the headlight, the free camera's azimuth and
    elevation in degrees, the offscreen buffer of the videos) and ``<asset>`` (sky, the floor's
    checker), the same for every robot's scene."""
    return f"""  <statistic center="{_v(*center)}" extent="{_f(extent)}"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="{_f(azimuth)}" elevation="{_f(elevation)}"
      offwidth="{OFFSCREEN_WIDTH}" offheight="{OFFSCREEN_HEIGHT}"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.2 0.4 0.6" rgb2="0 0.05 0.15" width="512" height="512"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.45 0.42 0.35"
      rgb2="0.35 0.33 0.28" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.1"/>
  </asset>"""


def scene_floor(friction: float) -> str:
    """A scene's light and floor (a plane at z = 0 with the sliding ``friction`` of ``body.friction``),
    the first lines of its ``<worldbody>``."""
    return f"""    <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="1" conaffinity="1"
      condim="3" friction="{_f(friction)} 0.005 0.0001"/>"""


def scene_xml(params: Params, robot_file: str = "robot.xml") -> str:
    """The scene file (``scene.xml``): includes the robot; floor with ``body.friction``, light, the
    water as a translucent visual-only volume, a side camera ``side`` that frames the walk and the
    keyframe ``standing`` (the pose :meth:`~aquawalk.sim.simulator.Simulator.reset` starts from)."""
    from ..water.mjcf import current_elements

    mu = params.body.friction
    lo = standing_leg_length(params)
    cx = WALK_FRAMED_M / 2
    cur = params.current
    current = "\n".join(current_elements(cur.velocity, cur.pulses))
    names = joint_names(params)
    pose = {"z": params.body.com_height, "L1": lo, "L2": lo}
    standing = [pose.get(n, 0.0) for n in names]
    return f"""<mujoco model="aquawalk_scene">
  <include file="{robot_file}"/>
{current}
{scene_look((0.0, 0.0, 0.45), 1.2, 90.0, -15.0)}
  <worldbody>
{scene_floor(mu)}
    <!-- the water, to see: visual only (no contact, no mass); buoyancy, added mass and damping
         are in the robot's model, not in this volume -->
    <geom name="water" type="box" pos="{_v(cx, 0.0, WATER_DEPTH_M / 2)}"
      size="{_v(WATER_HALF_LENGTH_M, 0.6, WATER_DEPTH_M / 2)}" rgba="0.2 0.5 0.85 0.12"
      contype="0" conaffinity="0" density="0" group="1"/>
    <!-- a fixed side view that frames the walk (about 1 m along +x) -->
    <camera name="side" mode="fixed" pos="{_v(cx, -CAMERA_DISTANCE_M, 0.55)}" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
  <keyframe>
    <!-- standing: feet flat under the hips, trunk at body.com_height (qpos: {" ".join(names)}) -->
    <key name="standing" qpos="{_v(*standing)}"/>
  </keyframe>
</mujoco>
"""


def write_model(params: Params, out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``out_dir/robot.xml`` and ``out_dir/scene.xml``; return their paths."""
    from ..files import write_text_atomic

    out = Path(out_dir)
    robot = write_text_atomic(out / "robot.xml", robot_xml(params))
    scene = write_text_atomic(out / "scene.xml", scene_xml(params))
    return robot, scene


def compile_model(params: Params, *, locked: Mapping[str, float] | None = None) -> mujoco.MjModel:
    """The scene (robot on the floor) compiled in memory; a pure function of ``params``.

    ``locked``: see :func:`robot_xml` (for checks; leave it out for the robot itself).
    The compiled model of each distinct MJCF is kept (:data:`COMPILED_CACHE_SIZE` of them per
    process) and a copy returned, so that the cases of a sweep that share a robot compile it once
    per worker; callers may change their copy (time step, flags).
    """
    return copy.copy(_compile_xml(scene_xml(params), robot_xml(params, locked=locked)))


#: how many distinct compiled models :func:`compile_model` keeps per process
COMPILED_CACHE_SIZE = 16


@functools.lru_cache(maxsize=COMPILED_CACHE_SIZE)
def _compile_xml(scene: str, robot: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(scene, {"robot.xml": robot.encode()})


def joint_qpos_index(model: mujoco.MjModel, name: str) -> int:
    """Address in ``qpos`` of joint ``name`` (all joints here have one coordinate)."""
    return int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)])


def joint_dof_index(model: mujoco.MjModel, name: str) -> int:
    """Address in ``qvel`` of joint ``name``."""
    return int(model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)])


__all__ = [
    "BOOM_ACTUATORS",
    "DEFAULT_TIMESTEP_S",
    "FREE_ACTUATORS",
    "FREE_JOINT_NAMES",
    "INTEGRATOR",
    "JOINT_NAMES",
    "OFFSCREEN_HEIGHT",
    "OFFSCREEN_WIDTH",
    "SLIDERCRANK_RGBA",
    "actuator_names",
    "compile_model",
    "joint_dof_index",
    "joint_names",
    "joint_qpos_index",
    "noslip_attribute",
    "robot_xml",
    "scene_xml",
    "write_model",
]
