"""The quadruped's walking controller (docs/quadruped.md, The controller).

Each physics step (1 kHz), from the robot's sensors (joint encoders, the IMU's orientation and
rate, the trunk's position from the legs' odometry; here read from the twin's state) and the flow
sensor:

1. **Pattern**: every ``[mpc] dt`` the paper's MPC of the Uzmp (Eq 9-12, Np and Nc of ``[mpc]``)
   runs once per horizontal axis on the whole robot's pendulum (:func:`whole_robot`: net
   weight, apparent mass, CoM height and every body's drag from the model), tracking the gait's
   Uzmp reference (:class:`~aquawalk.quadruped.gait.GaitPlan`) less the current's auxiliary Uzmp
   (Eq 14 in x and y, :meth:`~aquawalk.hydro.UnderwaterPendulum.uzmp_aux_xy`, the vector law): in
   a current the CoM is planned upstream so that the feet's centre of pressure stays where the
   gait wants it. Between samples the CoM plan follows the exact jerk step (Eq 10-11).
   With ``[quadruped.gait] method = "mpc-constrained"`` (``--method mpc-constrained``) the MPC of each axis is
   the biped's constrained one (:class:`~aquawalk.planning.mpc_constrained.ConstrainedMpcPlanner`,
   DAQP): its planned Uzmp kept, over the whole horizon, inside the box of the feet down
   (:meth:`~aquawalk.quadruped.gait.GaitPlan.support_box`) shrunk by ``uzmp_margin`` and shifted
   by the same Uzmp_aux (the model's Uzmp plus Uzmp_aux is the true one), so that a change of
   the flow is met no faster than the feet can carry.
2. **Swing legs**: a swinging foot follows its curve in the world (from its last foothold to the
   next, :meth:`~aquawalk.quadruped.gait.GaitPlan.foot_target`) wherever the trunk is: its target
   and velocity in the sensed trunk frame, joint targets by closed-form inverse kinematics
   (:mod:`aquawalk.quadruped.kinematics`), a joint servo ``kp (q_ref - q) + kd (qd_ref - qd)``
   (``[quadruped.gait] kp, kd``).
3. **Contact forces**: the wrench the feet down must give the robot, ``F = M a_plan + K_p (r_ref -
   r) + K_d (v_ref - v) - D(v_flow - v) + (0, 0, W)`` (apparent mass per axis times the CoM
   plan's acceleration; the trunk's position pulled to the plan at ``trunk_frequency`` with
   ``trunk_damping_ratio``; the whole robot's drag in the sensed flow, Eq 4 as a vector; the net
   weight), and the moment ``attitude_kp e_R + attitude_kd (w_ref - w)`` about the CoM (level,
   the path's heading), shared between the feet down by a QP with friction pyramids of
   ``friction_margin`` times the floor's friction (:func:`contact_qp`, the dense dual
   active-set solver of :mod:`aquawalk.control.qp`).
4. **Torques**: the stance legs are force-controlled (no joint servo: a stiff servo on four feet
   fights itself and slides them): ``tau = b - J^T f`` per stance leg, the swing legs ``b`` plus
   their servo, with ``b`` the legs' own weight less buoyancy and velocity terms (MuJoCo's
   ``qfrc_bias - qfrc_gravcomp``) and ``J`` the foot's contact-point Jacobian (the foot site's
   ``mj_jacSite`` moved to the contact point); the motor command ``u = tau / T_max + qd / w_max``
   (the motor's back-EMF line, :class:`~aquawalk.params.QuadrupedActuatorParams`), within [-1, 1].

The tick is compiled (:class:`QuadrupedController`): the laws above are written once, as
functions numba compiles into one call a tick over the named records :data:`CONTROL_CONSTANTS`,
:data:`CONTROL_STATE` and the sensors' (:mod:`aquawalk.quadruped.sensing`); ``[control]
compiled = false`` runs the same source as Python.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..bundles import BundleKind
from ..compiled import jitable, kernel, ready
from ..control.qp import QP_OPTIMAL, qp_solve
from ..hydro import UnderwaterPendulum
from ..hydro.uip import horizontal_damping
from ..numerics import rotation_log
from ..params import Params
from ..planning.mpc import MpcPlanner
from ..planning.mpc_constrained import ConstrainedMpcPlanner
from ..planning.planner import JerkModel, jerk_step
from ..records import f8, new_record, record_type
from ..water.callback import model_water
from ..water.law import KIND_CYLINDER
from .design import LEGS
from .gait import GaitPlan, box_of, foot_target_at, unicycle_pose, unicycle_velocity
from .kinematics import LEG_GEOMETRY, LegKinematics, leg_inverse, leg_jacobian
from .model import LEG_JOINTS
from .sensing import SENSE_FIELDS, QuadrupedSensing, read_sensors

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int_]


@dataclasses.dataclass(frozen=True)
class WholeRobot:
    """The whole robot as an Underwater Inverted Pendulum in x and y, from its model.

    ``pendulum``: net weight ``W``, apparent mass per axis, CoM height, every body's drag summed
    per axis (the vector law of Eq 4, 8, 14); ``com_offset``: the CoM from the trunk's origin in
    the trunk's frame (m), in the pose it was built in; ``morison_xy``: every body's Morison mass
    ``rho V + m'`` summed per world axis x, y (kg): the water's force on the robot in a current
    accelerating at ``a_f`` is ``morison_xy * a_f`` (:mod:`aquawalk.water.law`).
    """

    pendulum: UnderwaterPendulum
    com_offset: FloatArray
    morison_xy: FloatArray

    @property
    def net_weight_n(self) -> float:
        return self.pendulum.net_weight_n


@dataclasses.dataclass(frozen=True)
class LegLayout:
    """Where the controller finds a four-legged robot in its model, legs in the order of
    :data:`~aquawalk.quadruped.design.LEGS` (front left, front right, hind left, hind right).

    ``base``: the base body's id; ``base_dofs``: its translational dofs (x, y, z; world axes);
    per leg the joints' ``qadr`` (qpos) and ``dadr`` (dof) addresses, ``act`` the actuator of
    each joint; ``sites``: the feet's sites; ``foot_radius``: the foot's centre above the floor
    when down (m); ``foot_geoms``: the geoms that may touch the floor (the rest is a fall).
    """

    base: int
    base_dofs: tuple[int, int, int]
    qadr: tuple[IntArray, ...]
    dadr: tuple[IntArray, ...]
    act: tuple[IntArray, ...]
    sites: tuple[int, ...]
    foot_radius: float
    foot_geoms: frozenset[int]


def builtin_layout(model: mujoco.MjModel, params: Params) -> LegLayout:
    """The built-in quadruped's layout (:mod:`aquawalk.quadruped.model`)."""

    def ids(kind: str) -> tuple[IntArray, ...]:
        if kind == "act":
            return tuple(np.array([model.actuator(f"{k}_{j}").id for j in LEG_JOINTS]) for k in LEGS)
        field = "qposadr" if kind == "q" else "dofadr"
        return tuple(np.array([getattr(model.joint(f"{k}_{j}"), field)[0] for j in LEG_JOINTS]) for k in LEGS)

    dofs = tuple(int(model.joint(a).dofadr[0]) for a in ("x", "y", "z"))
    return LegLayout(
        base=model.body("trunk").id,
        base_dofs=(dofs[0], dofs[1], dofs[2]),
        qadr=ids("q"),
        dadr=ids("d"),
        act=ids("act"),
        sites=tuple(model.site(f"{k}_foot").id for k in LEGS),
        foot_radius=params.quadruped.leg.foot_radius,
        foot_geoms=frozenset(model.geom(f"{k}_foot").id for k in LEGS),
    )


def check_actuators(model: mujoco.MjModel, act: IntArray) -> None:
    """Refuse actuators whose force is not affine in ``ctrl`` (what :func:`actuator_controls`
    inverts): a fixed gain, an affine bias (or none), a joint transmission."""
    for a in (int(i) for i in act):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
        if int(model.actuator_gaintype[a]) != int(mujoco.mjtGain.mjGAIN_FIXED) or int(
            model.actuator_biastype[a]
        ) not in (
            int(mujoco.mjtBias.mjBIAS_NONE),
            int(mujoco.mjtBias.mjBIAS_AFFINE),
        ):
            raise ValueError(
                f"actuator {name!r}: only fixed-gain, affine-bias actuators (motor, position, ...)"
            )
        if int(model.actuator_dyntype[a]) != int(mujoco.mjtDyn.mjDYN_NONE):
            raise ValueError(f"actuator {name!r}: actuator dynamics (filters, integrators) are not supported")
        if model.actuator_gainprm[a, 0] == 0.0 or model.actuator_gear[a, 0] == 0.0:
            raise ValueError(f"actuator {name!r}: zero gain or gear")


def actuator_controls(
    model: mujoco.MjModel, data: mujoco.MjData, act: IntArray, tau: FloatArray
) -> FloatArray:
    """The controls that make the actuators ``act`` give the joint torques ``tau`` (N m):
    :func:`motor_controls` (see there), returned rather than written into ``data.ctrl``."""
    act = np.asarray(act, dtype=np.int64)
    ctrl = np.zeros(model.nu)
    motor_controls(
        model.actuator_gear, model.actuator_biasprm, model.actuator_gainprm, model.actuator_ctrlrange,
        model.actuator_ctrllimited, data.actuator_length, data.actuator_velocity, act,
        np.asarray(tau, dtype=float), ctrl,
    )  # fmt: skip
    return np.asarray(ctrl[act])


@jitable
def motor_controls(
    gear: FloatArray, biasprm: FloatArray, gainprm: FloatArray, ctrlrange: FloatArray,
    ctrllimited: NDArray[np.uint8], length: FloatArray, velocity: FloatArray, act: IntArray,
    tau: FloatArray, ctrl: FloatArray,
) -> None:  # fmt: skip
    """Into ``ctrl[act]``: the controls that make the actuators ``act`` give the joint torques
    ``tau`` (N m), MuJoCo's affine actuator ``force = g ctrl + b0 + b1 length + b2 velocity`` and
    ``tau = gear force`` inverted, within each actuator's control range (MuJoCo's model arrays
    ``actuator_gear``, ``_biasprm``, ``_gainprm``, ``_ctrlrange``, ``_ctrllimited``; the data's
    ``actuator_length``, ``_velocity``). The built-in motor (``g = T_max``, ``b2 = -T_max /
    w_max``) gives ``tau / T_max + qd / w_max``; a position servo (``g = kp``, ``b1 = -kp``)
    gives ``q + tau / kp``."""
    for k in range(act.size):
        a = act[k]
        force = tau[k] / gear[a, 0] - biasprm[a, 0] - biasprm[a, 1] * length[a] - biasprm[a, 2] * velocity[a]
        u = force / gainprm[a, 0]
        if ctrllimited[a] != 0:
            u = min(max(u, ctrlrange[a, 0]), ctrlrange[a, 1])
        ctrl[a] = u


def whole_robot(
    model: mujoco.MjModel, data: mujoco.MjData, params: Params, layout: LegLayout | None = None
) -> WholeRobot:
    """The whole robot's pendulum in the pose of ``data`` (the standing pose; after mj_forward).

    Net weight ``sum m_b g (1 - gravcomp_b)`` (the model's buoyancy); apparent mass along an axis
    ``sum m_b`` (the links carry their added mass in their mass) plus the trunk slide's armature;
    drag along a world axis ``e``: per body axis ``i`` of a box ``sum_i R_ei^2 X_i``, a cylinder's
    cross-flow ``X (1 - R_ez^2)`` (``R`` the body's orientation); the Morison mass along ``e``,
    every body's ``sum_i R_ei^2 M_i`` (the term is per body axis for a cylinder too).
    """
    water = model_water(model)
    if water is None:
        raise ValueError("the model carries no water")
    lay = layout if layout is not None else builtin_layout(model, params)
    g = params.fluid.gravity
    trunk = lay.base
    bodies = [b for b in range(model.nbody) if model.body_rootid[b] == model.body_rootid[trunk]]
    mass = float(sum(model.body_mass[b] for b in bodies))
    net = float(sum(model.body_mass[b] * g * (1.0 - model.body_gravcomp[b]) for b in bodies))
    lin = np.zeros(2)
    quad = np.zeros(2)
    morison = np.zeros(2)
    for rec in water.bodies:
        r = data.xmat[int(rec["body"])].reshape(3, 3)
        for e in range(2):
            morison[e] += float(np.dot(r[e] ** 2, rec["morison"]))
            if rec["kind"] == KIND_CYLINDER:
                share = 1.0 - r[e, 2] ** 2
                lin[e] += share * rec["linear"][0]
                quad[e] += share * rec["quadratic"][0]
            else:
                lin[e] += float(np.dot(r[e] ** 2, rec["linear"]))
                quad[e] += float(np.dot(r[e] ** 2, rec["quadratic"]))
    armature = [float(model.dof_armature[lay.base_dofs[a]]) for a in range(2)]
    com = data.subtree_com[trunk]
    pendulum = UnderwaterPendulum(
        mass=mass,
        added_mass=armature[0],
        com_height=float(com[2]),
        buoyancy_factor=net / (mass * g),
        linear_damping=float(lin[0]),
        quadratic_damping=float(quad[0]),
        friction=params.body.friction,
        gravity=g,
        lateral_linear_damping=float(lin[1]),
        lateral_quadratic_damping=float(quad[1]),
        lateral_added_mass=armature[1],
    )
    rot = data.xmat[trunk].reshape(3, 3)
    return WholeRobot(pendulum, np.asarray(rot.T @ (com - data.xpos[trunk])), morison)


def contact_forces(
    points: FloatArray, com: FloatArray, wrench: FloatArray, mu: float, fz_min: float = 1.0
) -> FloatArray:
    """Ground forces on the feet down (n, 3), N, that best give ``wrench`` = (force, moment about
    ``com``): :func:`contact_qp` (see there) from Python."""
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    out = np.zeros_like(pts)
    contact_qp(pts, np.asarray(com, dtype=float), np.asarray(wrench, dtype=float), mu, fz_min, out)
    return out


#: the most iterations of the contact QP's solver (each adds or drops one constraint)
CONTACT_QP_ITERATIONS = 100
#: a one-sided row's absent bound
_NO_BOUND = 1e30


@jitable
def contact_qp(
    points: FloatArray, com: FloatArray, wrench: FloatArray, mu: float, fz_min: float, out: FloatArray
) -> int:
    """Ground forces on the feet down (``out``, n x 3, N) that best give ``wrench`` = (force,
    moment about ``com``) within friction pyramids ``|f_x|, |f_y| <= mu f_z`` and ``f_z >=
    fz_min`` (``points``: the feet's contact points, world, m); the solver's exit flag.

    ``min |A f - w|^2_W + 1e-4 |f|^2`` with ``A = [I ... ; [p_k - c]x ...]``, moments weighted
    100 (a moment of 1 N m is a force of about 1 N at 0.1 m); solved by the dense dual active-set
    solver of :mod:`aquawalk.control.qp` (the biped's sole QP's). A failed solve gives the least
    squares forces of the wrench alone.
    """
    n = points.shape[0]
    nx = 3 * n
    a = np.zeros((6, nx))
    for k in range(n):
        r0, r1, r2 = points[k, 0] - com[0], points[k, 1] - com[1], points[k, 2] - com[2]
        c = 3 * k
        a[0, c], a[1, c + 1], a[2, c + 2] = 1.0, 1.0, 1.0
        a[3, c + 1], a[3, c + 2] = -r2, r1
        a[4, c], a[4, c + 2] = r2, -r0
        a[5, c], a[5, c + 1] = -r1, r0
    w = np.array([1.0, 1.0, 1.0, 100.0, 100.0, 100.0])
    h = np.zeros((nx, nx))
    f = np.zeros(nx)
    for i in range(nx):
        for j in range(nx):
            acc = 0.0
            for e in range(6):
                acc += a[e, i] * w[e] * a[e, j]
            h[i, j] = acc + (1e-4 if i == j else 0.0)
        acc = 0.0
        for e in range(6):
            acc += a[e, i] * w[e] * wrench[e]
        f[i] = -acc
    rows = np.zeros((5 * n, nx))
    upper = np.full(nx + 5 * n, _NO_BOUND)
    lower = np.full(nx + 5 * n, -_NO_BOUND)
    for k in range(n):
        c = 3 * k
        for j in range(4):
            ax = 0 if j < 2 else 1
            rows[5 * k + j, c + ax] = 1.0 if j % 2 == 0 else -1.0
            rows[5 * k + j, c + 2] = -mu
            upper[nx + 5 * k + j] = 0.0
        rows[5 * k + 4, c + 2] = 1.0
        lower[nx + 5 * k + 4] = fz_min
    x = np.zeros(nx)
    flag = qp_solve(h, f, rows, upper, lower, x, CONTACT_QP_ITERATIONS)
    if flag < QP_OPTIMAL:
        x = np.linalg.lstsq(a, wrench, rcond=-1.0)[0]
    for k in range(n):
        for e in range(3):
            out[k, e] = x[3 * k + e]
    return flag


class Kinematics(Protocol):
    """A leg's kinematics in the base's frame: the joint angles that put the foot's centre at a
    point, and the Jacobian of the foot's centre in the joint angles (3 x n)."""

    def inverse(self, leg: int, foot: FloatArray) -> FloatArray: ...

    def jacobian(self, leg: int, angles: FloatArray) -> FloatArray: ...


#: the controller's constants (a robot's: its pendulum, gains, gait, path)
CONTROL_CONSTANTS = record_type(
    (
        f8("height", doc="the trunk origin's height held, m"),
        f8("foot_height", doc="a foot's centre above the floor when down, m"),
        f8("swing_height", doc="a swing's rise at mid-swing, m"),
        f8("kp", doc="a swinging leg's joint servo stiffness, N m/rad"),
        f8("kd", doc="a swinging leg's joint servo damping, N m s/rad"),
        f8("mu", doc="the friction pyramids' coefficient (friction_margin x the floor's)"),
        f8("stance_kp", doc="a stance foot's pull to its hold, N/m"),
        f8("stance_kd", doc="its damping, N s/m"),
        f8("stance_slack", doc="the distance from the hold within which nothing pulls, m"),
        f8("attitude_kp", doc="the trunk's attitude stiffness, N m/rad"),
        f8("attitude_kd", doc="its damping, N m s/rad"),
        f8("mass", 3, "apparent mass per world axis x, y, z, kg"),
        f8("kp_pos", 3, "the trunk's position servo per axis, N/m"),
        f8("kd_pos", 3, "its damping per axis, N s/m"),
        f8("net_weight", doc="the whole robot's weight less buoyancy, N"),
        f8("damping_lin", 2, "the whole robot's linear damping along x, y (Eq 4), N s/m"),
        f8("damping_quad", 2, "its quadratic damping along x, y, N s^2/m^2"),
        f8("morison", 2, "its Morison mass along x, y, kg"),
        f8("flow_ff", doc="1: the Morison force of an accelerating flow fed forward"),
        f8("closed_form", doc="1: the legs' kinematics in closed form inside the tick"),
        f8("path", 6, "the nominal motion: speed, yaw rate, t0, x0, y0, yaw0"),
        f8("rate", 2, "the in-water pendulum's rate omega along x, y, 1/s"),
        f8("step_gain", doc="a foothold's move at lift-off per metre of DCM error"),
        f8("step_max", doc="the largest move of a foothold, m"),
    )
)

#: the controller's state between ticks
CONTROL_STATE = record_type(
    (
        f8("sample_state", (2, 3), "the CoM plan (x, x', x'') per axis at the last MPC sample"),
        f8("jerk", 2, "the MPC's jerk per axis since the last sample, m/s^3"),
        f8("last_sample", doc="the last MPC sample's time, s"),
        f8("plan", (2, 3), "the CoM plan at this tick, per axis"),
        f8("yaw_ref", doc="the path's heading at this tick, rad"),
        f8("wz_ref", doc="its rate, rad/s"),
    )
)

CONTROL_BUNDLE = BundleKind(
    "QuadrupedControlBundle",
    (
        *SENSE_FIELDS,
        "consts", "state", "geometry",
        "lift", "land", "start", "end", "count", "feet0",
        "stance", "hold", "forces", "local", "rel", "q_ref", "qd_ref", "att_err",
        "leg_start", "qadr", "dadr", "act", "sites", "jacp", "jacr",
        "site_xpos", "qfrc_bias", "qfrc_gravcomp", "gear", "biasprm", "gainprm", "ctrlrange",
        "ctrllimited", "actuator_length", "actuator_velocity", "ctrl",
    ),
    __name__,
)  # fmt: skip


@jitable
def attitude_reference(b: Any, t: float) -> None:
    """The path's heading and its rate at ``t`` (s) and the attitude's error ``att_err``, the
    rotation vector of ``R_ref R^T`` (R_ref the heading about z, R the sensed orientation)."""
    c, s, r = b.consts[0], b.state[0], b.reading[0]
    pc = c["path"]
    _, _, yaw = unicycle_pose(pc[0], pc[1], pc[2], pc[3], pc[4], pc[5], t)
    _, _, wz = unicycle_velocity(pc[0], pc[1], pc[2], pc[5], t)
    s["yaw_ref"], s["wz_ref"] = yaw, wz
    cy, sy = math.cos(yaw), math.sin(yaw)
    rot = r["rot"]
    err = np.empty((3, 3))
    for j in range(3):
        err[0, j] = cy * rot[j, 0] - sy * rot[j, 1]
        err[1, j] = sy * rot[j, 0] + cy * rot[j, 1]
        err[2, j] = rot[j, 2]
    rotation_log(err, b.att_err)


@jitable
def plan_targets(b: Any, t: float) -> None:
    """The tick's plan at ``t`` (s), after the reading: the CoM plan (Eq 10-11, the jerk held
    since the last MPC sample), each foot down or swinging, a swinging foot's target and
    velocity in the sensed trunk frame (``local``, ``rel``) and, with the closed-form kinematics,
    its joints' targets (:func:`joint_rates`)."""
    c, s, r = b.consts[0], b.state[0], b.reading[0]
    tau = t - s["last_sample"]
    for axis in range(2):
        ss = s["sample_state"][axis]
        x, xd, xdd = jerk_step(ss[0], ss[1], ss[2], s["jerk"][axis], tau)
        s["plan"][axis, 0], s["plan"][axis, 1], s["plan"][axis, 2] = x, xd, xdd
    rot = r["rot"]
    origin, vel, omega = r["origin"], r["vel"], r["omega"]
    pos, fvel, d, w = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    jac, angles, rates = np.empty((3, 3)), np.empty(3), np.empty(3)
    for i in range(b.stance.size):
        swinging = foot_target_at(
            b.lift[i], b.land[i], b.start[i], b.end[i], b.count[i], b.feet0[i], t, c["foot_height"],
            c["swing_height"], pos, fvel,
        )  # fmt: skip
        if b.stance[i] != 0.0 and swinging:
            b.hold[i, 0] = math.nan  # lifted: its next hold is where it lands
            if c["step_gain"] > 0.0:  # its foothold committed: moved by the DCM's error
                commit_foothold(b, i, t)
                foot_target_at(
                    b.lift[i], b.land[i], b.start[i], b.end[i], b.count[i], b.feet0[i], t,
                    c["foot_height"], c["swing_height"], pos, fvel,
                )  # fmt: skip
        b.stance[i] = 0.0 if swinging else 1.0
        if not swinging:
            continue
        # a swinging foot goes where the plan wants it in the world, wherever the trunk is
        for e in range(3):
            d[e] = pos[e] - origin[e]
        w[0] = fvel[0] - vel[0] - (omega[1] * d[2] - omega[2] * d[1])
        w[1] = fvel[1] - vel[1] - (omega[2] * d[0] - omega[0] * d[2])
        w[2] = fvel[2] - vel[2] - (omega[0] * d[1] - omega[1] * d[0])
        for e in range(3):
            b.local[i, e] = rot[0, e] * d[0] + rot[1, e] * d[1] + rot[2, e] * d[2]
            b.rel[i, e] = rot[0, e] * w[0] + rot[1, e] * w[1] + rot[2, e] * w[2]
        if c["closed_form"] != 0.0:
            leg_inverse(b.geometry, i, b.local[i], angles)
            leg_jacobian(b.geometry, i, angles, jac)
            joint_rates(jac, b.rel[i], rates)
            k0 = b.leg_start[i]
            for k in range(3):
                b.q_ref[k0 + k], b.qd_ref[k0 + k] = angles[k], rates[k]


@jitable
def commit_foothold(b: Any, leg: int, t: float) -> None:
    """The foothold of the swing of ``leg`` lifting off at ``t`` (s), committed: the gait's moved
    by ``step_gain`` times the sensed DCM's error from the plan's, ``xi = c + c' / omega`` per
    axis (the in-water pendulum's capture point: a CoM running ahead of its plan is caught by a
    step as far ahead), the move at most ``step_max`` long; the next swing of the leg starts from
    it. Once committed a foothold never moves."""
    c, s, r = b.consts[0], b.state[0], b.reading[0]
    j = np.searchsorted(b.lift[leg, : b.count[leg]], t, side="right") - 1
    if j < 0:
        return
    plan, rate = s["plan"], c["rate"]
    dx = c["step_gain"] * ((r["com"][0] - plan[0, 0]) + (r["vel"][0] - plan[0, 1]) / rate[0])
    dy = c["step_gain"] * ((r["com"][1] - plan[1, 0]) + (r["vel"][1] - plan[1, 1]) / rate[1])
    size = math.hypot(dx, dy)
    if size > c["step_max"]:
        dx, dy = dx * c["step_max"] / size, dy * c["step_max"] / size
    b.end[leg, j, 0] += dx
    b.end[leg, j, 1] += dy
    if j + 1 < b.count[leg]:
        b.start[leg, j + 1, 0], b.start[leg, j + 1, 1] = b.end[leg, j, 0], b.end[leg, j, 1]


@jitable
def joint_rates(jac: FloatArray, foot_vel: FloatArray, out: FloatArray) -> None:
    """The joint rates (rad/s, into ``out``) that move a foot at ``foot_vel`` (trunk frame, m/s)
    through the leg's 3 x 3 Jacobian ``jac``: ``jac^-1 foot_vel`` by Cramer's rule, or the least
    squares (minimum norm) rates where the leg is near singular (straight)."""
    c00 = jac[1, 1] * jac[2, 2] - jac[1, 2] * jac[2, 1]
    c01 = jac[1, 2] * jac[2, 0] - jac[1, 0] * jac[2, 2]
    c02 = jac[1, 0] * jac[2, 1] - jac[1, 1] * jac[2, 0]
    det = jac[0, 0] * c00 + jac[0, 1] * c01 + jac[0, 2] * c02
    scale = 0.0
    for i in range(3):
        for j in range(3):
            scale = max(scale, abs(jac[i, j]))
    if abs(det) <= 1e-9 * scale * scale * scale:
        x = np.linalg.lstsq(jac, foot_vel.copy(), rcond=-1.0)[0]
        for i in range(3):
            out[i] = x[i]
        return
    c10 = jac[0, 2] * jac[2, 1] - jac[0, 1] * jac[2, 2]
    c11 = jac[0, 0] * jac[2, 2] - jac[0, 2] * jac[2, 0]
    c12 = jac[0, 1] * jac[2, 0] - jac[0, 0] * jac[2, 1]
    c20 = jac[0, 1] * jac[1, 2] - jac[0, 2] * jac[1, 1]
    c21 = jac[0, 2] * jac[1, 0] - jac[0, 0] * jac[1, 2]
    c22 = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
    v0, v1, v2 = foot_vel[0], foot_vel[1], foot_vel[2]
    out[0] = (c00 * v0 + c10 * v1 + c20 * v2) / det
    out[1] = (c01 * v0 + c11 * v1 + c21 * v2) / det
    out[2] = (c02 * v0 + c12 * v1 + c22 * v2) / det


@jitable
def leg_torques(b: Any) -> None:
    """The second half of a tick (after the attitude error ``att_err`` and the stance feet's
    Jacobians at their sites, ``jacp``/``jacr``, from MuJoCo): the contact wrench, its share
    between the feet down (:func:`contact_qp`), the legs' torques and the motors' commands
    into ``ctrl`` (see the module)."""
    c, s, r = b.consts[0], b.state[0], b.reading[0]
    nj = b.qadr.size
    taus = np.empty(nj)
    for k in range(nj):
        taus[k] = b.qfrc_bias[b.dadr[k]] - b.qfrc_gravcomp[b.dadr[k]]
    n = b.stance.size
    for i in range(n):
        if b.stance[i] == 0.0:
            for k in range(b.leg_start[i], b.leg_start[i + 1]):
                taus[k] += c["kp"] * (b.q_ref[k] - b.qpos_read[b.qadr[k]]) + c["kd"] * (
                    b.qd_ref[k] - b.qvel_read[b.dadr[k]]
                )
        for e in range(3):
            b.forces[i, e] = 0.0
    down = np.flatnonzero(b.stance != 0.0)
    if down.size > 0:
        origin, vel, omega, com, plan = r["origin"], r["vel"], r["omega"], r["com"], s["plan"]
        flow, flow_acc = r["flow"], r["flow_acc"]
        # the wrench the feet down must give: the plan's motion, the water, the net weight, and
        # the trunk's pose and rate pulled to the reference
        lin, quad = c["damping_lin"], c["damping_quad"]
        wx, wy = horizontal_damping(flow[0] - vel[0], flow[1] - vel[1], lin[0], lin[1], quad[0], quad[1])
        if c["flow_ff"] != 0.0:  # the Morison force of an accelerating flow
            wx += c["morison"][0] * flow_acc[0]
            wy += c["morison"][1] * flow_acc[1]
        wrench = np.empty(6)
        origin_ref = (plan[0, 0] - (com[0] - origin[0]), plan[1, 0] - (com[1] - origin[1]), c["height"])
        vel_ref = (plan[0, 1], plan[1, 1], 0.0)
        acc_ref = (plan[0, 2], plan[1, 2], 0.0)
        water = (wx, wy, 0.0)
        lift = (0.0, 0.0, c["net_weight"])
        rate_ref = (0.0, 0.0, s["wz_ref"])
        for e in range(3):
            wrench[e] = (
                c["mass"][e] * acc_ref[e] + c["kp_pos"][e] * (origin_ref[e] - origin[e])
                + c["kd_pos"][e] * (vel_ref[e] - vel[e]) - water[e] + lift[e]
            )  # fmt: skip
            wrench[3 + e] = c["attitude_kp"] * b.att_err[e] + c["attitude_kd"] * (rate_ref[e] - omega[e])
        rad = c["foot_height"]
        points = np.empty((down.size, 3))
        for j in range(down.size):
            site = b.sites[down[j]]
            points[j, 0], points[j, 1] = b.site_xpos[site, 0], b.site_xpos[site, 1]
            points[j, 2] = b.site_xpos[site, 2] - rad
        f = np.zeros((down.size, 3))
        contact_qp(points, com, wrench, c["mu"], 1.0, f)
        nv = b.qvel_read.size
        for j in range(down.size):
            i = down[j]
            jp, jr = b.jacp[i], b.jacr[i]
            site = b.sites[i]
            for e in range(3):
                b.forces[i, e] = f[j, e]
            # the contact point's Jacobian: the site's plus the rotation's lever (0, 0, -rad)
            for k in range(b.leg_start[i], b.leg_start[i + 1]):
                dof = b.dadr[k]
                jx = jp[0, dof] - rad * jr[1, dof]
                jy = jp[1, dof] + rad * jr[0, dof]
                taus[k] -= jx * f[j, 0] + jy * f[j, 1] + jp[2, dof] * f[j, 2]
            # a stance foot held, through its own leg, near where it landed: a foot the load
            # leaves (the upstream feet while a current's moment is met) is not carried off by
            # the water; within stance_slack of it nothing acts (a sphere's centre moves as the
            # leg turns over it; friction holds the rest)
            if math.isnan(b.hold[i, 0]):  # touched down: held where it landed
                b.hold[i, 0], b.hold[i, 1], b.hold[i, 2] = b.site_xpos[site, 0], b.site_xpos[site, 1], rad
            e0 = b.hold[i, 0] - b.site_xpos[site, 0]
            e1 = b.hold[i, 1] - b.site_xpos[site, 1]
            e2 = b.hold[i, 2] - b.site_xpos[site, 2]
            dist = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            if dist > c["stance_slack"]:
                gain = c["stance_kp"] * (dist - c["stance_slack"]) / dist
                pull = np.empty(3)
                err = (e0, e1, e2)
                for e in range(3):
                    v = 0.0
                    for q in range(nv):
                        v += jp[e, q] * b.qvel_read[q]
                    pull[e] = gain * err[e] - c["stance_kd"] * v
                for k in range(b.leg_start[i], b.leg_start[i + 1]):
                    dof = b.dadr[k]
                    taus[k] += jp[0, dof] * pull[0] + jp[1, dof] * pull[1] + jp[2, dof] * pull[2]
    motor_controls(
        b.gear, b.biasprm, b.gainprm, b.ctrlrange, b.ctrllimited, b.actuator_length,
        b.actuator_velocity, b.act, taus, b.ctrl,
    )  # fmt: skip


@kernel
def quadruped_sense(b: Any, row: int, t: float) -> None:
    """A tick's first compiled call: the reading (:func:`read_sensors`, noise row ``row``) and
    :func:`attitude_reference` at ``t`` (s)."""
    read_sensors(b, row)
    attitude_reference(b, t)


@kernel
def quadruped_tick(b: Any, row: int, t: float) -> None:
    """A whole tick in one compiled call where no MPC sample falls (legs with closed-form
    kinematics): :func:`read_sensors`, :func:`attitude_reference`, :func:`plan_targets`,
    :func:`leg_torques`."""
    read_sensors(b, row)
    attitude_reference(b, t)
    plan_targets(b, t)
    leg_torques(b)


@kernel
def quadruped_control(b: Any, t: float) -> None:
    """A tick's second compiled call, for legs with closed-form kinematics: :func:`plan_targets`
    and :func:`leg_torques`."""
    plan_targets(b, t)
    leg_torques(b)


@kernel
def quadruped_plan(b: Any, t: float) -> None:
    """:func:`plan_targets` alone (a user's legs: their inverse kinematics runs in Python next)."""
    plan_targets(b, t)


@kernel
def quadruped_torques(b: Any) -> None:
    """:func:`leg_torques` alone (after a user's legs' inverse kinematics)."""
    leg_torques(b)


class QuadrupedController:
    """The walking controller of the built-in quadruped on its MuJoCo model (see the module).

    Each tick (:meth:`step`), on one bundle (:data:`CONTROL_BUNDLE`: the records
    :data:`CONTROL_CONSTANTS`, :data:`CONTROL_STATE`, the sensors' records, the gait's tables,
    MuJoCo's buffers): MuJoCo's own calls first (every foot's Jacobian, ``mj_jacSite``; the flow
    sensor's mount velocity, :meth:`QuadrupedSensing.prepare`), then the compiled law: one call,
    :func:`quadruped_tick`, where no MPC sample falls; where one does, the reading
    (:func:`quadruped_sense`), the MPC's solve from Python (every ``[mpc] dt``, from this tick's
    flow) and :func:`quadruped_control`. A leg whose kinematics is not in closed form (a user's
    robot) has its inverse kinematics run from Python between :func:`quadruped_plan` and
    :func:`quadruped_torques`. ``[control] compiled = false`` runs the same source as Python.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        params: Params,
        plan: GaitPlan,
        layout: LegLayout | None = None,
        kinematics: Kinematics | None = None,
        seed: int = 0,
    ) -> None:
        method = params.quadruped.gait.method
        self.method = method
        self.model, self.data, self.params, self.plan = model, data, params, plan
        plan.restore_footholds()  # the gait's footholds, whatever an earlier run committed
        self.gait = g = params.quadruped.gait
        lay = layout if layout is not None else builtin_layout(model, params)
        self.layout = lay
        self.kin: Kinematics = kinematics if kinematics is not None else LegKinematics(params)
        self.robot = whole_robot(model, data, params, lay)
        uip = self.robot.pendulum
        mpc = params.mpc
        self.dt = mpc.dt
        speed = abs(g.speed)
        jx, jy = JerkModel.build(uip, speed, mpc.dt), JerkModel.build(uip.along_y(), 0.0, mpc.dt)
        if method == "mpc-constrained":  # the Uzmp bounded; the CoM's speed not (inf)
            self.mpc_x: MpcPlanner = ConstrainedMpcPlanner(jx, mpc, math.inf)
            self.mpc_y: MpcPlanner = ConstrainedMpcPlanner(jy, mpc, math.inf)
        else:
            self.mpc_x, self.mpc_y = MpcPlanner(jx, mpc), MpcPlanner(jy, mpc)
        self.horizon = np.arange(self.mpc_x.window_length) * mpc.dt
        trunk = lay.base
        self.trunk = trunk
        com = data.subtree_com[trunk]
        self.com_state = np.array([[com[0], 0.0, 0.0], [com[1], 0.0, 0.0]])
        self.next_sample = 0.0
        self.act = np.concatenate(lay.act).astype(np.int64)
        check_actuators(model, self.act)
        self.base_dofs = np.array(lay.base_dofs)
        self.sites = np.array(lay.sites, dtype=np.int64)
        closed = bool(getattr(self.kin, "closed_form", False))
        geometry = getattr(self.kin, "geometry", None) if closed else None
        self.consts = self._constants(closed)
        self.state = new_record(CONTROL_STATE, {"sample_state": self.com_state})
        n = len(LEGS)
        #: where each stance foot is held (world, m): where it stood at the start or last landed
        self.hold = np.array([[*data.site_xpos[s][:2], lay.foot_radius] for s in self.sites])
        self.forces = np.zeros((n, 3))
        self._stance = np.ones(n)
        counts = [len(a) for a in lay.qadr]
        self.leg_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self._q_ref = np.zeros(int(self.leg_start[-1]))
        self._qd_ref = np.zeros(int(self.leg_start[-1]))
        self._att_err = np.zeros(3)
        self._local = np.zeros((n, 3))
        self._rel = np.zeros((n, 3))
        self._jacp = np.zeros((n, 3, model.nv))
        self._jacr = np.zeros((n, 3, model.nv))
        #: the sensors it reads (``seed``: their noise)
        self.sense = QuadrupedSensing(
            model,
            data,
            params,
            trunk,
            lay.base_dofs,
            np.concatenate(lay.qadr),
            np.concatenate(lay.dadr),
            seed,
        )
        compiled = bool(params.control.compiled)
        self.bundle = self._bundle(geometry, compiled)
        self._closed = closed
        b = self.bundle
        self._sense = ready(quadruped_sense, b, 0, 0.0, compiled=compiled)
        if closed:
            self._control = ready(quadruped_control, b, 0.0, compiled=compiled)
            self._tick = ready(quadruped_tick, b, 0, 0.0, compiled=compiled)
        else:
            self._plan = ready(quadruped_plan, b, 0.0, compiled=compiled)
            self._torques = ready(quadruped_torques, b, compiled=compiled)
        #: each foot's Jacobian buffers and site, for ``mj_jacSite``
        self._jacobians = [(self._jacp[i], self._jacr[i], int(s)) for i, s in enumerate(self.sites)]
        # what the log reads
        self.robot_name = "quadruped"

    def _constants(self, closed: bool) -> NDArray[np.void]:
        """The :data:`CONTROL_CONSTANTS` record of this robot, gait and path (``closed``: the legs'
        kinematics in closed form inside the tick)."""
        g, params, lay, model, uip = self.gait, self.params, self.layout, self.model, self.robot.pendulum
        # the trunk's servo in the contact wrench: per axis apparent mass x (2 pi f)^2, 2 zeta 2 pi f
        mass = np.array([*uip.apparent_mass_xy, uip.mass + float(model.dof_armature[lay.base_dofs[2]])])
        wn = 2.0 * math.pi * g.trunk_frequency
        path = self.plan.path
        return new_record(
            CONTROL_CONSTANTS,
            {
                "height": float(self.data.xpos[lay.base][2]), "foot_height": lay.foot_radius,
                "swing_height": g.swing_height, "kp": g.kp, "kd": g.kd,
                "mu": g.friction_margin * params.body.friction, "stance_kp": g.stance_kp,
                "stance_kd": g.stance_kd, "stance_slack": g.stance_slack,
                "attitude_kp": g.attitude_kp, "attitude_kd": g.attitude_kd, "mass": mass,
                "kp_pos": mass * wn * wn, "kd_pos": 2.0 * g.trunk_damping_ratio * wn * mass,
                "net_weight": self.robot.net_weight_n, "damping_lin": uip.linear_damping_xy,
                "damping_quad": uip.quadratic_damping_xy, "morison": self.robot.morison_xy,
                "flow_ff": float(g.flow_acceleration_feedforward), "closed_form": float(closed),
                "path": path.constants,
                "rate": (uip.pendulum_rate_per_s, uip.along_y().pendulum_rate_per_s),
                "step_gain": g.step_adjustment_gain, "step_max": g.max_step_adjustment_m,
            },
        )  # fmt: skip

    def _bundle(self, geometry: NDArray[np.void] | None, compiled: bool) -> Any:
        """The tick's :data:`CONTROL_BUNDLE`: the records, the gait's tables, the sensors' fields
        and MuJoCo's buffers (``geometry``: the legs' closed form, else a blank record)."""
        plan, lay, data, model = self.plan, self.layout, self.data, self.model
        return CONTROL_BUNDLE.make(
            {
                **self.sense.fields,
                "consts": self.consts, "state": self.state,
                "geometry": geometry if geometry is not None else new_record(LEG_GEOMETRY),
                "lift": plan.lift_table, "land": plan.land_table, "start": plan.start_table,
                "end": plan.end_table, "count": plan.swing_count,
                "feet0": plan.feet0, "stance": self._stance,
                "hold": self.hold, "forces": self.forces, "local": self._local,
                "rel": self._rel, "q_ref": self._q_ref, "qd_ref": self._qd_ref,
                "att_err": self._att_err, "leg_start": self.leg_start,
                "qadr": np.concatenate(lay.qadr).astype(np.int64),
                "dadr": np.concatenate(lay.dadr).astype(np.int64), "act": self.act,
                "sites": self.sites, "jacp": self._jacp, "jacr": self._jacr,
                "site_xpos": data.site_xpos, "qfrc_bias": data.qfrc_bias,
                "qfrc_gravcomp": data.qfrc_gravcomp, "gear": model.actuator_gear,
                "biasprm": model.actuator_biasprm, "gainprm": model.actuator_gainprm,
                "ctrlrange": model.actuator_ctrlrange, "ctrllimited": model.actuator_ctrllimited,
                "actuator_length": data.actuator_length,
                "actuator_velocity": data.actuator_velocity, "ctrl": data.ctrl,
            },
            compiled=compiled,
        )  # fmt: skip

    @property
    def stance(self) -> NDArray[np.bool_]:
        """Which feet the plan has down at the last tick."""
        return np.asarray(self._stance != 0.0, dtype=bool)

    @property
    def com_ref(self) -> FloatArray:
        """The CoM plan at the last tick (world x, y, m)."""
        return np.array(self.state[0]["plan"][:, 0])

    @property
    def yaw_ref(self) -> float:
        """The path's heading at the last tick (rad)."""
        return float(self.state[0]["yaw_ref"])

    @property
    def flow(self) -> FloatArray:
        """The flow as the controller last read it (world, m/s; :mod:`aquawalk.quadruped.sensing`)."""
        return np.asarray(self.sense.flow)

    @property
    def flow_acc(self) -> FloatArray:
        """Its acceleration as read (world, m/s^2)."""
        return np.asarray(self.sense.flow_acc)

    # ------------------------------------------------------------------------------------------
    def _replan(self, t: float) -> None:
        """The MPC's solve at the sample ``t`` (s) from the plan's state there (``com_state``)."""
        times = t + self.horizon
        _, feet, lifted, ref = self.plan.state_at(times)
        aux = self.robot.pendulum.uzmp_aux_xy(self.flow[:2])
        bounds: tuple[FloatArray, FloatArray] | None = None
        if self.method == "mpc-constrained":
            lo, hi = box_of(feet, lifted)
            margin = self.gait.uzmp_margin
            bounds = (lo + margin - aux, hi - margin - aux)
        st = self.state[0]
        for axis, mpc in enumerate((self.mpc_x, self.mpc_y)):
            window = np.ascontiguousarray(ref[:, axis] - aux[axis])
            if bounds is None:
                st["jerk"][axis] = mpc.update(self.com_state[axis], window)
            else:
                lower = np.ascontiguousarray(np.minimum(bounds[0][:, axis], window))
                upper = np.ascontiguousarray(np.maximum(bounds[1][:, axis], window))
                st["jerk"][axis] = mpc.update(self.com_state[axis], window, lower, upper)
        st["sample_state"] = self.com_state
        st["last_sample"] = t
        self.next_sample = t + self.dt

    def step(self, t: float) -> None:
        """Write the motors' commands for the physics step at ``t`` (s) into ``data.ctrl``."""
        m, d, b = self.model, self.data, self.bundle
        for jacp, jacr, site in self._jacobians:  # every foot's: which are down is the plan's
            mujoco.mj_jacSite(m, d, jacp, jacr, site)
        row = self.sense.prepare()
        sample = t >= self.next_sample - 1e-9
        if not sample and self._closed:
            self._tick(b, row, t)
            return
        self._sense(b, row, t)
        if sample:
            if t > 0.0:  # the plan's state at this sample: the last one's, the jerk held dt
                st = self.state[0]
                for axis in range(2):
                    x, xd, xdd = st["sample_state"][axis]
                    self.com_state[axis] = jerk_step(x, xd, xdd, float(st["jerk"][axis]), self.dt)
                if self.gait.replan_from_estimate:  # or from where the CoM is sensed to be
                    r = self.sense.reading[0]
                    self.com_state[:, 0] = r["com"][:2]
                    self.com_state[:, 1] = r["vel"][:2]
            self._replan(t)  # from this tick's reading of the flow
        if self._closed:
            self._control(b, t)
            return
        self._plan(b, t)
        for leg in (int(k) for k in np.flatnonzero(self._stance == 0.0)):
            angles = self.kin.inverse(leg, self._local[leg])
            jac = self.kin.jacobian(leg, angles)
            if jac.shape == (3, 3):  # the closed form's law (joint_rates), run from Python
                rates = np.empty(3)
                joint_rates(jac, self._rel[leg], rates)
            else:  # a leg of more joints: the least-squares (minimum norm) rates
                rates = np.linalg.lstsq(jac, self._rel[leg], rcond=None)[0]
            self._q_ref[self.leg_start[leg] : self.leg_start[leg + 1]] = angles
            self._qd_ref[self.leg_start[leg] : self.leg_start[leg + 1]] = rates
        self._torques(b)
