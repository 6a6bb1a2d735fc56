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
   ``friction_margin`` times the floor's friction (:func:`contact_forces`, DAQP).
4. **Torques**: the stance legs are force-controlled (no joint servo: a stiff servo on four feet
   fights itself and slides them): ``tau = b - J^T f`` per stance leg, the swing legs ``b`` plus
   their servo, with ``b`` the legs' own weight less buoyancy and velocity terms (MuJoCo's
   ``qfrc_bias - qfrc_gravcomp``) and ``J`` the foot's contact-point Jacobian (``mj_jac``); the
   motor command ``u = tau / T_max + qd / w_max`` (the motor's back-EMF line,
   :class:`~aquawalk.params.QuadrupedActuatorParams`), within [-1, 1].
"""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import daqp
import mujoco
import numpy as np
from numpy.typing import NDArray

from ..hydro import UnderwaterPendulum
from ..params import Params
from ..planning.mpc import MpcPlanner
from ..planning.mpc_constrained import ConstrainedMpcPlanner
from ..planning.planner import JerkModel, jerk_step
from ..water.callback import model_water
from ..water.law import KIND_CYLINDER
from .design import LEGS
from .gait import GaitPlan
from .kinematics import LegKinematics
from .model import LEG_JOINTS
from .sensing import QuadrupedSensing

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
    """The controls that make the actuators ``act`` give the joint torques ``tau`` (N m): MuJoCo's
    affine actuator ``force = g ctrl + b0 + b1 length + b2 velocity`` and ``tau = gear force``
    inverted, within each actuator's control range. The built-in motor (``g = T_max``, ``b2 =
    -T_max / w_max``) gives ``tau / T_max + qd / w_max``; a position servo (``g = kp``, ``b1 =
    -kp``) gives ``q + tau / kp``."""
    gear = model.actuator_gear[act, 0]
    bias = model.actuator_biasprm[act, :3]
    force = (
        tau / gear
        - bias[:, 0]
        - bias[:, 1] * data.actuator_length[act]
        - bias[:, 2] * data.actuator_velocity[act]
    )
    u = force / model.actuator_gainprm[act, 0]
    lo, hi = model.actuator_ctrlrange[act, 0], model.actuator_ctrlrange[act, 1]
    limited = model.actuator_ctrllimited[act].astype(bool)
    return np.asarray(np.where(limited, np.clip(u, lo, hi), u), dtype=float)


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
    ``com``) within friction pyramids ``|f_x|, |f_y| <= mu f_z`` and ``f_z >= fz_min``.

    ``min |A f - w|^2_W + 1e-4 |f|^2`` with ``A = [I ... ; [p_k - c]x ...]``, moments weighted
    100 (a moment of 1 N m is a force of about 1 N at 0.1 m); solved by DAQP.
    """
    n = len(points)
    a = np.zeros((6, 3 * n))
    for k, p in enumerate(points):
        r = p - com
        a[:3, 3 * k : 3 * k + 3] = np.eye(3)
        a[3:, 3 * k : 3 * k + 3] = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    w = np.array([1.0, 1.0, 1.0, 100.0, 100.0, 100.0])
    h = a.T @ (w[:, None] * a) + 1e-4 * np.eye(3 * n)
    f = -a.T @ (w * wrench)
    rows = np.zeros((5 * n, 3 * n))
    upper = np.zeros(5 * n)
    lower = np.full(5 * n, -1e30)
    for k in range(n):
        c = 3 * k
        for j, (ax, sgn) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
            rows[5 * k + j, c + ax] = sgn
            rows[5 * k + j, c + 2] = -mu
        rows[5 * k + 4, c + 2] = 1.0
        lower[5 * k + 4] = fz_min
        upper[5 * k + 4] = 1e30
    x, _, flag, _ = daqp.solve(h, f, rows, upper, lower)
    if flag < 1:
        x = np.linalg.lstsq(a, wrench, rcond=None)[0]
    return np.asarray(x).reshape(n, 3)


class Kinematics(Protocol):
    """A leg's kinematics in the base's frame: the joint angles that put the foot's centre at a
    point, and the Jacobian of the foot's centre in the joint angles (3 x n)."""

    def inverse(self, leg: int, foot: FloatArray) -> FloatArray: ...

    def jacobian(self, leg: int, angles: FloatArray) -> FloatArray: ...


class QuadrupedController:
    """The walking controller of the built-in quadruped on its MuJoCo model (see the module)."""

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
        self.gait = params.quadruped.gait
        lay = layout if layout is not None else builtin_layout(model, params)
        self.layout = lay
        self.kin: Kinematics = kinematics if kinematics is not None else LegKinematics(params)
        self.robot = whole_robot(model, data, params, lay)
        uip = self.robot.pendulum
        mpc = params.mpc
        self.dt = mpc.dt
        speed = abs(self.gait.speed)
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
        self.sample_state = self.com_state.copy()
        self.jerk = np.zeros(2)
        self.next_sample = 0.0
        self.last_sample = 0.0
        self.height = float(data.xpos[trunk][2])
        self.foot_height = lay.foot_radius
        self.act = np.concatenate(lay.act)
        check_actuators(model, self.act)
        self.base_dofs = np.array(lay.base_dofs)
        self.sites = list(lay.sites)
        self.feet_bodies = [model.site_bodyid[s] for s in self.sites]
        self.jacp = np.zeros((3, model.nv))
        self.mu = self.gait.friction_margin * params.body.friction
        # the trunk's servo in the contact wrench: per axis apparent mass x (2 pi f)^2, 2 zeta 2 pi f
        self.mass = np.array([*uip.apparent_mass_xy, uip.mass + float(model.dof_armature[lay.base_dofs[2]])])
        wn = 2.0 * math.pi * self.gait.trunk_frequency
        self.kp_pos = self.mass * wn * wn
        self.kd_pos = 2.0 * self.gait.trunk_damping_ratio * wn * self.mass
        # what the log reads
        self.robot_name = "quadruped"
        self.com_ref = np.zeros(2)
        self.yaw_ref = 0.0
        self.stance = np.ones(len(LEGS), dtype=bool)
        self.forces = np.zeros((len(LEGS), 3))
        #: where each stance foot is held (world, m): where it stood at the start or last landed
        self.hold = np.array([[*data.site_xpos[s][:2], lay.foot_radius] for s in self.sites])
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

    @property
    def flow(self) -> FloatArray:
        """The flow as the controller last read it (world, m/s; :mod:`aquawalk.quadruped.sensing`)."""
        return self.sense.flow

    @property
    def flow_acc(self) -> FloatArray:
        """Its acceleration as read (world, m/s^2)."""
        return self.sense.flow_acc

    # ------------------------------------------------------------------------------------------
    def _plan_at(self, axis: int, tau: float) -> tuple[float, float, float]:
        """The CoM plan along ``axis`` ``tau`` s after the last sample (Eq 10-11, the jerk held)."""
        x, xd, xdd = (float(v) for v in self.sample_state[axis])
        return jerk_step(x, xd, xdd, float(self.jerk[axis]), tau)

    def _replan(self, t: float) -> None:
        times = t + self.horizon
        ref = self.plan.uzmp_reference(times)
        aux = self.robot.pendulum.uzmp_aux_xy(self.flow[:2])
        bounds: tuple[FloatArray, FloatArray] | None = None
        if self.method == "mpc-constrained":
            lo, hi = self.plan.support_box(times)
            margin = self.gait.uzmp_margin
            bounds = (lo + margin - aux, hi - margin - aux)
        for axis, mpc in enumerate((self.mpc_x, self.mpc_y)):
            window = np.ascontiguousarray(ref[:, axis] - aux[axis])
            if bounds is None:
                self.jerk[axis] = mpc.update(self.com_state[axis], window)
            else:
                lower = np.ascontiguousarray(np.minimum(bounds[0][:, axis], window))
                upper = np.ascontiguousarray(np.maximum(bounds[1][:, axis], window))
                self.jerk[axis] = mpc.update(self.com_state[axis], window, lower, upper)
        self.sample_state = self.com_state.copy()
        self.last_sample = t
        self.next_sample = t + self.dt

    def step(self, t: float) -> None:
        """Write the motors' commands for the physics step at ``t`` (s) into ``data.ctrl``."""
        m, d, g = self.model, self.data, self.gait
        sense = self.sense
        sense.read()
        if t >= self.next_sample - 1e-9:
            if t > 0.0:
                for axis in range(2):
                    self.com_state[axis] = self._plan_at(axis, self.dt)
            self._replan(t)
        tau_s = t - self.last_sample
        plan = np.array([self._plan_at(a, tau_s) for a in range(2)])
        self.com_ref = plan[:, 0]
        yaw = float(self.plan.path.at(t)[2])
        wz = self.plan.path.velocity(t)[2]
        self.yaw_ref = yaw
        c, s_ = math.cos(yaw), math.sin(yaw)
        rot_ref = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
        # the trunk as sensed: the IMU, the velocity estimate, leg odometry (aquawalk.quadruped.sensing)
        rot, origin, vel, omega, com = sense.rot, sense.origin, sense.vel, sense.omega, sense.com
        # the trunk's origin where the CoM plan wants the CoM (the CoM's offset of this pose)
        offset = com - origin
        origin_ref = np.array([plan[0, 0] - offset[0], plan[1, 0] - offset[1], self.height])
        vel_ref = np.array([plan[0, 1], plan[1, 1], 0.0])
        acc_ref = np.array([plan[0, 2], plan[1, 2], 0.0])
        lay = self.layout
        taus = [d.qfrc_bias[a] - d.qfrc_gravcomp[a] for a in lay.dadr]
        for i in range(len(LEGS)):
            pos, fvel, swinging = self.plan.foot_target(t, i, self.foot_height, g.swing_height)
            if self.stance[i] and swinging:
                self.hold[i] = np.nan  # lifted: its next hold is where it lands
            self.stance[i] = not swinging
            if swinging:
                # a swinging foot goes where the plan wants it in the world, wherever the trunk is
                local = rot.T @ (pos - origin)
                rel = rot.T @ (fvel - vel - np.cross(omega, pos - origin))
                angles = self.kin.inverse(i, local)
                rates = self._joint_rates(i, angles, rel)
                taus[i] += g.kp * (angles - sense.qpos[lay.qadr[i]]) + g.kd * (
                    rates - sense.qvel[lay.dadr[i]]
                )
        self.forces[:] = 0.0
        down = [int(i) for i in np.flatnonzero(self.stance)]
        if down:
            # the wrench the feet down must give: the plan's motion, the water, the net weight,
            # and the trunk's pose and rate pulled to the reference
            vrel = self.flow[:2] - vel[:2]
            water = self.robot.pendulum.damping_xy(vrel)
            if g.flow_acceleration_feedforward:  # the Morison force of an accelerating flow
                water = water + self.robot.morison_xy * self.flow_acc[:2]
            force = (
                self.mass * acc_ref
                + self.kp_pos * (origin_ref - origin)
                + self.kd_pos * (vel_ref - vel)
                - np.array([water[0], water[1], 0.0])
                + np.array([0.0, 0.0, self.robot.net_weight_n])
            )
            err = np.zeros(3)
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, (rot_ref @ rot.T).ravel())
            mujoco.mju_quat2Vel(err, quat, 1.0)
            moment = g.attitude_kp * err + g.attitude_kd * (np.array([0.0, 0.0, wz]) - omega)
            points = np.array([d.site_xpos[self.sites[i]] - (0.0, 0.0, self.foot_height) for i in down])
            f = contact_forces(points, com, np.concatenate([force, moment]), self.mu)
            for j, i in enumerate(down):
                self.forces[i] = f[j]
                mujoco.mj_jac(m, d, self.jacp, None, points[j], self.feet_bodies[i])
                taus[i] -= self.jacp[:, lay.dadr[i]].T @ f[j]
                # a stance foot held, through its own leg, near where it landed: a foot the load
                # leaves (the upstream feet while a current's moment is met) is not carried off
                # by the water; within stance_slack of it nothing acts (a sphere's centre moves
                # as the leg turns over it; friction holds the rest)
                site = d.site_xpos[self.sites[i]]
                if np.isnan(self.hold[i, 0]):  # touched down: held where it landed
                    self.hold[i] = (site[0], site[1], self.foot_height)
                err = self.hold[i] - site
                dist = float(np.linalg.norm(err))
                if dist > g.stance_slack:
                    mujoco.mj_jac(m, d, self.jacp, None, site, self.feet_bodies[i])
                    pull = g.stance_kp * (dist - g.stance_slack) * err / dist
                    taus[i] += self.jacp[:, lay.dadr[i]].T @ (pull - g.stance_kd * (self.jacp @ sense.qvel))
        d.ctrl[self.act] = actuator_controls(m, d, self.act, np.concatenate(taus))

    def _joint_rates(self, leg: int, angles: FloatArray, foot_vel: FloatArray) -> FloatArray:
        """Joint rates (rad/s) that move the foot at ``foot_vel`` (trunk frame, m/s)."""
        return np.asarray(np.linalg.lstsq(self.kin.jacobian(leg, angles), foot_vel, rcond=None)[0])
