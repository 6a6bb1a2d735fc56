"""Balance strategies of the walking controller: how a push of water is answered.

Chosen once, when the controller is built (``ControllerConfig.strategy``); each is an object
whose :meth:`Strategy.tick` the controller calls every period:

- ``paper``: the paper's reaction step (Eq 13-14: Uzmp_aux of the extreme of the sensed flow over
  the first 0.5 s added to the reference, a step when it leaves the feet). The baseline.
- ``flow-mpc``: the MPC's output model holds the fluid term (:mod:`aquawalk.planning.flow_mpc`),
  the sensed world flow held over the horizon; no Eq 14 offset.
- ``footstep-mpc``: flow-mpc with the next two footholds as decision variables
  (:mod:`aquawalk.planning.footstep_mpc`); the MPC's own choice of where to step is the reaction.
- ``upstream``: footstep-mpc fed by the upstream flow sensor's forecast
  (:class:`aquawalk.planning.forecast.UpstreamForecast`).
- ``oracle``: footstep-mpc with the true future flow (the controller is given the true
  ``[current]``): an upper bound, never a default.
- ``capture``: balance at the physical limit (beyond the paper; the default on the free mount).
  The footstep MPC re-planned every sample from the state estimate
  (:mod:`aquawalk.balance.estimator`), on the whole robot's water (the ``whole`` planner model:
  every body's drag and added mass), its centre of pressure asked of the ankles; one step at a
  time, its foothold frozen once committed (``[footstep] capture_freeze = "lift-off"``: once its
  foot lifts; never moved in flight, the upstream foot never brought back), the step's swing and
  reach those the hip cylinders allow
  (:func:`capture_footstep`).

Every strategy runs the reaction detector on the sensed flow, so that the runs report the same
disturbances; only ``paper`` acts on its offset.
"""

from __future__ import annotations

import abc
import bisect
import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, SolverError
from ..hydro import UnderwaterPendulum
from ..planning.flow_mpc import FlowMpcPlanner
from ..planning.footstep_mpc import FootstepMpc, StepSchedule
from ..planning.forecast import FlowForecast, HeldFlow, OracleFlow, UpstreamForecast
from ..planning.gait import LEFT, RIGHT, Footstep
from ..planning.planner import FloatArray, JerkModel, planner_pendulum
from .reference import GaitGrid

if TYPE_CHECKING:
    from ..interface import Readings

#: the controller a strategy drives (``aquawalk.control.controller.WalkingController``; not imported
#: here, the controller imports this module)
WalkingController = Any

#: a plan's largest constraint violation (m or m/s) still counted as holding (solver round-off)
HOLD_TOLERANCE_M = 1e-6

#: the strategies, as ``--strategy`` and the sweep axis ``strategy`` name them
STRATEGIES: tuple[str, ...] = ("paper", "flow-mpc", "footstep-mpc", "upstream", "oracle", "capture")


def check_strategy(name: str) -> None:
    if name not in STRATEGIES:
        raise ParameterError("strategy", name, "must be one of " + ", ".join(repr(s) for s in STRATEGIES))


class Strategy(abc.ABC):
    """One balance strategy; :meth:`tick` is called once per controller period."""

    name: str = ""

    def __init__(self, ctrl: WalkingController) -> None:
        self.ctrl = ctrl

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Back to the start of a run."""

    @abc.abstractmethod
    def tick(self, t: float, v_world_x: float, r: Readings) -> float:
        """Run the strategy at time ``t`` (s) with the sensed world flow ``v_world_x`` (m/s).

        Plans when a planner sample is due (``ctrl._plan`` / ``ctrl._advance``); returns the
        reference offset (m) it added to the Uzmp reference (Eq 14's, or 0).
        """

    #: the planned Uzmp's share of the fluid at the current sample (m): 0 for the still-water model
    fluid_share_m: float = 0.0


class PaperStrategy(Strategy):
    """The paper's reaction (Eq 13-14), exactly as the controller has always run it."""

    name = "paper"

    def tick(self, t: float, v_world_x: float, r: Readings) -> float:
        c = self.ctrl
        cfg = c.config
        offset = c.detector.update(t, v_world_x) if cfg.reaction else 0.0
        if cfg.reaction and len(c.detector.disturbances) > c._n_disturbances:
            c._plan_reaction_steps(t)
        if t >= c._next_plan_t - 1e-9:
            shift = offset
            if cfg.fluid_feedforward:
                # the planner's Uzmp has no fluid term: ask it for the reference less the shift the
                # sensed flow gives the true Uzmp now (Eq 13-14), held over the horizon
                shift -= float(c.detector.aux(v_world_x))
            c._plan(t, shift)
        return offset


def _jerk_model(ctrl: WalkingController, methods: tuple[str, ...]) -> JerkModel:
    if ctrl.config.method not in methods:
        raise ParameterError(
            "method",
            ctrl.config.method,
            f"must be one of {', '.join(map(repr, methods))} with strategy {ctrl.config.strategy!r}",
        )
    model: JerkModel = ctrl.planner.model
    return model


def _forecast(ctrl: WalkingController, kind: str) -> FlowForecast:
    p = ctrl.params
    n, dt = ctrl.planner.window_length, ctrl.plan_dt
    if kind == "oracle":
        return OracleFlow(p.current, n, dt)
    if kind == "upstream":
        return UpstreamForecast(p, n, dt)
    return HeldFlow(n)


class FlowMpcStrategy(Strategy):
    """flow-mpc: the fluid term in the MPC's output, the sensed world flow held over the horizon."""

    name = "flow-mpc"

    def __init__(self, ctrl: WalkingController) -> None:
        super().__init__(ctrl)
        model = _jerk_model(ctrl, ("mpc",))
        self.planner = FlowMpcPlanner(model, ctrl.params.mpc, compiled=bool(ctrl.params.control.compiled))
        ctrl.planner = self.planner
        self.forecast = _forecast(ctrl, "held")
        self._flow = np.zeros(self.planner.window_length)
        self._d0 = np.zeros(1)

    def reset(self) -> None:
        self.planner.reset()
        self.forecast.reset()
        self.fluid_share_m = 0.0

    def tick(self, t: float, v_world_x: float, r: Readings) -> float:
        c = self.ctrl
        c.detector.update(t, v_world_x)  # detection for the record only
        self.forecast.observe(t, v_world_x, r)
        if t >= c._next_plan_t - 1e-9:
            c._reference_window(t, 0.0)
            flow = self.forecast.window(t, self._flow)
            jerk = self.planner.update_flow(c.state, c._window, flow)
            # the planned Uzmp's share of the fluid and of the scheduled linearization (for the CoP)
            d0 = float(self.planner.fluid.into(flow[:1], self._d0)[0])
            self.fluid_share_m = self.planner.output_flow(c.state) - self.planner.output(c.state) + d0
            c._advance(t, jerk)
        return 0.0


class FootstepStrategy(Strategy):
    """footstep-mpc (``held`` flow), upstream (the upstream sensor's forecast), oracle (true flow).

    The steps' state machine: *idle* (both feet down; the MPC plans a first step after
    ``[footstep] prep_s`` and a second one after it; when the planned first foothold is more than
    ``commit_m`` from the foot, the step is committed: its lift-off, landing and foothold are fixed
    and added to the footstep plan), *step 1* (the second step still free; committed the same way
    ``prep_s`` before its lift-off, or dropped), *step 2*; back to idle when the last foot lands.
    """

    #: re-plan from the state estimate, footholds frozen once committed, one step at a time, the
    #: reaction's steps only outside the walking gait's own
    feedback = False
    frozen = False
    single_step = False
    own_steps_between_gait_steps = False

    def __init__(self, ctrl: WalkingController, forecast: str) -> None:
        super().__init__(ctrl)
        self.name = {"held": "footstep-mpc", "upstream": "upstream", "oracle": "oracle"}[forecast]
        model = self._model(ctrl)
        self.fp = self._footstep(ctrl.params)
        self.mpc = self._footstep_mpc(model, self.fp)
        self.forecast = _forecast(ctrl, forecast)
        self._flow = np.zeros(self.mpc.window_length)
        self._est = np.zeros(3)
        #: ``[control] plan_pull_time_s`` T: the share ``dt / (T + dt)`` of the way to the estimate
        #: the plan moves at each solve (dt between two solves; 0: never)
        tau = float(ctrl.params.control.plan_pull_time_s)
        self._pull = ctrl.replan_s / (tau + ctrl.replan_s) if tau > 0.0 else 0.0
        self.reset()

    def _model(self, ctrl: WalkingController) -> JerkModel:
        return _jerk_model(ctrl, ("mpc", "mpc-constrained"))

    def _footstep_mpc(self, model: JerkModel, footstep: Any) -> FootstepMpc:
        """A footstep MPC on ``model`` with the step limits ``footstep`` (``[footstep]``'s or the
        capture strategy's), the robot's soles and slip limit (Eq 24)."""
        p = self.ctrl.params
        slip = UnderwaterPendulum.from_params(p).slip_velocity_limit()
        return FootstepMpc(
            model, p.mpc, footstep, p.gait.foot_length, slip, compiled=bool(p.control.compiled)
        )

    def _may_step(self, t: float) -> bool:
        """Whether a step of its own may start at ``t`` (s): always, except
        (``own_steps_between_gait_steps``, the capture strategy) with the reaction off
        (``ControllerConfig.reaction``: the ankles alone) and within the walking gait's own steps
        (from a second before a lift-off to half a second after a landing), whose feet the gait
        places."""
        if not self.own_steps_between_gait_steps:
            return True
        if not self.ctrl.config.reaction:  # the reaction off: the ankles alone
            return False
        gait = self.ctrl.base_gait
        if self._busy_for is not gait:  # the gait's busy windows, merged and sorted (once a gait)
            spans = sorted((s.t_lift_s - 1.0, s.t_land_s + 0.5) for s in gait.steps)
            merged: list[list[float]] = []
            for lo, hi in spans:
                if merged and lo <= merged[-1][1]:
                    merged[-1][1] = max(merged[-1][1], hi)
                else:
                    merged.append([lo, hi])
            self._busy = ([m[0] for m in merged], [m[1] for m in merged])
            self._busy_for = gait
        starts, ends = self._busy
        k = bisect.bisect_right(starts, t) - 1
        return not (k >= 0 and t <= ends[k])

    _busy_for: Any = None
    _busy: tuple[list[float], list[float]] = ([], [])

    def _decision_state(self, c: WalkingController) -> FloatArray:
        """The state the steps are decided from: the plan's, or (``feedback``) the estimate's
        position and velocity (where the robot is, not where the plan put it)."""
        if not self.feedback:
            return c.state  # type: ignore[no-any-return]
        e = c.estimator[0]
        if e["started"] == 0.0:
            return c.state  # type: ignore[no-any-return]
        self._est[0], self._est[1], self._est[2] = e["com_x"], e["xd"], c.state[2]
        return self._est

    def _footstep(self, params: Any) -> Any:
        return params.footstep

    def reset(self) -> None:
        self.mode = "idle"
        self.direction = -1
        self.foot_a = RIGHT
        self.t_lift1 = self.t_land1 = self.t_lift2 = self.t_land2 = math.nan
        self.p1: float | None = None
        self.p2: float | None = None
        self.mpc.reset()
        self.forecast.reset()
        #: every solve's (t, p1, p2, violation) while a step is being considered or made
        self.solutions: list[tuple[float, float, float, float]] = []

    def _feet(self, t: float) -> tuple[float, float]:
        g = self.ctrl.feet_grid
        k = g.index(t)
        return float(g.foot_x[LEFT, k]), float(g.foot_x[RIGHT, k])

    def _schedule(self, t: float, flow: FloatArray) -> StepSchedule:
        fp = self.fp
        feet = self._feet(t)
        if self.mode == "idle":
            ext = float(flow[np.argmax(np.abs(flow))])
            if abs(ext) > self.ctrl.params.reaction.threshold_mps:
                self.direction = 1 if ext > 0 else -1
            dn = self.direction
            left, right = feet
            # A: the foot on the downstream side (a tie: the right foot, as the gait's first swing)
            if left == right:
                self.foot_a = RIGHT
            else:
                self.foot_a = LEFT if (left - right) * dn > 0 else RIGHT
            tl1 = fp.prep_s
            ta1 = tl1 + fp.swing_s
            tl2 = ta1 + fp.double_support_s
            return StepSchedule(dn, feet[self.foot_a], feet[1 - self.foot_a], tl1, ta1, tl2, tl2 + fp.swing_s)
        xa = self._from_a
        xb = feet[1 - self.foot_a] if self.mode == "step1" else self._from_b
        return StepSchedule(
            self.direction,
            xa,
            xb,
            self.t_lift1 - t,
            self.t_land1 - t,
            self.t_lift2 - t,
            self.t_land2 - t,
            None if self._retarget(t, self.t_lift1) else self.p1,
            self.p2 if self.mode == "step2" and not self._retarget(t, self.t_lift2) else None,
        )

    def _commit(self, foot: int, from_x: float, to_x: float, t_lift: float, t_land: float, new: bool) -> None:
        """Add the step to the footstep plan (``new``), or move the landing of the one just added."""
        c = self.ctrl
        if new:
            self._base_gait = c.feet_grid.gait
            c.reaction_steps_taken.append((t_lift, foot, from_x, to_x))
        else:
            c.reaction_steps_taken[-1] = (t_lift, foot, from_x, to_x)
        step = Footstep(foot, from_x, to_x, t_lift, t_land)
        gait = self._base_gait.with_steps((step,))
        c.feet_grid = c.ref_grid = GaitGrid(gait, c.period, c._margin)

    def _retarget(self, t: float, t_lift: float) -> bool:
        """A committed foothold is still re-optimized until mid-swing (never, when frozen)."""
        return not self.frozen and bool(t < t_lift + self.fp.retarget_fraction * self.fp.swing_s)

    def tick(self, t: float, v_world_x: float, r: Readings) -> float:
        c = self.ctrl
        c.detector.update(t, v_world_x)  # detection for the record only
        self.forecast.observe(t, v_world_x, r)
        if self.mode == "step2" and t >= self.t_land2:
            self.mode = "idle"
        if not t >= c._next_plan_t - 1e-9:
            return 0.0
        flow = self.forecast.window(t, self._flow)
        sched = self._schedule(t, flow)
        before = (self.mode, self.p1, self.p2)
        sol = self._decide(t, flow, sched)
        if self.feedback:
            # the motion: from the plan's own state, the steps as decided (the schedule made again
            # where a decision changed it). Its Uzmp reference is centred with the footholds the
            # decision's solve proposed (the solver's previous solution): the estimate reaches the
            # motion through them, even where no step can be taken.
            if (self.mode, self.p1, self.p2) != before:
                sched = self._schedule(t, flow)
            self._pull_plan(c)
            sol = self.mpc.solve(c.state, flow, sched)
        # the planned Uzmp's share of the fluid and of the scheduled linearization (for the CoP)
        m, base = self.mpc.model, c.planner.model
        lin = float((m.C - base.C) @ c.state) + m.offset_m - base.offset_m
        self.fluid_share_m = lin + float(self.mpc.fluid_window[0])  # this period's solve's, at now
        c._advance(t, sol.jerk)
        return 0.0

    def _pull_plan(self, c: WalkingController) -> None:
        """``[control] plan_pull_time_s`` T > 0: the plan's CoM position and velocity move
        ``dt / (T + dt)`` of the way to the estimate's (:meth:`_decision_state`; dt: the time
        between two solves), so that the plan follows the robot that is there over T while the leg
        servos' pull toward the plan stays the restoring action within it."""
        if self._pull == 0.0:
            return
        est = self._decision_state(c)
        if est is not self._est:  # no estimate yet (the plan's own state)
            return
        s = c.state
        s[0] += self._pull * (est[0] - s[0])
        s[1] += self._pull * (est[1] - s[1])

    def _decide(self, t: float, flow: FloatArray, sched: StepSchedule) -> Any:
        """The solve from the decision state and the steps it starts, moves or ends; its solution."""
        c = self.ctrl
        fp = self.fp
        decision = self._decision_state(c)
        try:
            sol = self.mpc.solve(decision, flow, sched)
        except SolverError:
            if decision is c.state:
                raise
            # no step within reach for where the estimate puts the robot: decide from the plan
            sol = self.mpc.solve(c.state, flow, sched)
        if self.mode != "idle" or abs(sol.p1 - sched.foot_a_x) > fp.commit_m:
            self.solutions.append((t, sol.p1, sol.p2, sol.violation))
        if (
            self.mode == "idle"
            and abs(sol.p1 - sched.foot_a_x) > fp.commit_m
            and self._may_step(t)
            and self._step_needed(decision, flow, sched)
        ):
            self.mode = "step1"
            self.t_lift1 = t + fp.prep_s
            self.t_land1 = self.t_lift1 + fp.swing_s
            self.t_lift2 = self.t_land1 + fp.double_support_s
            self.t_land2 = self.t_lift2 + fp.swing_s
            self.p1, self.p2 = sol.p1, None
            self._from_a = sched.foot_a_x
            self._commit(self.foot_a, sched.foot_a_x, sol.p1, self.t_lift1, self.t_land1, True)
        elif self.mode == "step1" and sched.p1_fixed is None and abs(sol.p1 - (self.p1 or 0.0)) > 1e-4:
            self.p1 = sol.p1
            self._commit(self.foot_a, self._from_a, sol.p1, self.t_lift1, self.t_land1, False)
        elif self.mode == "step1" and self.single_step:
            if t >= self.t_land1:
                self.mode = "idle"
        elif self.mode == "step1" and self.t_lift2 - t <= fp.prep_s:
            xb = sched.foot_b_x
            if abs(sol.p2 - xb) > fp.commit_m:
                self.mode = "step2"
                self.p2 = sol.p2
                self._from_b = xb
                self._commit(1 - self.foot_a, xb, sol.p2, self.t_lift2, self.t_land2, True)
            elif t >= self.t_land1:
                self.mode = "idle"
        elif self.mode == "step2" and sched.p2_fixed is None and abs(sol.p2 - (self.p2 or 0.0)) > 1e-4:
            self.p2 = sol.p2
            self._commit(1 - self.foot_a, self._from_b, sol.p2, self.t_lift2, self.t_land2, False)
        return sol

    def _step_needed(self, state: FloatArray, flow: FloatArray, sched: StepSchedule) -> bool:
        """Whether a step the MPC proposes is taken: always (a step is the MPC's decision)."""
        return True

    _from_a = 0.0
    _from_b = 0.0


def capture_footstep(params: Any) -> Any:
    """The ``[footstep]`` limits of the ``capture`` strategy: the swing the hip cylinders allow for
    the longest step (a triangular profile of the hip angle at 80 % of the cylinder's no-load rate
    ``hip_max_speed / hip_lever_arm``: ``2 atan(l / L0) / rate``, as the push ceiling's hardware
    step, docs/physics.md) and the foot's speed at that rate, never slower than ``[footstep]``'s."""
    from ..robot import standing_leg_length

    fp, act = params.footstep, params.robot.actuator
    rate = 0.8 * act.hip_max_speed / act.hip_lever_arm
    leg = standing_leg_length(params)
    swing = max(0.2, 2.0 * math.atan(fp.max_step_m / leg) / rate)
    return dataclasses.replace(
        fp,
        swing_s=min(fp.swing_s, swing),
        max_foot_speed_mps=max(fp.max_foot_speed_mps, rate * leg),
    )


class CaptureStrategy(FootstepStrategy):
    """capture (see the module docstring): the footstep MPC on the whole robot's water, re-planned
    from the state estimate, one frozen step at a time at the hardware's pace."""

    feedback = True
    frozen = True
    own_steps_between_gait_steps = True

    def __init__(self, ctrl: WalkingController) -> None:
        #: ``[footstep] capture_steps``: the downstream foot's step only, or the upstream foot's after it
        self.single_step = ctrl.params.footstep.capture_steps == 1
        #: ``[footstep] capture_forecast``: the on-board sensor's flow held, or the upstream sensor's
        super().__init__(ctrl, ctrl.params.footstep.capture_forecast)
        self.name = "capture"
        p = ctrl.params
        #: ``[footstep] capture_freeze``: the foothold fixed at commit, or re-optimized until lift-off
        self.frozen = p.footstep.capture_freeze == "commit"
        #: the MPC of its own steps (the hardware's pace) and the one within the walking gait's
        #: steps (``[footstep]``'s: the gait's pace, which the faster limits would not follow)
        self._own = (self.mpc, self.fp)
        self._walking = (self._footstep_mpc(self.mpc.model, p.footstep), p.footstep)
        #: ``[footstep] capture_trigger = "needed"``: the MPC of a stance without a step, whose
        #: feasibility vetoes the steps the ankles alone do not need
        self._hold: FootstepMpc | None = None
        if p.footstep.capture_trigger == "needed":
            self._hold = self._footstep_mpc(self.mpc.model, self.fp)

    _own: tuple[Any, Any] | None = None
    _walking: tuple[Any, Any] | None = None
    _hold: FootstepMpc | None = None

    def reset(self) -> None:
        if self._own is not None:
            self.mpc, self.fp = self._own
        super().reset()  # resets self.mpc: its own steps' MPC
        if self._walking is not None:
            self._walking[0].reset()
        if self._hold is not None:
            self._hold.reset()

    def tick(self, t: float, v_world_x: float, r: Readings) -> float:
        own = self.mode != "idle" or self._may_step(t)
        pair = self._own if own else self._walking
        assert pair is not None
        self.mpc, self.fp = pair
        return super().tick(t, v_world_x, r)

    def _step_needed(self, state: FloatArray, flow: FloatArray, sched: StepSchedule) -> bool:
        """``capture_trigger = "needed"``: a step is taken only where the plan without one (both
        feet down over the whole horizon, from the same state and flow) breaks a constraint: the
        Uzmp outside the support (Eq 8 with the fluid term), the CoM out of the legs' reach or
        faster than the slip limit (Eq 24). Where that plan holds, the ankles alone can."""
        if self._hold is None:
            return True
        never = 1e3  # s: past any horizon
        hold = StepSchedule(
            sched.direction, sched.foot_a_x, sched.foot_b_x, never, never, never, never, sched.foot_a_x
        )
        try:
            sol = self._hold.solve(state, flow, hold)
        except SolverError:
            return True
        return sol.violation > HOLD_TOLERANCE_M

    def _retarget(self, t: float, t_lift: float) -> bool:
        """``capture_freeze = "lift-off"``: a committed foothold is re-optimized until its foot lifts."""
        return not self.frozen and t < t_lift

    def _model(self, ctrl: WalkingController) -> JerkModel:
        _jerk_model(ctrl, ("mpc", "mpc-constrained"))
        p = ctrl.params
        return JerkModel.build(planner_pendulum(p, "whole"), p.mpc.linearization_speed, ctrl.plan_dt)

    def _footstep(self, params: Any) -> Any:
        return capture_footstep(params)


def make_strategy(ctrl: WalkingController) -> Strategy:
    """The strategy of ``ctrl.config.strategy`` for the controller ``ctrl``."""
    name = ctrl.config.strategy
    check_strategy(name)
    if name == "paper":
        return PaperStrategy(ctrl)
    if name == "flow-mpc":
        return FlowMpcStrategy(ctrl)
    if name == "capture":
        return CaptureStrategy(ctrl)
    return FootstepStrategy(ctrl, {"footstep-mpc": "held", "upstream": "upstream", "oracle": "oracle"}[name])
