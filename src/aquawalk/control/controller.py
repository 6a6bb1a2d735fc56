"""The walking controller: sensor readings in, a command out (Fig 3, 5, 6; Eq 9-18).

Every period (``[control] period_s``) the controller

1. updates the reaction detector with the sensed fluid velocity (Eq 13-14) and, when a
   disturbance's window closes with the new reference outside the support region, adds the
   reaction step to its footstep plan (Fig 5, 26): the balance strategy
   (:mod:`~aquawalk.control.strategies`);
2. at each planner sample, runs the pattern generator (MPC by default, Np 90, Nc 20) on the
   Uzmp reference window plus the reaction offset, and integrates its jerk exactly (Eq 10-11):
   this is the centre-of-mass reference, a cubic between samples;
3. takes the feet's references from the footstep plan, corrected by the walking state machine
   (a swing foot that touches early stays down; one that has not touched at its planned
   landing keeps descending until a contact switch closes);
4. solves the inverse kinematics of both legs (Q, L with rates, :mod:`~aquawalk.control.legs`);
5. computes the inverse dynamics on its own watered MuJoCo model (Eq 15, ``mj_inverse``, the
   water it believes in with the measured fluid velocity), distributing the ground force over
   the soles inside the friction cone (Eq 16-18, :mod:`~aquawalk.control.sole_qp`);
6. closes the PI + dynamic-compensation loop of each actuator (Fig 6).

Steps 2-6 are the compiled stages of :mod:`~aquawalk.control.tick`, on named records. It reads
only :class:`~aquawalk.interface.Readings` — the prototype's sensors — and returns a
:class:`~aquawalk.interface.Command` (valves, ankles, thrust) with its
:class:`~aquawalk.interface.Telemetry`, so the same object can be driven by the twin, by the
network bridge or by a real robot's loop. Its model of the robot comes from the parameters it is
given (the *believed* parameters), never from the plant.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from .. import interrupts, water
from ..balance.estimator import estimate, estimator_record
from ..compiled import ready
from ..errors import ParameterError
from ..interface import Command, Readings, Telemetry
from ..interface.telemetry import REFERENCE_COLUMNS
from ..kinematics import chain_records
from ..params import Params
from ..planning.factory import make_planner, method_dt
from ..planning.gait import Footstep, Gait
from ..planning.mpc import MpcPlanner
from ..planning.planner import planner_pendulum
from ..planning.reaction import ReactionDetector, reaction_steps
from ..records import new_record
from ..robot import actuator_constants, standing_leg_length
from ..sim.model import actuator_names
from . import tick as K
from .inverse_dynamics import InverseDynamics
from .legs import workspace_error
from .records import MAX_ACTUATORS, TICK_BUNDLE, TICK_CONSTANTS, TICK_INPUT, TICK_STATE
from .reference import GaitGrid
from .sole_qp import MAX_WRENCH, FootWrenchQP
from .strategies import make_strategy
from .thrust import ThrustControl, make_thrust_control

FloatArray = NDArray[np.float64]

#: the sites of the soles' contact points: heel 1, toe 1, heel 2, toe 2
CONTACT_SITES: tuple[str, ...] = ("leg1_heel", "leg1_toe", "leg2_heel", "leg2_toe")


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
    #: how a push is answered (:mod:`aquawalk.control.strategies`): ``paper`` (Eq 13-14),
    #: ``flow-mpc``, ``footstep-mpc``, ``upstream``, ``oracle`` or ``capture``; None: the mount's
    #: default (:func:`default_strategy`: ``capture`` on the free mount, ``paper`` on the boom)
    strategy: str | None = None

    def for_params(self, params: Params) -> ControllerConfig:
        """This configuration with its strategy chosen for the robot of ``params``."""
        if self.strategy is not None:
            return self
        return dataclasses.replace(self, strategy=default_strategy(params))


def default_strategy(params: Params) -> str:
    """The balance strategy a robot gets unless one is asked for: ``capture`` on the free mount
    (balance at the physical limit, the robot can fall), ``paper`` on the boom (the paper's
    experiments, reproduced as published) and with thrusters (whose MPC is the planner)."""
    if params.robot.mount == "free" and not params.thrust.enabled:
        return "capture"
    return "paper"


class WalkingController:
    """Closed-loop walking and balance controller of the planar biped (see the module docstring)."""

    def __init__(self, params: Params, gait: Gait, config: ControllerConfig | None = None) -> None:
        cfg = (config if config is not None else ControllerConfig()).for_params(params)
        self.params = params
        self.config = cfg
        c = params.control
        self.period = c.period_s
        self.compiled = bool(c.compiled)
        self.planner = make_planner(params, cfg.method, cfg.planner_model)
        self.plan_dt = method_dt(params, cfg.method)
        if self.plan_dt < self.period - 1e-12:
            raise ParameterError(
                "control.period_s", c.period_s, f"must be <= the planner's sample time ({self.plan_dt:g} s)"
            )
        #: thrusters (``[thrust] enabled``): the planner becomes the thrust MPC (control/thrust.py)
        self.thrust: ThrustControl | None = None
        #: ``telemetry`` holds the controller's own references (never NaN by design)
        self.references_known = True
        if params.thrust.enabled:
            replan = c.period_s if c.mpc_every_period else self.plan_dt
            self.planner, self.thrust = make_thrust_control(params, cfg.method, cfg.planner_model, replan)
        self.base_gait = gait
        self._margin = self.planner.window_length * self.plan_dt + 1.0
        self.ref_grid = GaitGrid(gait, self.period, self._margin)
        self.feet_grid = self.ref_grid
        self.detector = ReactionDetector(planner_pendulum(params, cfg.planner_model), params.reaction)
        #: ``robot.mount`` of the robot the controller believes it drives
        self.free = params.robot.mount == "free"
        self.actuator_names = actuator_names(params)
        leg = params.robot.leg
        #: the gait's foot positions are sole centres; the ankle is this far behind the centre
        self.ankle_offset = 0.5 * (leg.toe - leg.heel)
        self.com_height = params.body.com_height
        self.stand_length = standing_leg_length(params)
        self._shift_grid = self._standing_shift(self.ref_grid)
        #: how often the MPC is solved: every planner sample, or every controller period (its
        #: horizon still spaced by the planner's dt; the jerk is held over one period)
        self._replan_s = self.period if c.mpc_every_period else self.plan_dt
        n = self.planner.window_length
        self._window, self._lower, self._upper = np.zeros(n), np.zeros(n), np.zeros(n)
        self._build_model()
        self.qp = FootWrenchQP(2, params.body.friction, moment_weight=c.cop_moment_weight)
        #: the state estimator (the centre of mass, its divergent component, the water's force)
        self.estimator = estimator_record(params)
        self._estimator_start = self.estimator.copy()
        self.consts = self._constants()
        self.tick_state = new_record(TICK_STATE)
        self._st = self.tick_state[0]
        self.inputs = new_record(TICK_INPUT)
        self._in = self.inputs[0]
        self.readings = Readings.empty()
        self._ankles = np.zeros(2)
        self.telemetry = Telemetry.empty()
        self.command = Command.empty()
        self._n_disturbances = 0
        self.reaction_steps_taken: list[tuple[float, int, float, float]] = []
        #: reaction steps not taken: the walking plan had a foot in the air (lift-off, foot, from, to)
        self.reaction_steps_skipped: list[tuple[float, int, float, float]] = []
        #: the balance strategy, chosen once here (it may replace :attr:`planner` with its own)
        self.strategy = make_strategy(self)
        #: the paper's strategy with the unconstrained MPC and no thrusters (the defaults): its
        #: planner sample runs inside the tick's first stage
        self._plan_in_tick = (
            type(self.strategy).__name__ == "PaperStrategy"
            and type(self.planner) is MpcPlanner
            and self.thrust is None
        )
        self._set_planner_constants()
        self._plan_due, self._plan_shift = False, 0.0
        self._bundle_src: tuple[Any, ...] = ()
        self._bundle: Any = None
        self._refresh_bundle()
        b = self._bundle  # the kernels compiled (or loaded) now: the first period does not wait
        self._kernels: tuple[Any, ...] = (
            ready(K.tick_flow, b, compiled=self.compiled),
            ready(K.tick_references, b, 0.0, 0.0, 0.0, False, 0.0, compiled=self.compiled),
            ready(K.tick_command, b, compiled=self.compiled),
            ready(K.reference_window, b, 0.0, 0.0, compiled=self.compiled),
            ready(K.advance_plan, b, 0.0, 0.0, compiled=self.compiled),
            ready(estimate, self.estimator, self.readings.record, self._ankles, compiled=self.compiled),
        )

    # ------------------------------------------------------------------ set-up
    def _build_model(self) -> None:
        """The controller's own model (:class:`~.inverse_dynamics.InverseDynamics`): the believed
        robot in its believed water, whose flow the tick sets to the sensed one."""
        self.inverse = InverseDynamics(self.params, compiled=self.compiled)
        m = self.model = self.inverse.model
        self.data = self.inverse.data
        self._jx = self.inverse.dof
        self._sites = [int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s)) for s in CONTACT_SITES]
        self._feet = chain_records(m, [int(m.site_bodyid[self._sites[2 * i]]) for i in range(2)])
        self._trunk = chain_records(m, [int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk"))])

    def _constants(self) -> NDArray[np.void]:
        p, c = self.params, self.params.control
        leg, a = p.robot.leg, p.robot.actuator
        act = actuator_constants(p)
        names = self.actuator_names
        n_act = len(names)
        ankle = [a.ankle_max_torque] * (n_act - 4)
        max_force = [act[n].max_force_n for n in ("Q1", "Q2", "L1", "L2")] + ankle
        max_speed = [act[n].max_speed_mps for n in ("Q1", "Q2", "L1", "L2")] + [a.ankle_max_speed] * (
            n_act - 4
        )

        def pad(xs: list[float], fill: float = 0.0) -> list[float]:
            return xs + [fill] * (MAX_ACTUATORS - len(xs))

        jx = self._jx
        kp = [c.kp_hip, c.kp_hip, c.kp_leg, c.kp_leg] + [c.kp_ankle] * (n_act - 4)
        ki = [c.ki_hip, c.ki_hip, c.ki_leg, c.ki_leg] + [c.ki_ankle] * (n_act - 4)
        return new_record(
            TICK_CONSTANTS,
            {
                "period": self.period, "com_height": self.com_height, "hip_z": p.robot.hip_offset_z,
                "ankle_offset": self.ankle_offset, "heel": leg.heel, "toe": leg.toe,
                "swing_height": self.ref_grid.gait.swing_height, "hip_arm": a.hip_lever_arm,
                "alpha_encoder": self.period / (c.encoder_filter_s + self.period),
                "kd_pitch": c.kd_pitch, "kp_pitch": c.kp_pitch, "min_length": leg.min_length,
                "max_length": leg.max_length, "max_angle": leg.max_angle, "mu": p.body.friction,
                "force_weight": 1.0, "moment_weight": c.cop_moment_weight, "u_limit": 1.0,
                "light_share": K.LIGHT_FOOT_SHARE, "light_leak": K.LIGHT_FOOT_LEAK_PER_S,
                "sole_margin": K.SOLE_MARGIN, "max_wrench": MAX_WRENCH, "plan_dt": self.plan_dt,
                "dcm_gain": c.dcm_feedback_gain if self.free else 0.0,
                "dcm_rate": float(self.estimator[0]["rate"]),
                "grid_dt": self.ref_grid.dt, "replan_s": self._replan_s, "free": int(self.free),
                "alpha_sensor": self.period / (p.robot.sensor.fluid_filter_time + self.period),
                "pitch_servo": int(c.stance_hip_pitch_servo), "clip": int(self.config.clip_reference),
                "hold_untouched": int(c.hold_untouched_soles),
                "unload_lifted": int(c.unload_lifted_feet),
                "contact_threshold": p.robot.sensor.contact_threshold,
                "remeasure_gain": (
                    self.period / (K.REMEASURE_TIME_S + self.period) if c.remeasure_stance_feet else 0.0
                ),
                "n_act": n_act, "dof_x": jx["x"], "dof_z": jx["z"], "dof_pitch": jx.get("pitch", -1),
                "dof_q": (jx["Q1"], jx["Q2"]), "dof_l": (jx["L1"], jx["L2"]),
                "dof_ankle": (jx.get("ankle1", -1), jx.get("ankle2", -1)),
                "actuated": pad([jx[n] for n in names], -1), "sites": self._sites,
                "kp": pad(kp), "ki": pad(ki), "kc": pad([c.compensation_gain / f for f in max_force]),
                "kv": pad([c.velocity_feedforward] * n_act), "max_force": pad(max_force, 1.0),
                "max_speed": pad(max_speed, 1.0),
            },
        )  # fmt: skip

    def _set_planner_constants(self) -> None:
        k = self.consts[0]
        k["plan_in_tick"] = int(self._plan_in_tick)
        planner: Any = self.planner
        self._in["cp"] = planner.model.C
        if self._plan_in_tick:
            k["gain_const"] = planner.gain_const
            self._gain_ref, self._gain_state = planner.gain_ref, planner.gain_state
        else:
            self._gain_ref, self._gain_state = np.zeros(self._window.size), np.zeros(3)

    def _refresh_bundle(self) -> bool:
        """The tick's bundle, built anew when the gait grids were rebuilt or grew (a reaction
        step, a reset: their arrays are new); True when it was."""
        rg, fg = self.ref_grid, self.feet_grid
        src = (rg.uzmp_ref, fg.foot_x, fg.contact, self._shift_grid, self._standing)
        old = self._bundle_src
        if (
            old
            and src[0] is old[0]
            and src[1] is old[1]
            and src[2] is old[2]
            and src[3] is old[3]
            and src[4] is old[4]
        ):
            return False
        self._bundle_src = src
        d, qp = self.data, self.qp
        self._bundle = TICK_BUNDLE.make(
            {
                "consts": self.consts, "state": self.tick_state, "inp": self.inputs, "feet": self._feet,
                "trunk": self._trunk, "readings": self.readings.record, "telemetry": self.telemetry.record,
                "command": self.command.record, "uzmp_ref": rg.uzmp_ref, "shift": self._shift_grid,
                "standing": self._standing, "lower": fg.support_lower, "upper": fg.support_upper,
                "contact": fg.contact, "foot_x": fg.foot_x, "foot_z": fg.foot_z, "foot_vx": fg.foot_vx,
                "foot_vz": fg.foot_vz, "foot_ax": fg.foot_ax, "foot_az": fg.foot_az, "window": self._window,
                "lower_w": self._lower, "upper_w": self._upper, "gain_ref": self._gain_ref,
                "gain_state": self._gain_state, "qpos": d.qpos, "qvel": d.qvel, "qacc": d.qacc,
                "qfrc_inverse": d.qfrc_inverse, "xpos": d.xpos, "site_xpos": d.site_xpos, "cdof": d.cdof,
                "subtree_com": d.subtree_com, "moment_rowadr": d.moment_rowadr,
                "moment_rownnz": d.moment_rownnz, "moment_colind": d.moment_colind,
                "actuator_moment": d.actuator_moment,
                "water": water.water_state(d), "qp_h": qp.h, "qp_f": qp.f, "qp_a": qp.a, "qp_bu": qp.bu,
                "qp_bl": qp.bl, "qp_g": qp.g, "qp_h0": qp.h0, "qp_x": qp.x,
            },
            self.compiled,
        )  # fmt: skip
        return True

    # ------------------------------------------------------------------ the planner's state
    @property
    def state(self) -> FloatArray:
        """The planner's state (x, xd, xdd: m, m/s, m/s^2) at its next planning time (a view)."""
        out: FloatArray = self._st["plan_state"]
        return out

    @property
    def replan_s(self) -> float:
        """The time between two of the planner's solves, s."""
        return float(self._replan_s)

    @property
    def _next_plan_t(self) -> float:
        return float(self._st["next_plan_t"])

    @property
    def reference(self) -> FloatArray:
        """The telemetry as an array in :data:`REFERENCE_COLUMNS` order (a copy)."""
        r = self.telemetry.record[0]
        return np.array([r[n] for n in REFERENCE_COLUMNS])

    # ------------------------------------------------------------------ the loop
    def reset(self, readings: Readings, com_x: float = 0.0) -> None:
        """Start from rest with the centre of mass at ``com_x`` (m)."""
        st = self._st
        st["plan_state"] = (com_x, 0.0, 0.0)
        st["seg_state"] = st["plan_state"]
        st["seg_t0"], st["seg_jerk"], st["next_plan_t"] = readings.t, 0.0, readings.t
        for name in ("touched", "descent", "landing", "integral", "q_meas_init", "v_trunk_lp"):
            st[name] = 0.0
        st["was_stance"] = 1.0
        self.planner.reset(self.state)
        self.estimator[:] = self._estimator_start
        self.detector.reset()
        self.feet_grid = self.ref_grid  # the base gait's grid: reaction steps change only a copy
        self._shift_grid = self._standing_shift(self.ref_grid)
        self._n_disturbances = 0
        self.reaction_steps_taken.clear()
        self.reaction_steps_skipped.clear()
        if self.thrust is not None:
            self.thrust.reset()
        self.strategy.reset()
        self._refresh_bundle()

    def step(self, r: Readings) -> Command:
        """The :class:`Command` (valves, ankles, thrust) for the readings ``r``; the telemetry of
        the period in :attr:`telemetry`. A signal's exception that comes during the period is
        raised at its end (:mod:`aquawalk.interrupts`)."""
        with interrupts.step():
            return self._step(r)

    def _step(self, r: Readings) -> Command:
        self.readings.copy_from(r)
        flow, refs, command = self._kernels[:3]
        b = self._bundle
        t, v_world_x = flow(b)
        self._estimate(t)
        self._plan_due = False
        if self.thrust is not None:
            self.thrust.planner.fluid_velocity_mps = v_world_x  # the slip rows' current (thrust MPC)
        # 1-2. the strategy: reaction offset and steps, pattern generator at its own sample time
        offset = self.strategy.tick(t, v_world_x, r)
        if self.thrust is not None:
            thrust_cmd = self.thrust.step(float(r.pitch) if self.free else 0.0)
            fx, fz = self.thrust.force_xz.tolist()
            self._in["thrust"] = (fx, 0.0, fz)  # an external force of Eq 15
            self.command.record[0]["thrust_command"][: thrust_cmd.size] = thrust_cmd
        if self._refresh_bundle():
            b = self._bundle
        model: Any = self.planner.model
        code = refs(b, offset, model.offset_m, self.strategy.fluid_share_m, self._plan_due, self._plan_shift)
        if code != K.OK:
            raise self._workspace(code)
        mujoco.mj_inverse(self.model, self.data)
        water.raise_pending()
        if command(b) != K.OK:
            raise ParameterError(
                "wrench", self._st["wrench"].tolist(), "must be finite (ankle points, soles and wrench)"
            )
        self.telemetry.record[0]["fluid_world_est_x"] = v_world_x
        return self.command

    def _estimate(self, t: float) -> None:
        """The state estimate of this period (:mod:`aquawalk.balance.estimator`) into the telemetry,
        the feet's ankles where the footstep plan has them."""
        g = self.feet_grid
        k = g.index(t)
        self._ankles[0] = g.foot_x[0, k] - self.ankle_offset
        self._ankles[1] = g.foot_x[1, k] - self.ankle_offset
        self._kernels[5](self.estimator, self.readings.record, self._ankles)
        e, tl = self.estimator[0], self.telemetry.record[0]
        tl["com_x_est"], tl["dcm_x_est"], tl["fluid_force_x_est"] = e["com_x"], e["dcm_x"], e["fluid_force_x"]
        tl["fluid_force_x_obs"] = e["fluid_force_x_obs"]

    def _workspace(self, code: int) -> Exception:
        e = self._st["error"].tolist()
        leg = self.params.robot.leg
        value_code = 1 if code == K.ERR_LEG_LENGTH else 2
        return workspace_error(
            str(int(e[1]) + 1), value_code, e[2], e[3], e[4], leg.min_length, leg.max_length, leg.max_angle
        )

    # ------------------------------------------------------------------ planning (the strategies')
    def _plan(self, t: float, offset: float) -> None:
        if self._plan_in_tick:
            self._plan_due, self._plan_shift = True, offset  # the MPC's sample runs in this period's tick
            return
        self._reference_window(t, offset)
        jerk = self.planner.update(self.state, self._window, self._lower, self._upper)
        self._advance(t, jerk)

    def _reference_window(self, t: float, offset: float) -> None:
        """The Uzmp reference window plus ``offset`` and the support bounds, into the work arrays."""
        self._refresh_bundle()
        self._kernels[3](self._bundle, t, offset)

    def _advance(self, t: float, jerk: float) -> None:
        """Hold ``jerk`` (m/s^3) from ``t``: the CoM reference's segment and the next planning time."""
        self._kernels[4](self._bundle, t, float(jerk))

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
