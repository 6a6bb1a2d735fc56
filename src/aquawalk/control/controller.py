"""The walking controller: sensor readings in, valve commands out (Fig 3, 5, 6; Eq 9-18).

Every period (``[control] period_s``) the controller

1. updates the reaction detector with the sensed fluid velocity (Eq 13-14) and, when a
   disturbance's window closes with the new reference outside the support region, adds the
   reaction step to its footstep plan (Fig 5, 26);
2. at each planner sample, runs the pattern generator (MPC by default, Np 90, Nc 20) on the
   Uzmp reference window plus the reaction offset, and integrates its jerk exactly (Eq 10-11):
   this is the centre-of-mass reference, a cubic between samples;
3. takes the feet's references from the footstep plan, corrected by the walking state machine
   (a swing foot that touches early stays down; one that has not touched at its planned
   landing keeps descending until a contact switch closes);
4. solves the inverse kinematics of both legs (Q, L with rates, :mod:`~aquawalk.control.legs`);
5. computes the inverse dynamics on its own model (Eq 15) with the measured fluid velocity,
   distributing the ground force inside the friction cone (Eq 16-18);
6. closes the PI + dynamic-compensation loop of each actuator (Fig 6).

It reads only :class:`~aquawalk.interface.Readings` — the prototype's sensors — so the same
object can be driven by the twin, by the network bridge or by a real robot's loop. Its model
of the robot comes from the parameters it is given (the *believed* parameters), never from the plant.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..interface import Readings
from ..params import Params
from ..planning.factory import make_planner, method_dt
from ..planning.gait import Footstep, Gait
from ..planning.planner import planner_pendulum
from ..planning.reaction import ReactionDetector, reaction_steps
from ..robot import actuator_constants, standing_leg_length
from ..sim.model import actuator_names, joint_names
from .inverse_dynamics import InverseDynamics
from .legs import LegKinematics
from .pi import PiCompensator
from .reference import GaitGrid
from .strategies import make_strategy
from .thrust import ThrustControl, make_thrust_control
from .tick import LIGHT_FOOT_LEAK_PER_S, LIGHT_FOOT_SHARE, SOLE_MARGIN
from .tick_glue import CompiledTick

FloatArray = NDArray[np.float64]

#: columns of :attr:`WalkingController.reference` (logged by the experiments)
REFERENCE_COLUMNS: tuple[str, ...] = (
    "com_ref_x",
    "com_ref_xd",
    "com_ref_xdd",
    "uzmp_plan",
    "uzmp_ref",
    "uzmp_aux_offset",
    "support_lower",
    "support_upper",
    "Q1_ref",
    "Q2_ref",
    "L1_ref",
    "L2_ref",
    "foot_1_ref_x",
    "foot_1_ref_z",
    "foot_2_ref_x",
    "foot_2_ref_z",
    "force_id_Q1",
    "force_id_Q2",
    "force_id_L1",
    "force_id_L2",
    "foot_1_stance",
    "foot_2_stance",
    "wrench_error_x",
    "wrench_error_z",
    "fluid_world_est_x",
    "cop_target",
    "pitch_residual",
    "ankle1_ref",
    "ankle2_ref",
)


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """What the controller runs: planner method and model, reaction on/off."""

    method: str = "mpc"
    planner_model: str = "full"
    reaction: bool = True
    #: beyond the paper: subtract the sensed flow's Uzmp shift (Eq 14 of the current reading) from
    #: the planner's reference, so that the Uzmp *with* the fluid term tracks it during a push
    fluid_feedforward: bool = False
    #: keep the Uzmp reference inside the planned support region (heel of the rearmost to toe of
    #: the foremost foot in contact); the paper adds Uzmp_aux unbounded
    clip_reference: bool = True
    #: how a push is answered (:mod:`aquawalk.control.strategies`): ``paper`` (Eq 13-14, the
    #: default), ``flow-mpc``, ``footstep-mpc``, ``upstream`` or ``oracle``
    strategy: str = "paper"


class WalkingController:
    """Closed-loop walking and balance controller of the planar biped (see the module docstring)."""

    def __init__(self, params: Params, gait: Gait, config: ControllerConfig | None = None) -> None:
        cfg = config if config is not None else ControllerConfig()
        self.params = params
        self.config = cfg
        c = params.control
        self.period = c.period_s
        self.planner = make_planner(params, cfg.method, cfg.planner_model)
        self.plan_dt = method_dt(params, cfg.method)
        if self.plan_dt < self.period - 1e-12:
            raise ParameterError(
                "control.period_s", c.period_s, f"must be <= the planner's sample time ({self.plan_dt:g} s)"
            )
        #: thrusters (``[thrust] enabled``): the planner becomes the thrust MPC (control/thrust.py)
        self.thrust: ThrustControl | None = None
        #: thrust commands (N per thruster) of the last step; None without thrusters
        self.thrust_command: FloatArray | None = None
        #: ``reference`` holds the controller's own references (never NaN by design)
        self.references_known = True
        if params.thrust.enabled:
            replan = c.period_s if c.mpc_every_period else self.plan_dt
            self.planner, self.thrust = make_thrust_control(params, cfg.method, cfg.planner_model, replan)
        self.base_gait = gait
        margin = self.planner.window_length * self.plan_dt + 1.0
        self._margin = margin
        self.ref_grid = GaitGrid(gait, self.period, margin)
        self.feet_grid = self.ref_grid
        self.detector = ReactionDetector(planner_pendulum(params, cfg.planner_model), params.reaction)
        self.legs = (LegKinematics(params, "1"), LegKinematics(params, "2"))
        self.inverse = InverseDynamics(params, moment_weight=c.cop_moment_weight)
        #: ``robot.mount`` of the robot the controller believes it drives
        self.free = params.robot.mount == "free"
        self.actuator_names = actuator_names(params)
        jn = joint_names(params)
        self._j = {n: k for k, n in enumerate(jn)}
        act = actuator_constants(params)
        names = ("Q1", "Q2", "L1", "L2")
        a = params.robot.actuator
        ankle = [a.ankle_max_torque] * 2 if self.free else []
        self._max_force = np.array([act[n].max_force_n for n in names] + ankle)
        self._max_speed = np.array(
            [act[n].max_speed_mps for n in names] + ([a.ankle_max_speed] * 2 if self.free else [])
        )
        self._hip_arm = params.robot.actuator.hip_lever_arm
        n_act = len(self.actuator_names)
        self.pi = PiCompensator(
            kp=[c.kp_hip, c.kp_hip, c.kp_leg, c.kp_leg] + [c.kp_ankle] * (n_act - 4),
            ki=[c.ki_hip, c.ki_hip, c.ki_leg, c.ki_leg] + [c.ki_ankle] * (n_act - 4),
            kc=c.compensation_gain / self._max_force,
            kv=np.full(n_act, c.velocity_feedforward),
            dt=self.period,
        )
        self._kd_pitch, self._kp_pitch = c.kd_pitch, c.kp_pitch
        self._pitch_servo = c.stance_hip_pitch_servo
        self._q_meas = np.zeros(n_act)
        self._q_meas_init = False
        self._alpha_encoder = self.period / (c.encoder_filter_s + self.period)
        leg = params.robot.leg
        #: the gait's foot positions are sole centres; the ankle is this far behind the centre
        self.ankle_offset = 0.5 * (leg.toe - leg.heel)
        self._shift_grid = self._standing_shift(self.ref_grid)
        self.com_height = params.body.com_height
        self.hip_offset_z = params.robot.hip_offset_z
        self.stand_length = standing_leg_length(params)
        #: how often the MPC is solved: every planner sample, or every controller period (its
        #: horizon still spaced by the planner's dt; the jerk is held over one period)
        self._replan_s = self.period if c.mpc_every_period else self.plan_dt
        self._window = np.zeros(self.planner.window_length)
        self._lower = np.zeros(self.planner.window_length)
        self._upper = np.zeros(self.planner.window_length)
        self.reference = np.zeros(len(REFERENCE_COLUMNS))
        self.state = np.zeros(3)
        self._seg_state = np.zeros(3)
        self._seg_t0 = 0.0
        self._seg_jerk = 0.0
        self._next_plan_t = 0.0
        nq = len(jn)
        self._qpos = np.zeros(nq)
        self._qvel = np.zeros(nq)
        self._qacc = np.zeros(nq)
        self._q_ref = np.zeros(n_act)
        self._qd_ref = np.zeros(n_act)
        self._v_cyl = np.zeros(n_act)
        self._contact_active = np.zeros(4, dtype=bool)
        self._v_fluid = np.zeros(3)
        self._touched = [False, False]
        self._descent = [0.0, 0.0]
        self._lift = [0.0, 0.0]
        self._was_stance = [True, True]
        self._landing_correction = [0.0, 0.0]
        self._foot_load = np.zeros(2)
        tau_s = params.robot.sensor.fluid_filter_time
        self._alpha_sensor = self.period / (tau_s + self.period)
        self._v_trunk_lp = np.zeros(2)
        self._heel, self._toe = leg.heel, leg.toe
        self._n_disturbances = 0
        self.reaction_steps_taken: list[tuple[float, int, float, float]] = []
        #: reaction steps not taken: the walking plan had a foot in the air (lift-off, foot, from, to)
        self.reaction_steps_skipped: list[tuple[float, int, float, float]] = []
        #: the balance strategy, chosen once here (it may replace :attr:`planner` with its own)
        self.strategy = make_strategy(self)
        #: the compiled tick's arrays (``[control] compiled``), None for the Python tick
        self._tick: CompiledTick | None = CompiledTick(self) if c.compiled else None
        if self._tick is not None:
            self._tick.prepare()

    # ------------------------------------------------------------------------------------------
    def reset(self, readings: Readings, com_x: float = 0.0) -> None:
        """Start from rest with the centre of mass at ``com_x`` (m)."""
        self.state[:] = (com_x, 0.0, 0.0)
        self._seg_state[:] = self.state
        self._seg_t0 = readings.t
        self._seg_jerk = 0.0
        self._next_plan_t = readings.t
        self.planner.reset(self.state)
        self.pi.reset()
        self._q_meas_init = False
        self.detector.reset()
        self.feet_grid = self.ref_grid  # the base gait's grid: reaction steps change only a copy
        self._shift_grid = self._standing_shift(self.ref_grid)
        self._touched = [False, False]
        self._descent = [0.0, 0.0]
        self._was_stance = [True, True]
        self._landing_correction = [0.0, 0.0]
        self._n_disturbances = 0
        self._v_trunk_lp[:] = 0.0
        self.reaction_steps_taken.clear()
        self.reaction_steps_skipped.clear()
        if self.thrust is not None:
            self.thrust.reset()
        self.strategy.reset()
        if self._tick is not None:
            self._tick.reset()

    def step(self, r: Readings) -> FloatArray:
        """Valve commands ``(Q1, Q2, L1, L2)`` in [-1, 1] for the readings ``r``."""
        t = r.t
        ref = self.reference
        # 1. reaction (Eq 13-14) from the sensed fluid velocity along x
        # the sensor reads the flow relative to the trunk; the push is the flow in the world
        # (the trunk velocity through the sensor's own low-pass, so that both terms lag alike)
        # (on floats: the same IEEE operations as the arrays' elementwise ones, without their cost)
        vt, a = self._v_trunk_lp, self._alpha_sensor
        iv0, iv1 = r.imu_velocity.tolist()
        l0, l1 = vt.tolist()
        l0 += a * (iv0 - l0)
        l1 += a * (iv1 - l1)
        vt[0], vt[1] = l0, l1
        v_world_x = float(r.fluid_velocity[0]) + l0
        ref[24] = v_world_x
        if self.thrust is not None:
            self.thrust.planner.fluid_velocity_mps = v_world_x  # the slip rows' current (thrust MPC)
        # 1-2. the strategy: reaction offset and steps, pattern generator at its own sample time
        offset = self.strategy.tick(t, v_world_x, r)
        if self.thrust is not None:
            self.thrust_command = self.thrust.step(float(r.pitch) if self.free else 0.0)
            ext = self.inverse.fluid.external_trunk_force  # the thrust is an external force (Eq 15)
            ext[0], ext[2] = self.thrust.force_xz
        if self._tick is not None:
            return self._tick.run(r, offset)  # steps 3-6 compiled (control/tick.py)
        tau = t - self._seg_t0
        s0, j = self._seg_state, self._seg_jerk
        cx = s0[0] + s0[1] * tau + 0.5 * s0[2] * tau * tau + j * tau**3 / 6.0
        cxd = s0[1] + s0[2] * tau + 0.5 * j * tau * tau
        cxdd = s0[2] + j * tau
        k_ref = self.ref_grid.index(t)
        k = self.feet_grid.index(t)
        fg = self.feet_grid
        ref[0], ref[1], ref[2] = cx, cxd, cxdd
        cp = self.planner.model.C
        ref[3] = (
            float(cp[0] * cx + cp[1] * cxd + cp[2] * cxdd) + self.planner.model.offset_m
        )  # planner.output
        ref[3] += self.strategy.fluid_share_m  # the planned Uzmp's fluid term (0 for the paper's model)
        ref[4] = self.ref_grid.uzmp_ref[k_ref] + offset + self._shift_grid[k_ref]
        ref[5] = offset
        ref[6], ref[7] = fg.support_lower[k], fg.support_upper[k]
        if self.config.clip_reference:
            ref[4] = min(max(ref[4], ref[6]), ref[7])
        # 3-4. feet with the walking state machine, then inverse kinematics
        hip_x, hip_z = cx, self.com_height + self.hip_offset_z
        qpos, qvel, qacc = self._qpos, self._qvel, self._qacc
        qpos[0], qpos[1] = cx, self.com_height
        qvel[0], qvel[1] = cxd, 0.0
        qacc[0], qacc[1] = cxdd, 0.0
        jx = self._j
        for i in range(2):
            stance = self._foot_state(i, k, r)
            if stance and not self._was_stance[i]:
                self._correct_landing(i, k, r)
            # a stance foot that carries (almost) nothing lets its hip integrator leak: two
            # position-controlled legs closing a loop through the floor would otherwise fight
            self.pi.leak[i] = LIGHT_FOOT_LEAK_PER_S if (stance and self._light(i)) else 0.0
            self._was_stance[i] = stance
            fx = fg.foot_x[i, k] - self.ankle_offset + self._landing_correction[i]
            fz = fg.foot_z[i, k] - self._descent[i]
            vx, vz = fg.foot_vx[i, k], fg.foot_vz[i, k]
            ax, az = fg.foot_ax[i, k], fg.foot_az[i, k]
            if stance:
                fz = min(fz, 0.0)
                vx = vz = ax = az = 0.0
            if self.free:
                # the ankle keeps the sole flat: the leg's angle in the world is the IK's, the
                # trunk upright (pitch reference 0), the ankle at minus the leg's angle
                q, ell, qd, ld, qdd, ldd = self.legs[i].solve(
                    fx - hip_x, fz - hip_z, vx - cxd, vz, ax - cxdd, az
                )
                ia = jx[f"ankle{i + 1}"]
                qpos[ia], qvel[ia], qacc[ia] = -q, -qd, -qdd
                self._q_ref[4 + i], self._qd_ref[4 + i] = -q, -qd
                ref[27 + i] = -q
            else:
                # the foot is rigid with the leg: tilted by Q, its heel (Q > 0) or toe (Q < 0) is the
                # lowest point; lift the ankle so that point, not the ankle, is at the planned height
                lift = self._lift[i]
                for _ in range(2):
                    q, ell, qd, ld, qdd, ldd = self.legs[i].solve(
                        fx - hip_x, fz + lift - hip_z, vx - cxd, vz, ax - cxdd, az
                    )
                    sq = math.sin(q)
                    lift = max(self._heel * sq, -self._toe * sq, 0.0)
                self._lift[i] = lift
                fz += lift
            iq, il = jx[f"Q{i + 1}"], jx[f"L{i + 1}"]
            qpos[iq], qpos[il] = q, ell
            qvel[iq], qvel[il] = qd, ld
            qacc[iq], qacc[il] = qdd, ldd
            self._q_ref[i], self._q_ref[2 + i] = q, ell
            self._qd_ref[i], self._qd_ref[2 + i] = qd, ld
            ref[12 + 2 * i], ref[13 + 2 * i] = fx + self.ankle_offset, fz
            ref[20 + i] = 1.0 if stance else 0.0
            # the force QP loads the heel and toe whose switches are closed (the foot rolls on
            # its toe or heel as the leg tilts); both when a stance foot shows no switch yet
            heel_on, toe_on = bool(r.contacts[i, 0]), bool(r.contacts[i, 1])
            if not (heel_on or toe_on):
                heel_on = toe_on = True
            self._contact_active[2 * i] = stance and heel_on
            self._contact_active[2 * i + 1] = stance and toe_on
        ref[8:12] = self._q_ref[:4]
        # 5. inverse dynamics with the fluid velocity in the world: the sensor's reading (relative
        # to the trunk) plus the trunk velocity as measured. (Measured on the 54 s walk: with the
        # low-passed trunk velocity of step 1 here the Uzmp RMS error grew from 14 to 23 mm; while
        # walking the sensor's reading lags less than its filter suggests. For the push detection of
        # step 1 the low-passed one read the first peak -0.170 m/s instead of -0.214 m/s.)
        v = self._v_fluid
        v[0] = r.fluid_velocity[0] + r.imu_velocity[0]
        v[1] = r.fluid_velocity[1]
        v[2] = r.fluid_velocity[2] + r.imu_velocity[1]
        sol = self.inverse.solve(qpos, qvel, qacc, v, self._contact_active, ref[3])
        ref[16:20] = sol.actuator_force_n[:4]
        f = sol.forces
        self._foot_load[0] = f[0, 1] + f[1, 1]
        self._foot_load[1] = f[2, 1] + f[3, 1]
        ref[22], ref[23] = sol.contact.wrench_error[0], sol.contact.wrench_error[1]
        ref[25], ref[26] = sol.cop_target_x, sol.pitch_residual_nm
        # 6. PI + dynamic compensation; cylinder speeds: hip r cos(Q) Qd, leg Ld (ankle: its rate)
        vc = self._v_cyl
        for i in range(2):
            vc[i] = self._hip_arm * math.cos(self._q_ref[i]) * self._qd_ref[i]
            vc[2 + i] = self._qd_ref[2 + i]
        qm = self._q_meas
        # the encoders' low-pass only while standing still with the feet side by side: holding a
        # pose needs no bandwidth, and the filter halves the encoder noise the hips turn into torque
        # (measured: walking with it made the CoM lag its plan by 5 %, so walking runs without)
        a_enc = self._alpha_encoder if self._standing[k_ref] else 1.0
        if self._q_meas_init:
            qm[0:4] += a_enc * (r.joint_position - qm[0:4])
        else:
            qm[0:4] = r.joint_position
        if self.free:
            vc[4:6] = self._qd_ref[4:6]
            if self._q_meas_init:
                qm[4:6] += a_enc * (r.ankle_angle - qm[4:6])
            else:
                qm[4:6] = r.ankle_angle
        self._q_meas_init = True
        if self.free and self._pitch_servo:
            # the pitch loop: a stance hip servos the trunk upright whatever its leg does (its
            # reference is the leg's measured angle in the world plus the pitch reference 0), the
            # ankles place the legs (the CoM); a swing hip places its leg in the world
            th = float(r.pitch)
            for i in range(2):
                if ref[20 + i] > 0.5:
                    self._q_ref[i] = float(qm[i]) - th
        u = self.pi(self._q_ref, qm, vc / self._max_speed, sol.actuator_force_n)
        if self.free:
            # the pitch loop's rate damping through the stance hips: a hip's torque on its leg reacts
            # on the trunk (a positive Q torque pitches the trunk forward)
            corr = -(self._kd_pitch * r.pitch_rate + self._kp_pitch * r.pitch)
            ff = r.foot_force
            av = r.ankle_velocity
            for i in range(2):
                if ref[20 + i] > 0.5:
                    u[i] = min(max(u[i] + corr, -1.0), 1.0)
                    # the ankle never asks more of a sole than it can carry: its torque t_A puts the
                    # sole's centre of pressure at -t_A / F (F: the load cells' normal force), kept
                    # inside the sole's extent less a margin, so the ankle alone cannot roll the foot
                    load = max(float(ff[i, 0] + ff[i, 1]), 0.0) * SOLE_MARGIN
                    lo = -self._toe * load / self._max_force[4 + i]
                    hi = self._heel * load / self._max_force[4 + i]
                    spin = float(av[i]) / self._max_speed[4 + i]
                    u[4 + i] = min(max(u[4 + i], lo + spin), hi + spin)
        return u

    # ------------------------------------------------------------------------------------------
    def _plan(self, t: float, offset: float) -> None:
        if self._tick is not None and self._tick.fast:
            self._tick.plan_in_tick(offset)  # the MPC's sample runs inside this period's compiled call
            return
        self._reference_window(t, offset)
        jerk = self.planner.update(self.state, self._window, self._lower, self._upper)
        self._advance(t, jerk)

    def _reference_window(self, t: float, offset: float) -> None:
        """The Uzmp reference window plus ``offset`` and the support bounds, into the work arrays."""
        if self._tick is not None:
            self._tick.window(t, offset)  # compiled (control/tick.py: reference_window)
            return
        n = self.planner.window_length
        self.ref_grid.window(t, self.plan_dt, n, self._window)
        self._window += offset
        self._window += np.take(self._shift_grid, self.ref_grid.window_indices(t, self.plan_dt, n))
        g = self.feet_grid
        idx = g.window_indices(t, self.plan_dt, n)
        np.take(g.support_lower, idx, out=self._lower)
        np.take(g.support_upper, idx, out=self._upper)
        if self.config.clip_reference:
            # a reference the feet cannot support (a push stronger than a step can answer) is held
            # at the edge of the support the plan will have at that time
            np.clip(self._window, self._lower, self._upper, out=self._window)

    def _advance(self, t: float, jerk: float) -> None:
        """Hold ``jerk`` (m/s^3) from ``t``: the CoM reference's segment and the next planning time."""
        self._seg_state[:] = self.state
        self._seg_t0 = t
        self._seg_jerk = jerk
        step = self._replan_s
        self.planner.propagate(self.state, jerk, self.state, dt=step)
        self._next_plan_t = t + step

    def _standing_shift(self, grid: GaitGrid) -> FloatArray:
        """Shift of the Uzmp reference per grid sample: to the ankles while the feet stand side by
        side on the boom mount, else 0.

        A rigid foot is flat only with its leg vertical, i.e. with the CoM above its ankle. With the
        reference at the sole centres (2 cm ahead of the ankles) the standing robot leaned its legs,
        its feet rolled onto their toes and the boom carried 2.1 N m. While walking the legs tilt
        and the rigid feet roll anyway; moving the reference there made the Uzmp tracking worse
        (26 against 14 mm RMS over 20 s), so only standing phases are shifted.
        """
        side_by_side = np.abs(grid.foot_x[0] - grid.foot_x[1]) < 1e-3
        # ramped within each standing phase over one double-support time (after the feet meet and
        # before they part; the run starts standing), so that walking itself is not shifted
        ramp = max(1, round(self.params.gait.double_support_s / grid.dt))
        n = side_by_side.size
        since = np.zeros(n)
        count = float(ramp)  # the run starts standing, long since the feet met
        for k in range(n):
            count = count + 1.0 if side_by_side[k] else 0.0
            since[k] = count
        until = np.zeros(n)
        count = float(ramp)  # the plan's end holds: standing on
        for k in range(n - 1, -1, -1):
            count = count + 1.0 if side_by_side[k] else 0.0
            until[k] = count
        factor = np.clip(np.minimum(since, until) / ramp, 0.0, 1.0)
        if self.free:
            self._standing = factor >= 1.0
            return np.zeros_like(grid.uzmp_ref)
        self._standing = factor >= 1.0
        out: FloatArray = -self.ankle_offset * factor
        return out

    def _both_down_for(self, step: Footstep) -> bool:
        """The plan has ``step``'s foot down at its lift-off and the other foot down until it lands."""
        g = self.feet_grid
        a, b = g.index(step.t_lift_s), g.index(step.t_land_s)
        return bool(g.contact[step.foot, a]) and bool(g.contact[1 - step.foot, a : b + 1].all())

    def _light(self, i: int) -> bool:
        """Foot ``i`` bore under :data:`LIGHT_FOOT_SHARE` of the planned load at the last period
        while the other foot is a stance foot too."""
        total = self._foot_load[0] + self._foot_load[1]
        return bool(self._was_stance[1 - i]) and total > 0.0 and self._foot_load[i] < LIGHT_FOOT_SHARE * total

    def _correct_landing(self, i: int, k: int, r: Readings) -> None:
        """At touch-down of foot ``i``, take where it really landed relative to the other foot.

        The legs' encoders give the distance between the ankles independently of the trunk's
        position, ``L_i sin Q_i - L_j sin Q_j``. Holding the planned position instead would leave
        the two stance legs with inconsistent targets (a closed kinematic loop), whose integrators
        then fight through the floor.
        """
        j = 1 - i
        q, ell = r.joint_position[0:2], r.joint_position[2:4]
        th = float(r.pitch) if self.free else 0.0  # legs in the world: Q - pitch
        measured = ell[i] * math.sin(q[i] - th) - ell[j] * math.sin(q[j] - th)
        g = self.feet_grid
        planned = g.foot_x[i, k] - (g.foot_x[j, k] + self._landing_correction[j])
        self._landing_correction[i] = measured - planned

    def _foot_state(self, i: int, k: int, r: Readings) -> bool:
        """Walking state machine of foot ``i``: True when it is a stance foot now."""
        planned = bool(self.feet_grid.contact[i, k])
        switch = bool(r.contacts[i, 0] or r.contacts[i, 1])
        if planned:
            if not switch and not self._touched[i] and self.feet_grid.foot_z[i, k] <= 0.0:
                # planned down but not touching yet: keep descending slowly (late touch-down)
                self._descent[i] = min(self._descent[i] + 0.02 * self.period, 0.02)
                return False
            self._touched[i] = True
            return True
        # swinging: a touch-down late in the descent ends the swing early (the foot stays down)
        descending = self.feet_grid.foot_vz[i, k] < 0.0
        low = self.feet_grid.foot_z[i, k] < 0.25 * self.feet_grid.gait.swing_height
        if switch and descending and low:
            self._touched[i] = True
            return True
        self._touched[i] = False
        self._descent[i] = 0.0
        return False

    def _plan_reaction_steps(self, t: float) -> None:
        new = tuple(self.detector.disturbances[self._n_disturbances :])
        self._n_disturbances = len(self.detector.disturbances)
        k = self.feet_grid.index(t)
        k_ref = self.ref_grid.index(t)
        base = float(self.ref_grid.uzmp_ref[k_ref] + self._shift_grid[k_ref])
        feet = (float(self.feet_grid.foot_x[0, k]), float(self.feet_grid.foot_x[1, k]))
        steps = reaction_steps(new, base, feet, self.feet_grid.gait.foot_length, self.params.reaction)
        steps = tuple(dataclasses.replace(s, t_lift_s=max(s.t_lift_s, t)) for s in steps)
        steps = tuple(
            dataclasses.replace(s, t_land_s=s.t_lift_s + self.params.reaction.swing_s) for s in steps
        )
        # the paper's reaction step is made from standing: a step that would lift a foot the walking
        # plan has in the air, or leave the robot with no foot planned down during its swing (the
        # other foot swinging), is not added (the Uzmp offset of Eq 14 still applies)
        kept = tuple(s for s in steps if self._both_down_for(s))
        self.reaction_steps_skipped.extend(
            (s.t_lift_s, s.foot, s.from_x, s.to_x) for s in steps if s not in kept
        )
        steps = kept
        if not steps:
            return
        for s in steps:
            self.reaction_steps_taken.append((s.t_lift_s, s.foot, s.from_x, s.to_x))
        if self.feet_grid is self.ref_grid:
            self.feet_grid = self.ref_grid.copy()
        self.feet_grid.add_steps(steps)  # recomputed from the first reaction step's lift-off on
