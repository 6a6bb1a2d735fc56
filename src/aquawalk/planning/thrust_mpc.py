"""MPC with thrust (beyond the paper: its Section 5): jerk and thrust, the slip limit as a constraint.

The paper's MPC (:mod:`aquawalk.planning.mpc`: Np, Nc, jerk input, cost on the Uzmp error, the
jerk and the divergent component at the horizon) with the thrust ``T = (T_x, T_z)`` as two more
inputs, held with the same blocking as the jerk. The thrust enters

- the slip constraint (Eq 18 and 24 with thrust, below), which is what it is for;
- the cost, by the thrusters' electrical energy;
- not the planner's Uzmp. With thrust the Uzmp is Eq 8 with the thrust's moment about the
  ground (:mod:`aquawalk.hydro.thrust`), ``+ (z + r_z) T_x / (m g lambda)``, and a thrust that
  takes over the drag takes over the drag's moment with it. The planner's model is given by the
  controller (:func:`aquawalk.control.thrust.make_thrust_control`): by default the pendulum
  without damping, i.e. drag and thrust both left out of the Uzmp (the paper's Section 5: thrust
  "compensating for the hydrodynamic damping force"); with ``[thrust] plan_drag_compensated =
  false``, Eq 9 at ``[mpc] linearization_speed``, whose drag moment at walking speed is a
  fraction of the real one (12.2 N of drag against 42.9 N at 0.5 m/s).

  Measured on the twin (boom mount), a 0.5 m/s gait (0.3 m steps every 0.6 s): with Eq 9's drag
  the plan leans the centre of mass 0.61 s x 0.5 m/s = 0.3 m ahead of its Uzmp and the rear leg
  runs out of reach (workspace stop at 2.7 s); without, it walks. Adding the thrust's moment to
  the 0.02 m/s tangent made the plan slow to the slip limit (0.31 m/s) rather than thrust, and
  linearizing the drag along the plan as well stopped the first step out of reach (1.7 s).

Added to the cost: the thrusters' electrical energy,
``energy_weight * k T^2 / sqrt(T_ref) * dt`` per sample and axis, the quadratic that equals the
power curve ``k |T|^1.5`` at ``T_ref``, half the axis' largest thrust. Constraints, per sample
``i = 1..Np`` of the horizon:

- slip (Eq 18 and 24 with thrust), linearized along the previous plan's velocity ``vbar_i``::

      f_x,i = X_u xdot_i + X_u|u| (2 |vbar_i| xdot_i - vbar_i |vbar_i|) - T_x,i
      |f_x,i| <= kappa mu (m g lambda - T_z,i)          (kappa = [thrust] friction_margin)

  backwards (``-f_x,i``) with the linear drag ``X_u xdot_i`` alone, which lies below the true
  drag (the tangent goes negative at low speed and would see the feet slide back standing still).
  It is the steady form of item 1: the inertial term ``(m + m') xddot`` is left out (with it, a
  first version's jerk went bang-bang from solve to solve), the constants are the trunk's, and
  the velocity is relative to the current measured now (:attr:`ThrustMpcPlanner.fluid_velocity_mps`,
  held over the horizon: the planner does not know the future current). The linear drag of the
  backward row is below the true one only for a body moving faster than the water;
- the Uzmp inside the support region when the windows are given (as the constrained MPC);
- each thrust axis inside the thrusters' range, and changing by at most ``max_rate_n_per_s``.

The slip and support rows are soft: one slack ``e >= 0`` with cost ``rho e^2 + w e``, large enough
that the solution is the hard one whenever that exists (an exact penalty). The QP is solved by
DAQP; the slip rows change with the plan, so the constraint matrix is updated every solve
(hot-started from the last active set).

Where the slip constraint holds without thrust, the plan is the MPC's with zero thrust: thrust is
used only where the feet alone would slide.
"""

from __future__ import annotations

import math

import daqp
import numpy as np

from ..errors import SolverError
from ..hydro.thrust import ThrustPendulum
from ..params import MpcParams, Params, ThrustParams
from ..thrusters import thrust_box
from ..water.law import drag
from .mpc import CondensedQp, build_qp
from .planner import FloatArray, JerkModel, Planner

_UNBOUNDED = 1e20
_SLACK_QUADRATIC = 1.0  # times the largest diagonal entry of the jerk block (conditioning)
_SLACK_LINEAR = 1e6
#: the thrust variables of the QP are in units of this many newtons: it brings their Hessian
#: entries (energy ~1e-5 /N^2) near the jerk's (1e1-1e4); unscaled, DAQP's factorization of a
#: Hessian with a condition number of 1e12 returned points that were not optimal (measured)
_THRUST_UNIT_N = 300.0
#: the linearization velocity of the slip rows is clipped to this, m/s
_MAX_PLAN_SPEED_MPS = 3.0


def _planned_thrust_ranges(
    x_range_n: tuple[float, float], z_range_n: tuple[float, float], net_weight_n: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The thrust ranges the plan may use (N): the thrusters' along x, and theirs along z with the
    upward thrust at most half the net weight ``net_weight_n`` (N)."""
    tz_lo, tz_hi = z_range_n
    tz_hi = min(tz_hi, 0.5 * net_weight_n)  # never plan to lift more than half the net weight off the feet
    return x_range_n, (tz_lo, tz_hi)


class ThrustMpcPlanner(Planner):
    """The MPC with thrust inputs, the slip constraint and thrust limits (see the module docstring).

    After :meth:`update`, :attr:`thrust_xz` is the thrust (N, world x and z) to apply now and
    :attr:`thrust_next_xz` the planned one a sample later.
    """

    method = "mpc-thrust"

    def __init__(
        self,
        model: JerkModel,
        mpc: MpcParams,
        thrust: ThrustParams,
        body: ThrustPendulum,
        *,
        thrust_x_range_n: tuple[float, float],
        thrust_z_range_n: tuple[float, float],
        power_coefficient: float,
        replan_dt: float | None = None,
        support: bool = True,
    ) -> None:
        super().__init__(model, mpc.prediction_horizon)
        self.support = support
        self.params = mpc
        self.thrust_params = thrust
        self.body = body
        qp = build_qp(model, mpc)
        self._np, self._nc = mpc.prediction_horizon, mpc.control_horizon
        self._init_uzmp_model(model, body)
        x_range, z_range = _planned_thrust_ranges(thrust_x_range_n, thrust_z_range_n, body.uip.net_weight_n)
        self._init_energy(mpc, thrust, power_coefficient, x_range, z_range)
        self._init_cost(model, mpc, qp)
        self._init_prediction(model, qp)
        self._init_constraint_rows(thrust, body)
        self._init_bounds(x_range, z_range)
        self._init_solver(mpc, thrust, replan_dt)

    def _init_uzmp_model(self, model: JerkModel, body: ThrustPendulum) -> None:
        """The gains of the planner's Uzmp (Eq 8 with thrust, the planner's pendulum): thrust (m/N),
        drag (m/N), damping (N s/m, N s^2/m^2) and acceleration (s^2)."""
        pend = model.pendulum
        nw_plan = pend.net_weight_n
        #: the thrust's Uzmp gain (z + r_z) / (m g lambda) of Eq 9 with thrust (not used by the plan)
        self.thrust_gain_m_per_n = (pend.com_height + body.point_z_m) / nw_plan
        self._zw = pend.com_height / nw_plan
        self._pxu, self._pxuu = pend.linear_damping, pend.quadratic_damping
        self._ga = -pend.com_height * pend.apparent_mass_kg / nw_plan

    def _init_energy(
        self,
        mpc: MpcParams,
        thrust: ThrustParams,
        power_coefficient: float,
        x_range: tuple[float, float],
        z_range: tuple[float, float],
    ) -> None:
        """The energy weights per axis: the quadratic k T^2 / sqrt(T_ref) equal to k |T|^1.5 at T_ref
        (half the axis' largest thrust, at least 1 N), per sample of dt."""
        tx_lo, tx_hi = x_range
        tz_lo, tz_hi = z_range
        ref_x = max(0.5 * max(abs(tx_lo), abs(tx_hi)), 1.0)
        ref_z = max(0.5 * max(abs(tz_lo), abs(tz_hi)), 1.0)
        e = thrust.energy_weight * power_coefficient * mpc.dt
        self._cx, self._cz = e / math.sqrt(ref_x), e / math.sqrt(ref_z)

    def _init_cost(self, model: JerkModel, mpc: MpcParams, qp: CondensedQp) -> None:
        """The layout of the variables ``[slack, v, a, b]``, the weights and terminal rows of the cost,
        its Hessian (filled per solve) and its linear term with the slack's exact penalty."""
        nc = self._nc
        pred = qp.prediction
        m = pred.M
        n = 3 * nc + 1  # [slack, v, a, b]
        self._n = n
        sv, sa, sb = slice(1, 1 + nc), slice(1 + nc, 1 + 2 * nc), slice(1 + 2 * nc, 1 + 3 * nc)
        self._sv, self._sa, self._sb = sv, sa, sb
        self._q, self._r, self._qt = mpc.q_uzmp, mpc.r_jerk, mpc.terminal_weight
        w = model.divergent_row
        self._gt = w @ pred.Su[-1] @ m  # (nc,)
        self._pt = w @ pred.Sx[-1]  # (3,)
        self._mtm = m.T @ m
        self._h = np.zeros((n, n))
        self._slack_h = _SLACK_QUADRATIC * float(np.max(np.diag(qp.H)))
        self._f = np.zeros(n)
        self._f[0] = _SLACK_LINEAR * float(np.max(np.diag(qp.H)))

    def _init_prediction(self, model: JerkModel, qp: CondensedQp) -> None:
        """The prediction matrices at samples 1..Np: states from the state (``Sx``) and the free jerks
        (``Su M``), the velocity and acceleration rows, the Uzmp's (``G``, ``Px``) and its offset (m)."""
        pred = qp.prediction
        m = pred.M
        self._sx = pred.Sx  # (np, 3, 3)
        self._sum = np.einsum("ikj,jl->ikl", pred.Su, m)  # (np, 3, nc)
        self._vx, self._vu = pred.Sx[:, 1, :], self._sum[:, 1, :]
        self._ax, self._au = pred.Sx[:, 2, :], self._sum[:, 2, :]
        self._m = m
        self._g0, self._px0 = pred.G, pred.Px
        self._off = np.full(self._np, model.offset_m)

    def _init_constraint_rows(self, thrust: ThrustParams, body: ThrustPendulum) -> None:
        """The constraint matrix with its constant rate rows (the support and slip rows are filled per
        solve by :meth:`_rows_for`), and the real body's constants of the slip rows."""
        np_, nc, n = self._np, self._nc, self._n
        sa, sb = self._sa, self._sb
        # rows: support (np), slip + (np), slip - (np), rate a (nc), rate b (nc)
        self._rows = 3 * np_ + 2 * nc
        a = np.zeros((self._rows, n))
        diff = np.eye(nc) - np.eye(nc, k=-1)
        r0 = 3 * np_
        a[r0 : r0 + nc, sa] = diff
        a[r0 + nc : r0 + 2 * nc, sb] = diff
        self._a = a
        self._kappa_mu = thrust.friction_margin * body.uip.friction
        self._nw = body.uip.net_weight_n
        self._mass = body.uip.apparent_mass_kg
        self._xu, self._xuu = body.uip.linear_damping, body.uip.quadratic_damping

    def _init_bounds(self, x_range: tuple[float, float], z_range: tuple[float, float]) -> None:
        """The bound vectors: the slack >= 0 and each thrust axis inside its range (N) as simple
        bounds, the rows unbounded until :meth:`_rows_for` fills them."""
        n, nc = self._n, self._nc
        tx_lo, tx_hi = x_range
        tz_lo, tz_hi = z_range
        # simple bounds first (DAQP: the first n entries of the bounds are bounds on the variables)
        self._bu = np.full(n + self._rows, _UNBOUNDED)
        self._bl = np.full(n + self._rows, -_UNBOUNDED)
        self._bl[0] = 0.0
        self._bu[1 + nc : 1 + 2 * nc] = tx_hi
        self._bl[1 + nc : 1 + 2 * nc] = tx_lo
        self._bu[1 + 2 * nc : 1 + 3 * nc] = tz_hi
        self._bl[1 + 2 * nc : 1 + 3 * nc] = tz_lo
        self.thrust_x_range_n = (tx_lo, tx_hi)
        self.thrust_z_range_n = (tz_lo, tz_hi)

    def _init_solver(self, mpc: MpcParams, thrust: ThrustParams, replan_dt: float | None) -> None:
        """The thrust rate limits per sample and per replanning (N), the plan's shift between solves
        (samples), the variables' scaling, DAQP's model and the planner's state."""
        n, nc = self._n, self._nc
        self._rate_step = thrust.max_rate_n_per_s * mpc.dt
        replan = replan_dt if replan_dt is not None else mpc.dt
        self._rate_first = thrust.max_rate_n_per_s * replan
        self._shift = min(round(replan / mpc.dt), nc - 1)
        self._scale = np.ones(n)
        self._scale[1 + nc :] = _THRUST_UNIT_N
        self._hs = np.empty((n, n))
        self._fs = np.empty(n)
        self._solver = daqp.Model()
        self._setup = False
        self._v_prev = np.zeros(nc)
        self._planned = False
        #: the current along x (m/s, world) the slip rows assume over the horizon; the controller
        #: sets it from the fluid-velocity sensor (0: still water)
        self.fluid_velocity_mps = 0.0
        self.thrust_xz = np.zeros(2)
        self.thrust_next_xz = np.zeros(2)
        self.soft_solves = 0
        self.iterations = 0

    def reset(self, state: object = None) -> None:
        self._v_prev[:] = 0.0
        self._planned = False
        self.thrust_xz[:] = 0.0
        self.thrust_next_xz[:] = 0.0
        self.soft_solves = 0
        if self._setup:
            self._solver.update(sense=np.zeros_like(self._sense_full))

    def uzmp(self, x: float, xd: float, xdd: float, thrust_x: float) -> float:
        """The planner's Uzmp with thrust (Eq 8 + T, its own pendulum, still water), m."""
        water = drag(-xd, self._pxu, self._pxuu)  # still water: the flow relative to the body is -xd
        return x + self._ga * xdd + self._zw * water + self.thrust_gain_m_per_n * thrust_x

    def _rows_for(
        self, state: FloatArray, ref_window: FloatArray, lower: FloatArray | None, upper: FloatArray | None
    ) -> None:
        np_, nc = self._np, self._nc
        a, bu, bl, n = self._a, self._bu, self._bl, self._n
        sv, sa, sb = self._sv, self._sa, self._sb
        m = self._m
        gx = 0.0  # the thrust's moment is left out of the planner's Uzmp (module docstring)
        # linearization point: the previous plan's velocity, or (before the first plan) the speed now
        if self._planned:
            vbar = self._vx @ state + self._vu @ self._v_prev
        else:
            vbar = np.full(np_, float(state[1]))
        np.clip(vbar, -_MAX_PLAN_SPEED_MPS, _MAX_PLAN_SPEED_MPS, out=vbar)
        # the Uzmp rows: the MPC's (Eq 9 at [mpc] linearization_speed)
        off = self._off
        g, px = self._g0, self._px0
        pxs = px @ state
        # the cost: q |G v + gx M a + Px s + off - R|^2 + r |M v|^2 + qt (terminal)^2 + energy
        q, qt = self._q, self._qt
        h = self._h
        h[0, 0] = self._slack_h
        h[sv, sv] = 2.0 * (q * g.T @ g + self._r * self._mtm + qt * np.outer(self._gt, self._gt))
        h[sv, sa] = 2.0 * q * gx * g.T @ m
        h[sa, sv] = h[sv, sa].T
        h[sa, sa] = 2.0 * (q * gx * gx + self._cx) * self._mtm
        h[sb, sb] = 2.0 * self._cz * self._mtm
        err = pxs + off - ref_window[1:]
        term = float(self._pt @ state) - (float(ref_window[-1]) - self.model.offset_m)
        f = self._f
        f[sv] = 2.0 * q * g.T @ err + 2.0 * qt * term * self._gt
        f[sa] = 2.0 * q * gx * m.T @ err
        f[sb] = 0.0
        # support rows: lower <= G v + gx M a + Px s + off <= upper
        a[:np_, sv] = g
        a[:np_, sa] = gx * m
        if self.support and lower is not None and upper is not None:
            bu[n : n + np_] = upper[1:] - off - pxs
            bl[n : n + np_] = lower[1:] - off - pxs
        else:
            bu[n : n + np_] = _UNBOUNDED
            bl[n : n + np_] = -_UNBOUNDED
        # slip rows (the real body's constants), linearized along the same plan, in the velocity
        # relative to the fluid (the current measured now, held over the horizon)
        vf = self.fluid_velocity_mps
        ubar = vbar - vf
        absu = np.abs(ubar)
        k = self._xu + 2.0 * self._xuu * absu
        cs = -k * vf - self._xuu * ubar * absu
        row_v = k[:, None] * self._vu
        f_state = k * (self._vx @ state) + cs
        km = self._kappa_mu
        r1, r2 = np_, 2 * np_
        a[r1:r2, sv] = row_v
        a[r1:r2, sa] = -m
        a[r1:r2, sb] = km * m
        a[r1:r2, 0] = -1.0
        # backwards: the linear drag X_u xdot, below the true one at every speed (conservative;
        # the tangent at vbar, negative at low speed, would see the feet slide back standing still)
        a[r2 : 3 * np_, sv] = -self._xu * self._vu
        a[r2 : 3 * np_, sa] = m
        a[r2 : 3 * np_, sb] = km * m
        a[r2 : 3 * np_, 0] = -1.0
        bu[n + r1 : n + r2] = km * self._nw - f_state
        bl[n + r1 : n + r2] = -_UNBOUNDED
        bu[n + r2 : n + 3 * np_] = km * self._nw + self._xu * (self._vx @ state - vf)
        bl[n + r2 : n + 3 * np_] = -_UNBOUNDED
        # rate rows: first sample against the thrust applied now, then sample to sample
        r3 = n + 3 * np_
        step, first = self._rate_step, self._rate_first
        bu[r3 : r3 + 2 * nc] = step
        bl[r3 : r3 + 2 * nc] = -step
        bu[r3], bl[r3] = self.thrust_xz[0] + first, self.thrust_xz[0] - first
        bu[r3 + nc], bl[r3 + nc] = self.thrust_xz[1] + first, self.thrust_xz[1] - first

    def update(
        self,
        state: FloatArray,
        ref_window: FloatArray,
        lower_window: FloatArray | None = None,
        upper_window: FloatArray | None = None,
    ) -> float:
        self._rows_for(state, ref_window, lower_window, upper_window)
        # the support rows carry the slack on both sides: split into the upper and lower halves
        a_full, bu, bl = self._full_rows()
        sc, n = self._scale, self._n
        hs, fs = self._hs, self._fs
        np.multiply(self._h, np.outer(sc, sc), out=hs)
        np.multiply(self._f, sc, out=fs)
        a_full *= sc  # the rows in the scaled variables; the simple bounds too
        bu[:n] /= sc
        bl[:n] /= sc
        if not self._setup:
            flag, _ = self._solver.setup(hs, fs, a_full, bu, bl, self._sense_full)
            if flag < 0:
                raise SolverError("DAQP setup failed for the thrust MPC", {"exitflag": int(flag)})
            self._setup = True
        else:  # the Hessian is constant: the cost's linear term, the rows and their bounds change
            self._solver.update(f=fs, A=a_full, bupper=bu, blower=bl)
        xs, _, flag, info = self._solver.solve()
        x = np.asarray(xs) * sc
        if flag < 0:
            raise SolverError(
                "DAQP failed on the thrust MPC", {"exitflag": int(flag), "state": [float(s) for s in state]}
            )
        self.iterations = int(info["iterations"])
        slack = float(max(0.0, x[0]))
        self.last_violation = slack
        if slack > 1e-9:
            self.soft_solves += 1
        nc = self._nc
        v = np.asarray(x[self._sv])
        a = np.asarray(x[self._sa])
        b = np.asarray(x[self._sb])
        # the next solve starts one replanning period later: shift the plan by that many samples
        shift = self._shift
        if shift:
            self._v_prev[:-shift] = v[shift:]
            self._v_prev[-shift:] = v[-1]
        else:
            self._v_prev[:] = v
        self._planned = True
        self.thrust_xz[0], self.thrust_xz[1] = float(a[0]), float(b[0])
        j = 1 if nc > 1 else 0
        self.thrust_next_xz[0], self.thrust_next_xz[1] = float(a[j]), float(b[j])
        return float(v[0])

    def _full_rows(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The constraint rows with the support rows doubled (upper with -e, lower with +e)."""
        np_, n = self._np, self._n
        a = self._a
        if not hasattr(self, "_a_full"):
            self._a_full = np.zeros((a.shape[0] + np_, n))
            self._bu_full = np.empty(n + a.shape[0] + np_)
            self._bl_full = np.empty(n + a.shape[0] + np_)
            self._sense_full = np.zeros(n + a.shape[0] + np_, dtype=np.intc)
        af, bu, bl = self._a_full, self._bu_full, self._bl_full
        af[:np_] = a[:np_]
        af[:np_, 0] = -1.0  # G v + ... - e <= upper
        af[np_ : 2 * np_] = a[:np_]
        af[np_ : 2 * np_, 0] = 1.0  # G v + ... + e >= lower
        af[2 * np_ :] = a[np_:]
        bu[:n] = self._bu[:n]
        bl[:n] = self._bl[:n]
        bu[n : n + np_] = self._bu[n : n + np_]
        bl[n : n + np_] = -_UNBOUNDED
        bu[n + np_ : n + 2 * np_] = _UNBOUNDED
        bl[n + np_ : n + 2 * np_] = self._bl[n : n + np_]
        bu[n + 2 * np_ :] = self._bu[n + np_ :]
        bl[n + 2 * np_ :] = self._bl[n + np_ :]
        return af, bu, bl

    def slip_force_n(self, state: FloatArray, jerk: float) -> float:
        """The planner's ground friction force (N) for ``state`` with the thrust applied now."""
        del jerk
        xd, xdd = float(state[1]), float(state[2])
        water = drag(-xd, self._xu, self._xuu)  # still water: the flow relative to the body is -xd
        return float(self._mass * xdd - water - self.thrust_xz[0])


def make_thrust_planner(
    params: Params, model: JerkModel, *, replan_dt: float | None = None, support: bool = True
) -> ThrustMpcPlanner:
    """The thrust MPC for ``params`` (the slip constraint on the real body of ``[body]``)."""
    (xlo, xhi), (zlo, zhi) = thrust_box(params)
    k = float(np.mean(params.robot.thrusters.power_coefficient))
    return ThrustMpcPlanner(
        model,
        params.mpc,
        params.thrust,
        ThrustPendulum.from_params(params),
        thrust_x_range_n=(xlo, xhi),
        thrust_z_range_n=(zlo, zhi),
        power_coefficient=k,
        replan_dt=replan_dt,
        support=support,
    )


__all__ = ["ThrustMpcPlanner", "make_thrust_planner"]
