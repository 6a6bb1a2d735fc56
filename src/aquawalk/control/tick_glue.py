"""The controller's side of the compiled tick: the arrays :func:`.tick.control_tick` works on.

:class:`CompiledTick` is built once per :class:`~aquawalk.control.controller.WalkingController`
(``[control] compiled = true``, the default). It lays the controller's constants, its state and
its own MuJoCo model's buffers out as NumPy arrays (views of ``MjData`` where the C functions
write), sets up a daqp workspace on the foot-wrench QP's arrays, and each period makes one call.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, WorkspaceError
from ..interface import READINGS_LAYOUT, Readings
from ..native import DaqpWorkspace, Frame
from . import tick as K
from .foot_wrench_qp import MAX_WRENCH

FloatArray = NDArray[np.float64]

_F = {f.name: k for k, f in enumerate(READINGS_LAYOUT.fields)}
_T, _JOINT, _CONTACTS, _FLUID, _IMU_V = (
    _F["t"],
    _F["joint_position"],
    _F["contacts"],
    _F["fluid_velocity"],
    _F["imu_velocity"],
)
_ANKLE, _ANKLE_V, _FOOT_FORCE = _F["ankle_angle"], _F["ankle_velocity"], _F["foot_force"]
_PITCH, _PITCH_RATE = _F["pitch"], _F["pitch_rate"]
#: rows of the kernel's scratch array (see control_tick), columns: at least nv
_WORK_ROWS = 12


class CompiledTick:
    """One compiled call per controller period for ``ctrl`` (see the module docstring)."""

    def __init__(self, ctrl: Any) -> None:
        """``ctrl``: the :class:`~aquawalk.control.controller.WalkingController` being built (not
        imported here: the controller imports this module)."""
        self.ctrl = ctrl
        params = ctrl.params
        inv = ctrl.inverse
        m, d = inv.model, inv.data
        leg = params.robot.leg
        p = np.zeros(K.P_SIZE)
        p[K.P_PERIOD] = ctrl.period
        p[K.P_COM_HEIGHT] = ctrl.com_height
        p[K.P_HIP_Z] = ctrl.hip_offset_z
        p[K.P_ANKLE_OFFSET] = ctrl.ankle_offset
        p[K.P_HEEL], p[K.P_TOE] = leg.heel, leg.toe
        p[K.P_SWING_HEIGHT] = ctrl.ref_grid.gait.swing_height
        p[K.P_HIP_ARM] = ctrl._hip_arm
        p[K.P_ALPHA_ENCODER] = ctrl._alpha_encoder
        p[K.P_KD_PITCH], p[K.P_KP_PITCH] = ctrl._kd_pitch, ctrl._kp_pitch
        p[K.P_MIN_LENGTH], p[K.P_MAX_LENGTH], p[K.P_MAX_ANGLE] = leg.min_length, leg.max_length, leg.max_angle
        qp = inv.qp
        p[K.P_MU], p[K.P_WF], p[K.P_WM] = qp.mu, qp._wf, qp._wm
        p[K.P_U_LIMIT] = ctrl.pi.u_limit
        p[K.P_LIGHT_SHARE], p[K.P_LIGHT_LEAK], p[K.P_SOLE_MARGIN] = (
            K.LIGHT_FOOT_SHARE,
            K.LIGHT_FOOT_LEAK_PER_S,
            K.SOLE_MARGIN,
        )
        p[K.P_MAX_WRENCH] = MAX_WRENCH
        fluid = inv.fluid
        p[K.P_PITCH_LINEAR] = getattr(fluid, "pitch_linear", 0.0)
        p[K.P_PITCH_QUADRATIC] = getattr(fluid, "pitch_quadratic", 0.0)
        p[K.P_UPPER_COM], p[K.P_LOWER_COM] = fluid.upper_com_m, fluid.lower_com_m
        from ..planning.mpc import MpcPlanner

        planner = ctrl.planner
        #: the paper's strategy with the unconstrained MPC and no thrusters (the defaults): its
        #: planner sample runs inside the tick (:meth:`plan_in_tick`)
        self.fast = (
            type(ctrl.strategy).__name__ == "PaperStrategy"
            and type(planner) is MpcPlanner
            and ctrl.thrust is None
        )
        p[K.P_PLAN_DT], p[K.P_GRID_DT], p[K.P_REPLAN] = ctrl.plan_dt, ctrl.ref_grid.dt, ctrl._replan_s
        p[K.P_GAIN_CONST] = planner.gain_const if self.fast else 0.0
        n_win = ctrl._window.size
        self.gain_ref = planner.gain_ref if self.fast else np.zeros(n_win)
        self.gain_state = planner.gain_state if self.fast else np.zeros(3)
        #: the jerk segment: its start (s), its jerk (m/s^3), the next planning time (s)
        self.seg = np.zeros(3)
        #: the planner's sample is due in this period's call (:meth:`plan_in_tick`), its shift (m)
        self._plan, self._shift = False, 0.0
        self.p = p
        jx = ctrl._j
        n_act = len(ctrl.actuator_names)
        ints = np.full(K.I_ACTUATED + n_act, -1, dtype=np.int64)
        ints[K.I_FREE] = int(ctrl.free)
        ints[K.I_PITCH_SERVO] = int(ctrl._pitch_servo)
        ints[K.I_CLIP] = int(ctrl.config.clip_reference)
        ints[K.I_NBODY] = m.nbody
        ints[K.I_PITCH_DOF] = inv._pitch_dof
        ints[K.I_N_ACT] = n_act
        for i in range(2):
            ints[K.I_Q1 + 2 * i], ints[K.I_L1 + 2 * i] = jx[f"Q{i + 1}"], jx[f"L{i + 1}"]
            ints[K.I_A1 + i] = jx.get(f"ankle{i + 1}", -1)
            ints[K.I_FOOT_BODY + i] = inv._foot_body[i]
        ints[K.I_SITES : K.I_SITES + 4] = inv._sites

        def bid(name: str) -> int:
            return int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name))

        names = ("trunk", "boom", "leg1_upper", "leg1_lower", "leg2_upper", "leg2_lower")
        ints[K.I_FLUID_BODIES : K.I_FLUID_BODIES + 6] = [bid(n) for n in names]
        ints[K.I_ACTUATED : K.I_ACTUATED + n_act] = inv._actuated
        self.ints = ints
        self.s = np.zeros(K.S_SIZE)
        self._coef_src: tuple[float, ...] | None = None
        self.coef = np.zeros(20)
        pi = ctrl.pi
        self.gains = np.vstack([pi.kp, pi.ki, pi.kc, pi.kv, ctrl._max_force, ctrl._max_speed])
        self.u = np.zeros(n_act)
        self.v_cyl = np.zeros(n_act)
        self.work = np.zeros((_WORK_ROWS, max(16, m.nv)))
        self.err = np.zeros(6)
        # MuJoCo's buffers of the controller's model (views: the C functions write there)
        self.d_arrays = (
            d.qpos, d.qvel, d.qacc, d.qfrc_inverse, d.xfrc_applied, d.xpos, d.xipos, d.site_xpos, d.xmat,
            d.moment_rowadr, d.moment_rownnz, d.moment_colind, d.actuator_moment,
        )  # fmt: skip
        self.m_ptr, self.d_ptr = int(m._address), int(d._address)
        # the foot-wrench QP's arrays (own copies; the Python QP keeps its own workspace)
        nx = qp._nv
        self.h = np.zeros((nx, nx))
        self.f = np.zeros(nx)
        self.a = qp._A.copy()
        self.bu = qp._bu.copy()
        self.bl = qp._bl.copy()
        self.g = qp._G.copy()
        self.h0 = qp._H0.copy()
        self.daqp = DaqpWorkspace(self.h, self.f, self.a, self.bu, self.bl)
        c, pi = ctrl, ctrl.pi
        #: the kernel's arguments that are the same objects every period (filled in place)
        self.static: tuple[Any, ...] = (
            c._seg_state, self.seg, c.state, c._window, c._lower, c._upper, self.gain_ref, self.gain_state,
            self.p, self.ints, self.s, self.coef, c.inverse.fluid.external_trunk_force,
            c.reference, c._q_ref, c._qd_ref, self.v_cyl, c._q_meas, self.gains, pi.integral, pi.leak, self.u,
            c._qpos, c._qvel, c._qacc, c._contact_active,
            self.m_ptr, self.d_ptr, *self.d_arrays,
            self.work, self.h, self.f, self.a, self.bu, self.bl, self.g, self.h0,
            self.daqp.x, self.daqp.state,
            self.daqp.work_ptr, self.daqp.problem_ptr, self.daqp.result_ptr, self.daqp.result_int,
            self.err,
        )  # fmt: skip
        self._frame_src: tuple[Any, ...] = ()
        self.frame = self._build_frame()
        self._tick_fn: Any = K.control_tick
        self._window_fn: Any = K.reference_window

    def reset(self) -> None:
        """What :meth:`WalkingController.reset` resets in the Python tick: the feet's state machine,
        the landing corrections and the encoders' first sample (the lift and the planned loads
        carry over, as there)."""
        s = self.s
        s[K.S_TOUCHED : K.S_TOUCHED + 2] = 0.0
        s[K.S_DESCENT : K.S_DESCENT + 2] = 0.0
        s[K.S_WAS_STANCE : K.S_WAS_STANCE + 2] = 1.0
        s[K.S_LANDING : K.S_LANDING + 2] = 0.0
        s[K.S_Q_MEAS_INIT] = 0.0

    def _coefficients(self) -> FloatArray:
        src = self.ctrl.inverse.fluid._coef
        if src is not self._coef_src:  # the fluid's coefficients were assigned anew
            self.coef[:] = src
            self._coef_src = src
        return self.coef

    def prepare(self) -> None:
        """Compile (or load) the kernels now, so that the first period does not wait for them."""
        if getattr(K.control_tick, "prepare", None) is None:
            return  # the kernel was replaced by its Python source (tests)
        K.control_tick.prepare(*self._args(Readings.empty().current(), 0.0))  # type: ignore[attr-defined]
        K.reference_window.prepare(*self._window_args(0.0, 0.0))  # type: ignore[attr-defined]
        # call the machine code itself from now on (not through the first-call wrapper)
        self._tick_fn = K.control_tick.machine()  # type: ignore[attr-defined]
        self._window_fn = K.reference_window.machine()  # type: ignore[attr-defined]

    def _window_args(self, t: float, offset: float) -> tuple[Any, ...]:
        c = self.ctrl
        rg, g = c.ref_grid, c.feet_grid
        return (
            t, c.plan_dt, offset, c.config.clip_reference, rg.dt, rg.uzmp_ref, c._shift_grid,
            g.dt, g.support_lower, g.support_upper, c._window, c._lower, c._upper,
        )  # fmt: skip

    def window(self, t: float, offset: float) -> None:
        """The MPC's reference window and support bounds (``reference_window``) for ``t``, ``offset``."""
        self._window_fn(*self._window_args(t, offset))

    def plan_in_tick(self, shift: float) -> None:
        """With :attr:`fast`: the planner's sample is due this period, its reference offset by
        ``shift`` (m); :meth:`run` makes the kernel run it before steps 3-6."""
        self._plan, self._shift = True, shift

    def run(self, r: Readings, offset: float) -> FloatArray:
        """Steps 3-6 of the controller (and the planner's sample when :meth:`plan_in_tick` asked
        for it) for the readings ``r`` and the strategy's ``offset`` (m)."""
        c = self.ctrl
        seg = self.seg
        seg[0], seg[1] = c._seg_t0, c._seg_jerk
        plan = self._plan
        self._plan = False
        code = self._tick_fn(*self._args(r.current(), offset, plan, self._shift))
        if plan:
            c._seg_t0, c._seg_jerk, c._next_plan_t = float(seg[0]), float(seg[1]), float(seg[2])
        if code != K.OK:
            self._raise(code)
        return self.u

    def _args(self, v: list[Any], offset: float, plan: bool = False, shift: float = 0.0) -> tuple[Any, ...]:
        """The kernel's arguments for the readings' values ``v`` (:meth:`Readings.current`)."""
        c = self.ctrl
        t = v[_T]
        rg, fg = c.ref_grid, c.feet_grid
        model = c.planner.model
        self._coefficients()
        src = self._frame_src
        if (
            rg is not src[0]
            or fg is not src[1]
            or c._shift_grid is not src[2]
            or c._standing is not src[3]
            or model.C is not src[4]
            or rg.n != src[5]
            or fg.n != src[6]
        ):  # the grids were rebuilt or grew (a reaction step, a reset): their arrays are new
            self.frame = self._build_frame()
        return (
            t, fg.index(t), rg.index(t), offset, model.offset_m, c.strategy.fluid_share_m, plan, shift,
            v[_JOINT], v[_CONTACTS], v[_FLUID], v[_IMU_V], v[_ANKLE], v[_ANKLE_V],
            v[_FOOT_FORCE], float(v[_PITCH]), float(v[_PITCH_RATE]), self.frame.array,
        )  # fmt: skip

    def _build_frame(self) -> Frame:
        """The kernel's frame (:data:`.tick.TICK_FRAME`): the grids' arrays now and :attr:`static`."""
        c = self.ctrl
        rg, fg = c.ref_grid, c.feet_grid
        model = c.planner.model
        self._frame_src = (rg, fg, c._shift_grid, c._standing, model.C, rg.n, fg.n)
        items = (
            model.C, rg.uzmp_ref, c._shift_grid, c._standing, fg.support_lower, fg.support_upper, fg.contact,
            fg.foot_x, fg.foot_z, fg.foot_vx, fg.foot_vz, fg.foot_ax, fg.foot_az, *self.static,
        )  # fmt: skip
        return Frame(items, K.TICK_FRAME)

    def _raise(self, code: int) -> Any:
        e = self.err
        if code == K.ERR_WRENCH:
            raise ParameterError("wrench", e.tolist(), "must be finite (ankle points, soles and wrench)")
        leg = self.ctrl.params.robot.leg
        name = str(int(e[1]) + 1)
        target = (float(e[2]), float(e[3]))
        if code == K.ERR_LEG_LENGTH:
            raise WorkspaceError(
                name,
                target,
                f"needs L = {e[4]:.4f} m, outside [{leg.min_length:g}, {leg.max_length:g}] m",
            )
        raise WorkspaceError(
            name, target, f"needs Q = {e[4]:.4f} rad, outside [-{leg.max_angle:g}, {leg.max_angle:g}] rad"
        )
