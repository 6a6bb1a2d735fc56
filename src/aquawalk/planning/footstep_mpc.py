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

import bisect
import dataclasses
import math
from typing import Any, NamedTuple

import daqp
import numpy as np

from ..bundles import BundleKind
from ..compiled import jitable, kernel, ready
from ..errors import SolverError
from ..params import FootstepParams, MpcParams
from ..records import f8, i8, new_record, record_type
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


class StepSchedule(NamedTuple):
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


#: the schedule's fields, in the order of :class:`StepSchedule` (one source for both)
_SCHEDULE_FIELDS = StepSchedule._fields
_SCHEDULE_DOCS = {
    "direction": "the stepping direction, +1 or -1 (downstream)",
    "foot_a_x": "the first stepping foot A now, m",
    "foot_b_x": "the other foot B now, m",
    "t_lift1": "A's lift-off from now, s",
    "t_land1": "A's landing from now, s",
    "t_lift2": "B's lift-off from now, s",
    "t_land2": "B's landing from now, s",
    "p1_fixed": "A's committed landing (NaN: free), m",
    "p2_fixed": "B's committed landing (NaN: free), m",
}

#: one solve's schedule (:class:`StepSchedule`'s fields, a free foothold NaN) and the previous
#: solution's footholds (the reference's, m): written as one tuple a solve
FOOTSTEP_SCHEDULE = record_type(
    (
        *(f8(name, doc=_SCHEDULE_DOCS[name]) for name in _SCHEDULE_FIELDS),
        f8("p1_prev", doc="A's landing in the previous solution, m"),
        f8("p2_prev", doc="B's landing in the previous solution, m"),
    )
)

#: the footstep MPC's limits and the constraint rows' layout (the first row of each block in the
#: constraint matrix; the bound vectors hold the two footholds' simple bounds first, so row ``r``
#: is bound ``r + 2``)
FOOTSTEP_LIMITS = record_type(
    (
        f8("dt", doc="the planner's sample time, s"),
        f8("half_sole", doc="half a sole less the support margin, m"),
        f8("reach_m", doc="leg reach from a foot in contact to the CoM, m"),
        f8("step_len_max", doc="the longest step the step time allows, m"),
        f8("max_step_m", doc="the longest step from the stance foot, m"),
        f8("slip_mps", doc="the CoM speed limit (Eq 24), m/s"),
        f8("step_weight", doc="the cost of a foothold away from its foot, 1/m^2"),
        i8("r_order", doc="the row p2 - p1"),
        i8("r_lo", doc="the first Uzmp lower-bound row"),
        i8("r_hi", doc="the first Uzmp upper-bound row"),
        i8("r_vel", doc="the first CoM velocity row"),
        i8("r_ra", doc="the first reach row of foot A"),
        i8("r_rb", doc="the first reach row of foot B"),
    )
)

_SOLVE_BUNDLE = BundleKind(
    "FootstepSolveBundle",
    (
        "sched",
        "lim",
        "state",
        "reach_idx",
        "d",
        "px",
        "vx",
        "xx_r",
        "fx",
        "f0",
        "fr",
        "bl",
        "bu",
        "f",
        "ref",
        "rd",
        "offset_m",
    ),
    __name__,
)


@jitable
def samples_before(t_rel: float, dt: float, n: int) -> int:
    """How many horizon samples ``i dt`` (i = 1..n) lie before the event at ``t_rel`` (s) from
    now: sample ``i`` is at or after it from ``i >= t_rel / dt`` less a round-off's 1e-9 (an event
    computed as a sum of periods lands on a sample's time within round-off, on either side). The
    phases of the samples are these counts: the constraint matrix's structure and the bounds read
    the same ones."""
    k = math.ceil(t_rel / dt - 1e-9) - 1
    return 0 if k < 0 else (n if k > n else k)


@kernel
def footstep_vectors(b: Any) -> tuple[int, int, int, int]:
    """The bounds, the Uzmp reference and the cost's linear term of one solve (in place); returns
    the samples before each of the schedule's four events (:func:`samples_before`), the phases
    the constraint matrix's structure must have.

    With the phase ``ph`` (0-4, the module docstring) of each sample ``i = 1..Np``, past how
    many of the record's events it is (:func:`samples_before`), the predicted Uzmp
    ``u_i = Px_i s_0 + offset + d_i`` (``state`` the planner's ``s_0``, ``d`` the fluid term):

    - the support rows: each edge's fixed part (the feet not yet moved: ``x_A`` downstream in
      phase 0, ``x_B`` in phase 1, ``x_B`` upstream in phases 0-2; the footholds' parts are the
      constraint matrix's ``p`` columns) less ``u_i``, widened by the half sole;
    - the velocity rows: ``+-v_slip - Vx_i s_0``; the reach rows: ``+-reach`` about each foot in
      contact less the predicted CoM ``Xx_i s_0`` (a swinging foot's row unbounded);
    - the footholds' simple bounds: ``p1`` between "no step" and the step-time length
      downstream (within ``max_step_m`` of ``B``), ``p2`` within it of ``x_B``, or each its
      committed landing; ``dir (p2 - p1)`` in ``[0, max_step_m]``;
    - the reference: the centre of the support of each phase with the previous solution's
      footholds (a committed one in their place); the linear term
      ``f = [-w x_A, -w x_B, Fx s_0 + f0 - Fr (ref - d)]`` with ``w = 2 step_weight``.
    """
    r = b.sched[0]
    lim = b.lim[0]
    np_ = b.d.size - 1
    dt = lim["dt"]
    events = (
        samples_before(r["t_lift1"], dt, np_),
        samples_before(r["t_land1"], dt, np_),
        samples_before(r["t_lift2"], dt, np_),
        samples_before(r["t_land2"], dt, np_),
    )
    _support_rows_and_reference(b, r, lim, events)
    _reach_rows(b, r, lim, events)
    _foothold_bounds(b, r, lim)
    _linear_term(b, r, lim)
    return events


@jitable
def _phase_of(i: int, events: tuple[int, int, int, int]) -> int:
    """The phase (0-4) of sample ``i`` (1..Np): past how many of the events it is."""
    return (
        (1 if i > events[0] else 0)
        + (1 if i > events[1] else 0)
        + (1 if i > events[2] else 0)
        + (1 if i > events[3] else 0)
    )


@jitable
def _support_rows_and_reference(b: Any, r: Any, lim: Any, events: tuple[int, int, int, int]) -> None:
    """The Uzmp rows (the support's fixed edges less the predicted Uzmp), the velocity rows and
    the Uzmp reference (the support's centre with the previous footholds)."""
    np_ = b.d.size - 1
    xa = r["foot_a_x"]
    xb = r["foot_b_x"]
    dn = r["direction"]
    h = lim["half_sole"]
    p1 = r["p1_prev"] if math.isnan(r["p1_fixed"]) else r["p1_fixed"]
    p2 = r["p2_prev"] if math.isnan(r["p2_fixed"]) else r["p2_fixed"]
    bl, bu, ref = b.bl, b.bu, b.ref
    pxs = np.dot(b.px, b.state)
    vxs = np.dot(b.vx, b.state)
    off = b.offset_m[0]
    slip = lim["slip_mps"]
    lo0 = 2 + lim["r_lo"]
    hi0 = 2 + lim["r_hi"]
    v0 = 2 + lim["r_vel"]
    for k in range(np_):
        ph = _phase_of(k + 1, events)
        down_fixed = xa if ph == 0 else (xb if ph == 1 else 0.0)
        up_fixed = xb if ph <= 2 else 0.0
        if dn < 0:
            lo_c = down_fixed - h
            hi_c = up_fixed + h
        else:
            hi_c = down_fixed + h
            lo_c = up_fixed - h
        u = b.d[k + 1] + pxs[k] + off
        bl[lo0 + k] = lo_c - u
        bu[hi0 + k] = hi_c - u
        bu[v0 + k] = slip - vxs[k]
        bl[v0 + k] = -slip - vxs[k]
        w_a = 0.0 if ph == 1 else (1.0 if ph == 3 else 0.5)
        w_b = 1.0 - w_a
        base = w_a * (xa if ph < 2 else 0.0) + w_b * (xb if ph < 4 else 0.0)
        ref[k + 1] = (0.0 if ph < 2 else w_a) * p1 + base + p2 * (0.0 if ph < 4 else w_b)
        if k == 0:
            ref[0] = xb if ph == 1 else 0.5 * (xa + xb)


@jitable
def _reach_rows(b: Any, r: Any, lim: Any, events: tuple[int, int, int, int]) -> None:
    """``+-reach`` about each foot in contact less the predicted CoM (unbounded while it swings)."""
    xa = r["foot_a_x"]
    xb = r["foot_b_x"]
    bl, bu = b.bl, b.bu
    xs = np.dot(b.xx_r, b.state)
    reach = lim["reach_m"]
    ra0 = 2 + lim["r_ra"]
    rb0 = 2 + lim["r_rb"]
    inf = _INF
    for j in range(b.reach_idx.size):
        ph = _phase_of(b.reach_idx[j] + 1, events)
        a_const = 0.0 if ph >= 2 else xa
        b_const = 0.0 if ph >= 4 else xb
        bu[ra0 + j] = (reach + a_const if ph != 1 else inf) - xs[j]
        bl[ra0 + j] = (-reach + a_const if ph != 1 else -inf) - xs[j]
        bu[rb0 + j] = (reach + b_const if ph != 3 else inf) - xs[j]
        bl[rb0 + j] = (-reach + b_const if ph != 3 else -inf) - xs[j]


@jitable
def _foothold_bounds(b: Any, r: Any, lim: Any) -> None:
    """The footholds' simple bounds and the order row ``dir (p2 - p1)`` in ``[0, max_step_m]``."""
    xa = r["foot_a_x"]
    xb = r["foot_b_x"]
    dn = r["direction"]
    bl, bu = b.bl, b.bu
    lmax = lim["step_len_max"]
    max_step = lim["max_step_m"]
    if math.isnan(r["p1_fixed"]):
        # from the stance foot B at most max_step_m, and within the step-time length of both
        # feet (so that the second step can still follow: dir (p2 - p1) >= 0, |p2 - x_B| <= l)
        from_b = min(max_step, lmax)
        if dn < 0:
            bl[0], bu[0] = min(max(xa - lmax, xb - from_b), xa), xa
        else:
            bl[0], bu[0] = xa, max(min(xa + lmax, xb + from_b), xa)
    else:
        bl[0] = bu[0] = r["p1_fixed"]
    if math.isnan(r["p2_fixed"]):
        bl[1], bu[1] = xb - lmax, xb + lmax
    else:
        bl[1] = bu[1] = r["p2_fixed"]
    o = 2 + lim["r_order"]
    if dn < 0:
        bl[o], bu[o] = -max_step, 0.0
    else:
        bl[o], bu[o] = 0.0, max_step


@jitable
def _linear_term(b: Any, r: Any, lim: Any) -> None:
    """``f = [-w x_A, -w x_B, Fx s_0 + f0 - Fr (ref - d)]``, ``w = 2 step_weight``."""
    for k in range(b.d.size):
        b.rd[k] = b.ref[k] - b.d[k]
    fxs = np.dot(b.fx, b.state)
    frd = np.dot(b.fr, b.rd)
    w = 2.0 * lim["step_weight"]
    b.f[0] = -w * r["foot_a_x"]
    b.f[1] = -w * r["foot_b_x"]
    for k in range(fxs.size):
        b.f[2 + k] = (fxs[k] + b.f0[k]) - frd[k]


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
        *,
        compiled: bool = True,
    ) -> None:
        self._init_models(model, mpc, footstep, foot_length_m, slip_mps)
        self.fluid = FluidTerm(model.pendulum, compiled=compiled)
        self._init_prediction()
        self._init_constraint_rows()
        self._init_cost(footstep)
        self._init_bounds()
        self._init_phase_buffers()
        self._init_solver(footstep)
        self._init_kernel(footstep, compiled)

    def _init_models(
        self,
        model: JerkModel,
        mpc: MpcParams,
        footstep: FootstepParams,
        foot_length_m: float,
        slip_mps: float,
    ) -> None:
        """The horizons (samples), the scheduled linearizations with their QPs and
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
        self._thresholds = [float(x) for x in self.thresholds]
        self.bucket = 0
        self.qp = self.qps[0]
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
        """The bound vectors (the two footholds' simple bounds first, then the rows) and the rows'
        senses (support, velocity and reach soft)."""
        np_, m_a = self.np, self.m - 2
        self._bu = np.full(self.m, _INF)
        self._bl = np.full(self.m, -_INF)
        sense = np.zeros(self.m, dtype=np.intc)
        soft = np.r_[
            np.arange(self._r_lo, self._r_vel + np_), np.arange(self._r_ra, m_a)
        ]  # support, velocity and reach rows
        sense[soft + 2] = _SOFT
        self._sense = sense
        self._hard_sense = sense.copy()

    def _init_phase_buffers(self) -> None:
        """The key of the schedule the rows were last built for (its direction and events), the
        fluid term and the Uzmp reference over the window (m), and the predicted CoM's rows at
        the reach samples."""
        np_ = self.np
        self._key: tuple[int, ...] | None = None
        self._ref = np.zeros(np_ + 1)
        self._d = np.zeros(np_ + 1)
        self._xx_r = np.ascontiguousarray(self._xx[self._reach_idx])

    def _init_solver(self, footstep: FootstepParams) -> None:
        """The last solution, and DAQP's model with the soft rows' weight (``1 / (soft_weight max
        diag H)``)."""
        self._last_p = (math.nan, math.nan)
        self.last_violation = 0.0
        self.iterations = 0
        self.last_solution: FootstepSolution | None = None
        self._solver = daqp.Model()
        self._setup_done = False
        scale = float(np.max(np.diag(self.qp.H)))
        self._rho = 1.0 / (footstep.soft_weight * scale)

    def _init_kernel(self, footstep: FootstepParams, compiled: bool) -> None:
        """The records of a solve (:data:`FOOTSTEP_SCHEDULE`, written each solve, and
        :data:`FOOTSTEP_LIMITS`: the limits and the rows' layout) and the kernel
        :func:`footstep_vectors` ready to run, with one bundle per linearization (its prediction
        rows and linear-term gains)."""
        self._lim = new_record(
            FOOTSTEP_LIMITS,
            {
                "dt": self.dt,
                "half_sole": self.half_sole,
                "reach_m": footstep.reach_m,
                "step_len_max": self.step_len_max,
                "max_step_m": footstep.max_step_m,
                "slip_mps": self.slip_mps,
                "step_weight": footstep.step_weight,
                "r_order": self._r_order,
                "r_lo": self._r_lo,
                "r_hi": self._r_hi,
                "r_vel": self._r_vel,
                "r_ra": self._r_ra,
                "r_rb": self._r_rb,
            },
        )
        self._sched = new_record(FOOTSTEP_SCHEDULE)
        self._state = np.zeros(3)
        self._compiled = compiled
        self._bundles: dict[int, Any] = {}
        self._vectors = ready(footstep_vectors, self._bundle(0), compiled=compiled)

    def _bundle(self, j: int) -> Any:
        """The kernel's bundle for linearization ``j`` (built at its first use)."""
        if j not in self._bundles:
            qp = self.qps[j]
            self._bundles[j] = _SOLVE_BUNDLE.make(
                {
                    "sched": self._sched,
                    "lim": self._lim,
                    "state": self._state,
                    "reach_idx": self._reach_idx,
                    "d": self._d,
                    "px": np.ascontiguousarray(qp.prediction.Px),
                    "vx": np.ascontiguousarray(self._vx),
                    "xx_r": self._xx_r,
                    "fx": np.ascontiguousarray(qp.Fx),
                    "f0": np.ascontiguousarray(qp.f0),
                    "fr": np.ascontiguousarray(qp.Fr),
                    "bl": self._bl,
                    "bu": self._bu,
                    "f": self._f,
                    "ref": self._ref,
                    "rd": np.zeros(self.np + 1),
                    "offset_m": np.array([self.models[j].offset_m]),
                },
                compiled=self._compiled,
            )
        return self._bundles[j]

    # ------------------------------------------------------------------------------------------
    def _events(self, s: StepSchedule) -> tuple[int, int, int, int]:
        """The samples before each of the schedule's events (:func:`samples_before`)."""
        n, dt = self.np, self.dt
        return (
            samples_before(s.t_lift1, dt, n),
            samples_before(s.t_land1, dt, n),
            samples_before(s.t_lift2, dt, n),
            samples_before(s.t_land2, dt, n),
        )

    def _phase(self, events: tuple[int, ...]) -> FloatArray:
        """Phase (0-4) of each sample i = 1..Np: past how many of the ``events`` it is."""
        i = np.arange(1, self.np + 1)
        n1, n2, n3, n4 = events
        return np.asarray((i > n1).astype(int) + (i > n2) + (i > n3) + (i > n4), dtype=float)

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

    # ------------------------------------------------------------------------------------------
    def reset(self) -> None:
        self._last_p = (math.nan, math.nan)
        if self._setup_done:
            self._solver.update(sense=self._hard_sense)

    def solve(self, state: FloatArray, flow_window: FloatArray, schedule: StepSchedule) -> FootstepSolution:
        """One solve from the planner state ``[x, xdot, xddot]`` with the flow window (m/s)."""
        s = schedule
        self.fluid.into(flow_window, self._d)
        j = bisect.bisect_right(self._thresholds, self.fluid.peak_mps)
        new_model = j != self.bucket
        if new_model:
            self._use_model(j)
        p_prev = self._last_p
        if not (math.isfinite(p_prev[0]) and math.isfinite(p_prev[1])):
            p_prev = (s.foot_a_x, s.foot_b_x)
        # the schedule in its fields' order (a None foothold stored as NaN, NumPy's float of None)
        self._sched[0] = (*s, *p_prev)
        self._state[:] = state
        events = self._vectors(self._bundle(self.bucket))
        key = (s.direction, *events)
        changed = key != self._key
        if changed:
            self._structure(s, self._phase(events))
            self._key = key
        f = self._f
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

    @property
    def fluid_window(self) -> FloatArray:
        """The last solve's fluid term over its flow window, samples 0..Np (Eq 13-14, m; a view)."""
        return self._d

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
        phase = self._phase(self._events(s))
        pa = np.where(phase >= 2, p1, s.foot_a_x)
        pb = np.where(phase >= 4, p2, s.foot_b_x)
        a_on = phase != 1
        b_on = phase != 3
        lo = np.minimum(np.where(a_on, pa, np.inf), np.where(b_on, pb, np.inf)) - h
        hi = np.maximum(np.where(a_on, pa, -np.inf), np.where(b_on, pb, -np.inf)) + h
        return lo, hi
