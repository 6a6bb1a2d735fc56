"""footstep-mpc (beyond the paper): flow-mpc with the next two footholds as decision variables.

After Herdt, Diedam, Wieber et al., "Online walking motion generation with automatic footstep
placement" (Advanced Robotics 2010): the step timing is fixed, the positions are free. The
decision vector is ``z = [p1, p2, v]``: ``p1`` the landing x of the first stepping foot ``A``
(the foot on the downstream side, so that ``p1 = x_A`` is "no step"), ``p2`` that of the other
foot ``B`` (m, world x), ``v`` the ``Nc`` free jerks of :mod:`aquawalk.planning.mpc`. With
``dir`` the stepping direction (downstream, the sign of the forecast flow) and the schedule

    phase 0  t < t_lift1            both feet down at x_A, x_B
    phase 1  t_lift1 <= t < t_land1 A swings: support of B only
    phase 2  t_land1 <= t < t_lift2 A at p1, B at x_B
    phase 3  t_lift2 <= t < t_land2 B swings: support of A at p1 only
    phase 4  t_land2 <= t           A at p1, B at p2

the Uzmp with the fluid term (:mod:`aquawalk.planning.flow_mpc`) at every sample ``i = 1..Np``
is constrained to the support of the feet in contact, each sole ``[x - L/2 + margin,
x + L/2 - margin]``:

    lower_i(p) <= Px_i s_0 + G_i v + offset + d_i <= upper_i(p)

where ``lower_i``/``upper_i`` are affine in ``p`` (the ordering below keeps them so:
``dir (p1 - x_A) >= 0``, ``dir (p2 - p1) >= 0``, i.e. the downstream edge is the foot last put
down). Leg reach and step time are constraints on the solution:

- step reach: ``|p1 - x_B| <= max_step_m``, ``|p2 - p1| <= max_step_m``;
- step time: a minimum-jerk swing of length ``l`` over ``swing_s`` peaks at ``1.875 l / swing_s``,
  so ``|p1 - x_A|``, ``|p2 - x_B| <= max_foot_speed_mps swing_s / 1.875``;
- leg reach: ``|x_i - x_foot| <= reach_m`` for each foot in contact at sample ``i`` (every
  :data:`REACH_STRIDE`-th sample), with ``x_i`` the predicted CoM;
- slip: ``|xdot_i| <= v_slip`` (Eq 24), as in the constrained MPC.

The cost is the MPC's (``H`` unchanged) plus ``step_weight (p - x)^2`` for each foot, so a step
is taken only where the constraints ask for one; its Uzmp reference is the centre of the
support each phase gives with the previous solution's footholds. The Hessian is constant; the
constraint matrix changes only when a phase boundary crosses a horizon sample (it is rebuilt
then, in place, and DAQP keeps its active set). The support and reach rows are soft (DAQP's soft
constraints, weight set relative to ``H``), so a push stronger than any step can answer still
gives a plan; the largest violation is in :attr:`FootstepMpc.last_violation`.
"""

from __future__ import annotations

import dataclasses
import math

import daqp
import numpy as np

from ..errors import SolverError
from ..params import FootstepParams, MpcParams
from .flow_mpc import FluidTerm, schedule_thresholds, scheduled_models
from .mpc import build_qp
from .planner import FloatArray, JerkModel

_INF = 1e20
#: DAQP's constraint-sense flag of a soft constraint
_SOFT = 8
#: reach rows are placed at every REACH_STRIDE-th horizon sample
REACH_STRIDE = 5
#: peak speed of a minimum-jerk swing over its mean speed
MIN_JERK_PEAK = 1.875


@dataclasses.dataclass(frozen=True)
class StepSchedule:
    """The two next steps relative to now (s; a past lift-off is <= 0) and the feet (m, world x).

    ``p1_fixed``/``p2_fixed``: a committed landing position (the swing is under way), else None.
    """

    direction: int
    foot_a_x: float
    foot_b_x: float
    t_lift1: float
    t_land1: float
    t_lift2: float
    t_land2: float
    p1_fixed: float | None = None
    p2_fixed: float | None = None


@dataclasses.dataclass
class FootstepSolution:
    """One solve: the first jerk (m/s^3), the footholds (m), the largest soft violation (m)."""

    jerk: float
    p1: float
    p2: float
    violation: float
    iterations: int


class FootstepMpc:
    """The footstep MPC: see the module docstring. ``solve(state, flow, schedule)`` per period."""

    method = "footstep-mpc"

    def __init__(
        self,
        model: JerkModel,
        mpc: MpcParams,
        footstep: FootstepParams,
        foot_length_m: float,
        slip_mps: float,
    ) -> None:
        self._init_models(model, mpc, footstep, foot_length_m, slip_mps)
        self._init_prediction()
        self._init_constraint_rows()
        self._init_cost(footstep)
        self._init_bounds()
        self._init_phase_buffers()
        self._init_solver(footstep)

    def _init_models(
        self,
        model: JerkModel,
        mpc: MpcParams,
        footstep: FootstepParams,
        foot_length_m: float,
        slip_mps: float,
    ) -> None:
        """The horizons (samples), the scheduled linearizations with their QPs, the fluid term, and
        the limits of the soles (half lengths, m), of a step (m) and of the CoM speed (m/s)."""
        self.model = model
        self.dt = model.dt
        self.params = footstep
        self.np = np_ = mpc.prediction_horizon
        self.nc = mpc.control_horizon
        self.window_length = np_ + 1
        self.horizon = np_
        self.models = scheduled_models(model)
        self.qps = [build_qp(m, mpc) for m in self.models]
        self.thresholds = schedule_thresholds(mpc.linearization_speed)
        self.bucket = 0
        self.qp = self.qps[0]
        self.fluid = FluidTerm(model.pendulum)
        self.half_length = 0.5 * foot_length_m
        self.half_sole = self.half_length - footstep.support_margin_m
        self.step_len_max = min(
            footstep.max_step_m, footstep.max_foot_speed_mps * footstep.swing_s / MIN_JERK_PEAK
        )
        self.slip_mps = float(slip_mps) if math.isfinite(slip_mps) else _INF

    def _init_prediction(self) -> None:
        """The prediction matrices of the first linearization at samples 1..Np: Uzmp (``Px``, ``G``),
        CoM velocity (``vx``, ``gv``) and CoM position (``xx``, ``gx``) from the state and the free
        jerks, and the samples of the reach rows."""
        pred = self.qp.prediction
        self._px = pred.Px
        self._g = pred.G
        self._vx, self._gv = pred.velocity()
        self._xx = np.ascontiguousarray(pred.Sx[:, 0, :])
        self._gx = np.ascontiguousarray(pred.Su[:, 0, :] @ pred.M)
        self._reach_idx = np.arange(REACH_STRIDE - 1, self.np, REACH_STRIDE)

    def _init_constraint_rows(self) -> None:
        """The layout of the constraint rows and the constraint matrix with its jerk columns (the
        footholds' columns are filled per schedule by :meth:`_structure`)."""
        np_, nc = self.np, self.nc
        nr = self._reach_idx.size
        n = nc + 2
        #: rows: p2 - p1, Uzmp lower (Np), Uzmp upper (Np), velocity (Np), reach A and B (nr each)
        self._r_order = 0
        self._r_lo = 1
        self._r_hi = 1 + np_
        self._r_vel = 1 + 2 * np_
        self._r_ra = 1 + 3 * np_
        self._r_rb = self._r_ra + nr
        m_a = self._r_rb + nr
        self.n, self.m = n, m_a + 2
        self._A = np.zeros((m_a, n))
        self._A[self._r_order, 0:2] = (-1.0, 1.0)
        self._A[self._r_lo : self._r_lo + np_, 2:] = self._g
        self._A[self._r_hi : self._r_hi + np_, 2:] = self._g
        self._A[self._r_vel : self._r_vel + np_, 2:] = self._gv
        self._A[self._r_ra : self._r_ra + nr, 2:] = self._gx[self._reach_idx]
        self._A[self._r_rb : self._r_rb + nr, 2:] = self._gx[self._reach_idx]

    def _init_cost(self, footstep: FootstepParams) -> None:
        """One Hessian per linearization (the MPC's ``H`` on the jerks, ``2 step_weight`` on each
        foothold) and the cost's linear term."""
        n = self.n
        w = 2.0 * footstep.step_weight
        self._hs = []
        for qp in self.qps:
            h = np.zeros((n, n))
            h[2:, 2:] = qp.H
            h[0, 0] = h[1, 1] = w
            self._hs.append(np.ascontiguousarray(h))
        self._h = self._hs[0]
        self._f = np.zeros(n)

    def _init_bounds(self) -> None:
        """The bound vectors (the two footholds' simple bounds first, then the rows), the rows'
        senses (support, velocity and reach soft) and views of the bound vectors per row block."""
        np_, m_a = self.np, self.m - 2
        nr = self._reach_idx.size
        self._bu = np.full(self.m, _INF)
        self._bl = np.full(self.m, -_INF)
        sense = np.zeros(self.m, dtype=np.intc)
        soft = np.r_[
            np.arange(self._r_lo, self._r_vel + np_), np.arange(self._r_ra, m_a)
        ]  # support, velocity and reach rows
        sense[soft + 2] = _SOFT
        self._sense = sense
        self._hard_sense = sense.copy()
        # views of the bound vectors, row blocks (bounds are offset by the two simple bounds)
        lo0, hi0, v0, ra0, rb0 = (
            2 + r for r in (self._r_lo, self._r_hi, self._r_vel, self._r_ra, self._r_rb)
        )
        self._bl_lo = self._bl[lo0 : lo0 + np_]
        self._bu_hi = self._bu[hi0 : hi0 + np_]
        self._bu_vel, self._bl_vel = self._bu[v0 : v0 + np_], self._bl[v0 : v0 + np_]
        self._bu_ra, self._bl_ra = self._bu[ra0 : ra0 + nr], self._bl[ra0 : ra0 + nr]
        self._bu_rb, self._bl_rb = self._bu[rb0 : rb0 + nr], self._bl[rb0 : rb0 + nr]

    def _init_phase_buffers(self) -> None:
        """The keys of the schedule the rows were last built for, and the per-sample data of the
        step schedule: support edges (m), Uzmp reference and fluid term (m), reach bounds (m)."""
        np_ = self.np
        nr = self._reach_idx.size
        self._key: tuple[int, ...] | None = None
        self._feet_key = (math.nan, math.nan)
        # per-sample phase data (filled by _structure): foot A/B in contact, A/B position source
        self._ref = np.zeros(np_ + 1)
        self._d = np.zeros(np_ + 1)
        self._t_rel = np.arange(1, np_ + 1) * self.dt
        self._lo_c = np.zeros(np_)
        self._hi_c = np.zeros(np_)
        self._tmp = np.zeros(np_)
        self._ref_base = np.zeros(np_ + 1)
        self._ref_c1 = np.zeros(np_ + 1)
        self._ref_c2 = np.zeros(np_ + 1)
        self._pxs = np.zeros(np_)
        self._xx_r = np.ascontiguousarray(self._xx[self._reach_idx])
        self._xs = np.zeros(nr)
        self._ra_u, self._ra_l = np.zeros(nr), np.zeros(nr)
        self._rb_u, self._rb_l = np.zeros(nr), np.zeros(nr)
        self._ra_on = self._rb_on = np.zeros(nr, dtype=bool)

    def _init_solver(self, footstep: FootstepParams) -> None:
        """The buffers of the cost's linear term, the last solution, and DAQP's model with the soft
        rows' weight (``1 / (soft_weight max diag H)``)."""
        self._fx_buf = np.zeros(self.nc)
        self._rd = np.zeros(self.np + 1)
        self._last_p = (math.nan, math.nan)
        self.last_violation = 0.0
        self.iterations = 0
        self.last_solution: FootstepSolution | None = None
        self._solver = daqp.Model()
        self._setup_done = False
        scale = float(np.max(np.diag(self.qp.H)))
        self._rho = 1.0 / (footstep.soft_weight * scale)

    # ------------------------------------------------------------------------------------------
    def _samples_before(self, t_rel: float) -> int:
        """How many horizon samples ``i dt`` (i = 1..Np) lie strictly before ``t_rel`` (s)."""
        k = math.ceil(t_rel / self.dt - 1e-9) - 1
        return 0 if k < 0 else (self.np if k > self.np else k)

    def _phase(self, s: StepSchedule) -> FloatArray:
        """Phase (0-4) of each sample i = 1..Np."""
        t = self._t_rel
        return np.asarray(
            (t >= s.t_lift1).astype(int) + (t >= s.t_land1) + (t >= s.t_lift2) + (t >= s.t_land2),
            dtype=float,
        )

    def _structure(self, s: StepSchedule, phase: FloatArray) -> None:
        """Fill the p-columns of the constraint matrix for this schedule (in place)."""
        np_, a = self.np, self._A
        dn = s.direction
        lo = slice(self._r_lo, self._r_lo + np_)
        hi = slice(self._r_hi, self._r_hi + np_)
        a[lo, 0:2] = 0.0
        a[hi, 0:2] = 0.0
        # the downstream edge: p1 from phase 2 on, p2 in phase 4; the upstream edge: p1 in phase 3-4
        down_p1 = (phase >= 2) & (phase != 4)
        down_p2 = phase == 4
        up_p1 = phase >= 3
        if dn < 0:
            a[lo, 0] = np.where(down_p1, -1.0, 0.0)
            a[lo, 1] = np.where(down_p2, -1.0, 0.0)
            a[hi, 0] = np.where(up_p1, -1.0, 0.0)
        else:
            a[hi, 0] = np.where(down_p1, -1.0, 0.0)
            a[hi, 1] = np.where(down_p2, -1.0, 0.0)
            a[lo, 0] = np.where(up_p1, -1.0, 0.0)
        pr = phase[self._reach_idx]
        nr = self._reach_idx.size
        ra = slice(self._r_ra, self._r_ra + nr)
        rb = slice(self._r_rb, self._r_rb + nr)
        a[ra, 0] = np.where(pr >= 2, -1.0, 0.0)
        a[rb, 1] = np.where(pr >= 4, -1.0, 0.0)
        self._order_dir = dn

    def _constants(self, s: StepSchedule, phase: FloatArray) -> None:
        """The parts of the bounds and of the reference that depend on the schedule only."""
        h = self.half_sole
        xa, xb, dn = s.foot_a_x, s.foot_b_x, s.direction
        # support: the fixed parts of each edge, per phase
        down_fixed = np.where(phase == 0, xa, np.where(phase == 1, xb, 0.0))
        up_fixed = np.where(phase <= 2, xb, 0.0)
        if dn < 0:
            self._lo_c[:] = down_fixed - h
            self._hi_c[:] = up_fixed + h
        else:
            self._hi_c[:] = down_fixed + h
            self._lo_c[:] = up_fixed - h
        # the Uzmp reference, the centre of the support: base + c1 p1 + c2 p2
        a_fix = phase < 2
        b_fix = phase < 4
        w_a = np.where(phase == 1, 0.0, np.where(phase == 3, 1.0, 0.5))
        w_b = 1.0 - w_a
        self._ref_base[1:] = w_a * np.where(a_fix, xa, 0.0) + w_b * np.where(b_fix, xb, 0.0)
        self._ref_base[0] = 0.5 * (xa + xb) if phase[0] != 1 else xb
        self._ref_c1[1:] = np.where(a_fix, 0.0, w_a)
        self._ref_c2[1:] = np.where(b_fix, 0.0, w_b)
        # leg reach: |x_i - x_foot| <= reach for a foot in contact at sample i
        pr = phase[self._reach_idx]
        r = self.params.reach_m
        a_on, b_on = pr != 1, pr != 3
        a_const = np.where(pr >= 2, 0.0, xa)
        b_const = np.where(pr >= 4, 0.0, xb)
        self._ra_u[:] = np.where(a_on, r + a_const, _INF)
        self._ra_l[:] = np.where(a_on, -r + a_const, -_INF)
        self._rb_u[:] = np.where(b_on, r + b_const, _INF)
        self._rb_l[:] = np.where(b_on, -r + b_const, -_INF)
        self._ra_on, self._rb_on = a_on, b_on

    def _bounds(self, s: StepSchedule, state: FloatArray, p_prev: tuple[float, float]) -> None:
        """Bounds and the Uzmp reference of this solve (in place)."""
        xa, xb, dn = s.foot_a_x, s.foot_b_x, s.direction
        bu, bl = self._bu, self._bl
        lmax = self.step_len_max
        p = self.params
        # simple bounds: p1 between "no step" and the reach/step-time limit, downstream
        if s.p1_fixed is not None:
            bl[0] = bu[0] = s.p1_fixed
        else:
            # from the stance foot B at most max_step_m, and within the step-time length of both
            # feet (so that the second step can still follow: dir (p2 - p1) >= 0, |p2 - x_B| <= l)
            from_b = min(p.max_step_m, lmax)
            if dn < 0:
                bl[0], bu[0] = min(max(xa - lmax, xb - from_b), xa), xa
            else:
                bl[0], bu[0] = xa, max(min(xa + lmax, xb + from_b), xa)
        if s.p2_fixed is not None:
            bl[1] = bu[1] = s.p2_fixed
        else:
            bl[1], bu[1] = xb - lmax, xb + lmax
        # ordering and step reach of the second step: dir (p2 - p1) in [0, max_step]
        o = 2 + self._r_order
        bl[o], bu[o] = (-p.max_step_m, 0.0) if dn < 0 else (0.0, p.max_step_m)
        ref = self._ref
        np.multiply(self._ref_c1, p_prev[0], out=ref)
        ref += self._ref_base
        ref += p_prev[1] * self._ref_c2
        off = self.model.offset_m
        d1 = self._d[1:]
        tmp = self._tmp
        np.dot(self._px, state, out=self._pxs)
        np.add(d1, self._pxs, out=tmp)
        tmp += off
        np.subtract(self._lo_c, tmp, out=self._bl_lo)
        np.subtract(self._hi_c, tmp, out=self._bu_hi)
        np.dot(self._vx, state, out=self._pxs)
        np.subtract(self.slip_mps, self._pxs, out=self._bu_vel)
        np.subtract(-self.slip_mps, self._pxs, out=self._bl_vel)
        xs = np.dot(self._xx_r, state, out=self._xs)
        np.subtract(self._ra_u, xs, out=self._bu_ra)
        np.subtract(self._ra_l, xs, out=self._bl_ra)
        np.subtract(self._rb_u, xs, out=self._bu_rb)
        np.subtract(self._rb_l, xs, out=self._bl_rb)

    # ------------------------------------------------------------------------------------------
    def reset(self) -> None:
        self._last_p = (math.nan, math.nan)
        if self._setup_done:
            self._solver.update(sense=self._hard_sense)

    def solve(self, state: FloatArray, flow_window: FloatArray, schedule: StepSchedule) -> FootstepSolution:
        """One solve from the planner state ``[x, xdot, xddot]`` with the flow window (m/s)."""
        s = schedule
        self.fluid.into(flow_window, self._d)
        j = int(np.searchsorted(self.thresholds, float(np.max(np.abs(flow_window))), side="right"))
        new_model = j != self.bucket
        if new_model:
            self._use_model(j)
        key = (
            s.direction,
            self._samples_before(s.t_lift1),
            self._samples_before(s.t_land1),
            self._samples_before(s.t_lift2),
            self._samples_before(s.t_land2),
        )
        changed = key != self._key
        if changed:
            phase = self._phase(s)
            self._structure(s, phase)
            self._key = key
        if changed or (s.foot_a_x, s.foot_b_x) != self._feet_key:
            self._constants(s, self._phase(s))
            self._feet_key = (s.foot_a_x, s.foot_b_x)
        p_prev = self._last_p
        if not (math.isfinite(p_prev[0]) and math.isfinite(p_prev[1])):
            p_prev = (s.foot_a_x, s.foot_b_x)
        if s.p1_fixed is not None:
            p_prev = (s.p1_fixed, p_prev[1])
        if s.p2_fixed is not None:
            p_prev = (p_prev[0], s.p2_fixed)
        self._bounds(s, state, p_prev)
        f = self._f
        qp = self.qp
        np.subtract(self._ref, self._d, out=self._rd)
        np.dot(qp.Fx, state, out=self._fx_buf)
        self._fx_buf += qp.f0
        f[2:] = self._fx_buf
        f[2:] -= qp.Fr @ self._rd
        w = 2.0 * self.params.step_weight
        f[0] = -w * s.foot_a_x
        f[1] = -w * s.foot_b_x
        if new_model and self._setup_done:
            self._solver.update(H=self._h, A=self._A)
            changed = False  # A is already refreshed
        if not self._setup_done:
            flag, _ = self._solver.setup(self._h, f, self._A, self._bu, self._bl, self._sense)
            if flag < 0:
                raise SolverError("DAQP setup failed for the footstep MPC", {"exitflag": int(flag)})
            n_soft = self.m
            self._solver.soft_weights(rho_l=np.full(n_soft, self._rho), rho_u=np.full(n_soft, self._rho))
            self._setup_done = True
        elif changed:
            self._solver.update(f=f, A=self._A, bupper=self._bu, blower=self._bl)
        else:
            self._solver.update(f=f, bupper=self._bu, blower=self._bl)
        z, _, flag, info = self._solver.solve()
        if flag < 0:
            raise SolverError(
                "DAQP failed on the footstep MPC",
                {"exitflag": int(flag), "state": [float(x) for x in state], "key": list(key)},
            )
        self.iterations = int(info["iterations"])
        # exit flag 2: optimal with some soft constraint relaxed; 1: every constraint holds
        viol = self.violation(z, state) if flag != 1 else 0.0
        self.last_violation = viol
        self._last_p = (float(z[0]), float(z[1]))
        sol = FootstepSolution(float(z[2]), float(z[0]), float(z[1]), viol, self.iterations)
        self.last_solution = sol
        return sol

    def _use_model(self, j: int) -> None:
        """Switch to linearization ``j`` of :func:`scheduled_models` (Hessian and Uzmp rows)."""
        self.bucket = j
        self.qp = qp = self.qps[j]
        self.model = self.models[j]
        self._px = qp.prediction.Px
        self._g = qp.prediction.G
        np_ = self.np
        self._A[self._r_lo : self._r_lo + np_, 2:] = self._g
        self._A[self._r_hi : self._r_hi + np_, 2:] = self._g
        self._h = self._hs[j]

    def violation(self, z: FloatArray, state: FloatArray) -> float:
        """Largest violation (m or m/s) of any row by the solution ``z`` (0 when all hold)."""
        r = self._A @ z
        bl, bu = self._bl[2:], self._bu[2:]
        v = max(float(np.max(bl - r, initial=0.0)), float(np.max(r - bu, initial=0.0)))
        v = max(v, float(self._bl[0] - z[0]), float(z[0] - self._bu[0]))
        v = max(v, float(self._bl[1] - z[1]), float(z[1] - self._bu[1]))
        return max(0.0, v)

    # -- for tests and plots -------------------------------------------------------------------
    def predicted(self, state: FloatArray, z: FloatArray) -> dict[str, FloatArray]:
        """Predicted CoM x, xdot and Uzmp (with the fluid term) at samples 1..Np for ``z``."""
        v = np.asarray(z[2:])
        return {
            "x": self._xx @ state + self._gx @ v,
            "xd": self._vx @ state + self._gv @ v,
            "uzmp": self._px @ state + self._g @ v + self.model.offset_m + self._d[1:],
        }

    def support(self, schedule: StepSchedule, p1: float, p2: float) -> tuple[FloatArray, FloatArray]:
        """The soles' support (lower, upper; m) at samples 1..Np the schedule gives with ``p1``, ``p2``."""
        s, h = schedule, self.half_length
        phase = self._phase(s)
        pa = np.where(phase >= 2, p1, s.foot_a_x)
        pb = np.where(phase >= 4, p2, s.foot_b_x)
        a_on = phase != 1
        b_on = phase != 3
        lo = np.minimum(np.where(a_on, pa, np.inf), np.where(b_on, pb, np.inf)) - h
        hi = np.maximum(np.where(a_on, pa, -np.inf), np.where(b_on, pb, -np.inf)) + h
        return lo, hi
