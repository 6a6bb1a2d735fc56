"""flow-mpc and footstep-mpc: the fluid term in the MPC's output, footholds chosen by the MPC."""

from __future__ import annotations

import numpy as np
import pytest

from aquawalk.hydro import UnderwaterPendulum
from aquawalk.params import Params
from aquawalk.planning.flow_mpc import FlowMpcPlanner
from aquawalk.planning.footstep_mpc import MIN_JERK_PEAK, REACH_STRIDE, FootstepMpc, StepSchedule
from aquawalk.planning.mpc import MpcPlanner
from aquawalk.planning.planner import JerkModel, planner_pendulum


def _model(params: Params) -> JerkModel:
    return JerkModel.build(planner_pendulum(params), params.mpc.linearization_speed, params.mpc.dt)


def _brute_force(planner: FlowMpcPlanner, state: np.ndarray, ref: np.ndarray, flow: np.ndarray) -> np.ndarray:
    """The flow-mpc cost written out and minimized by least squares (independent of the gains)."""
    j = planner.pick(flow)
    model = planner.models[j]
    p = planner.params
    pred = planner.qp.prediction  # A, B are the same for every linearization
    c = model.C
    px = pred.Sx.transpose(0, 2, 1) @ c
    g = np.einsum("k,ikj->ij", c, pred.Su) @ pred.M
    pend = model.pendulum
    d = np.asarray(pend.uzmp_aux(flow))
    w = model.divergent_row
    g_t = w @ pred.Su[-1] @ pred.M
    rows = [np.sqrt(p.q_uzmp) * g, np.sqrt(p.r_jerk) * pred.M, np.sqrt(p.terminal_weight) * g_t[None, :]]
    rhs = [
        np.sqrt(p.q_uzmp) * (ref[1:] - model.offset_m - d[1:] - px @ state),
        np.zeros(pred.M.shape[0]),
        np.sqrt(p.terminal_weight) * np.array([ref[-1] - model.offset_m - d[-1] - w @ pred.Sx[-1] @ state]),
    ]
    sol, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    return np.asarray(sol)


def test_flow_mpc_with_zero_flow_is_the_plain_mpc() -> None:
    params = Params()
    model = _model(params)
    plain = MpcPlanner(model, params.mpc)
    flow_mpc = FlowMpcPlanner(model, params.mpc)
    rng = np.random.default_rng(5)
    zero = np.zeros(plain.window_length)
    for _ in range(5):
        state = rng.normal(scale=(0.05, 0.05, 0.1))
        ref = 0.05 * np.cumsum(rng.normal(size=plain.window_length)) / 10
        assert flow_mpc.update_flow(state, ref, zero) == pytest.approx(plain.update(state, ref), abs=1e-9)
        np.testing.assert_allclose(
            flow_mpc.free_inputs_flow(state, ref, zero), plain.free_inputs(state, ref), rtol=1e-9, atol=1e-9
        )


@pytest.mark.parametrize("v", [-0.15, -0.3, 0.1])
def test_flow_mpc_gains_minimize_the_cost_with_the_fluid_term(v: float) -> None:
    params = Params()
    planner = FlowMpcPlanner(_model(params), params.mpc)
    rng = np.random.default_rng(2)
    state = rng.normal(scale=(0.05, 0.05, 0.1))
    ref = np.full(planner.window_length, 0.02)
    flow = v * (1.0 - np.exp(-np.arange(planner.window_length) * 0.1))
    expected = _brute_force(planner, state, ref, flow)
    np.testing.assert_allclose(planner.free_inputs_flow(state, ref, flow), expected, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("v", [-0.15, -0.2, 0.1])
def test_flow_mpc_in_a_constant_current_settles_where_the_moment_balance_says(v: float) -> None:
    """At rest in a current the Uzmp (Eq 8) is x + Uzmp_aux(v) (Eq 13-14): it must settle on the
    reference, so the CoM leans into the flow by Uzmp_aux; the plain MPC stays on the reference."""
    params = Params()
    model = _model(params)
    true = UnderwaterPendulum.from_params(params)
    ref_x = 0.02
    ref = np.full(model_window(params), ref_x)
    flow = np.full(ref.size, v)
    results = {}
    for name, planner in (
        ("flow", FlowMpcPlanner(model, params.mpc)),
        ("plain", MpcPlanner(model, params.mpc)),
    ):
        s = np.zeros(3)
        s[0] = ref_x
        for _ in range(int(30.0 / planner.dt)):
            if isinstance(planner, FlowMpcPlanner):
                jerk = planner.update_flow(s, ref, flow)
            else:
                jerk = planner.update(s, ref)
            planner.propagate(s, jerk, s)
        results[name] = s.copy()
    balance_x = ref_x - float(true.uzmp_aux(v))
    s = results["flow"]
    assert abs(s[1]) < 1e-4 and abs(s[2]) < 1e-4
    assert s[0] == pytest.approx(balance_x, abs=5e-3)
    assert float(true.uzmp(s[0], s[1], s[2], v)) == pytest.approx(ref_x, abs=5e-3)
    # the paper's model: the CoM stays on the reference and the true Uzmp is off by Uzmp_aux
    assert abs(float(true.uzmp(*results["plain"], v)) - ref_x) > 0.05


def model_window(params: Params) -> int:
    return params.mpc.prediction_horizon + 1


def _footstep(params: Params) -> FootstepMpc:
    slip = UnderwaterPendulum.from_params(params).slip_velocity_limit()
    return FootstepMpc(_model(params), params.mpc, params.footstep, params.gait.foot_length, slip)


def _rising_push(n: int, dt: float, peak: float, start_s: float) -> np.ndarray:
    t = np.arange(n) * dt
    return peak * np.clip((t - start_s) / 0.3, 0.0, 1.0)


def test_footstep_mpc_chooses_steps_inside_reach_step_time_and_support() -> None:
    params = Params()
    fp = params.footstep
    mpc = _footstep(params)
    n = mpc.window_length
    flow = _rising_push(n, mpc.dt, -0.2, 1.5)  # a push known 1.5 s ahead
    sched = StepSchedule(-1, 0.02, 0.02, fp.prep_s, fp.prep_s + fp.swing_s, 1.6 + 0.5, 2.1 + fp.swing_s)
    state = np.array([0.02, 0.0, 0.0])
    sol = mpc.solve(state, flow, sched)
    z = np.r_[sol.p1, sol.p2, mpc._solver.solve()[0][2:]]  # the solution vector of this solve
    # the MPC steps back (downstream), and every constraint holds on the solution
    assert sol.p1 < sched.foot_a_x - fp.commit_m
    assert sol.violation == pytest.approx(0.0, abs=1e-6)
    step_time_len = fp.max_foot_speed_mps * fp.swing_s / MIN_JERK_PEAK
    assert abs(sol.p1 - sched.foot_a_x) <= step_time_len + 1e-9
    assert abs(sol.p1 - sched.foot_b_x) <= fp.max_step_m + 1e-9
    assert abs(sol.p2 - sched.foot_b_x) <= step_time_len + 1e-9
    assert abs(sol.p2 - sol.p1) <= fp.max_step_m + 1e-9
    pred = mpc.predicted(state, z)
    lo, hi = mpc.support(sched, sol.p1, sol.p2)
    margin = fp.support_margin_m
    assert np.all(pred["uzmp"] >= lo + margin - 1e-6)
    assert np.all(pred["uzmp"] <= hi - margin + 1e-6)
    # leg reach at the reach samples: the CoM within reach_m of every foot in contact
    t = np.arange(1, n) * mpc.dt
    for i in range(REACH_STRIDE - 1, n - 1, REACH_STRIDE):
        feet = []
        if not sched.t_lift1 <= t[i] < sched.t_land1:
            feet.append(sol.p1 if t[i] >= sched.t_land1 else sched.foot_a_x)
        if not sched.t_lift2 <= t[i] < sched.t_land2:
            feet.append(sol.p2 if t[i] >= sched.t_land2 else sched.foot_b_x)
        for f in feet:
            assert abs(pred["x"][i] - f) <= fp.reach_m + 1e-6
    slip = UnderwaterPendulum.from_params(params).slip_velocity_limit()
    assert np.all(np.abs(pred["xd"]) <= slip + 1e-6)


def test_footstep_mpc_without_a_step_cannot_keep_the_uzmp_in_the_feet() -> None:
    """The same push with steps forbidden: the support rows must be violated (the step is needed)."""
    params = Params()
    forbidden = params.with_overrides(footstep={"max_foot_speed_mps": 0.01, "max_step_m": 0.01})
    fp = params.footstep
    sched = StepSchedule(-1, 0.02, 0.02, fp.prep_s, fp.prep_s + fp.swing_s, 1.6 + 0.5, 2.1 + fp.swing_s)
    state = np.array([0.02, 0.0, 0.0])
    mpc = _footstep(forbidden)
    flow = _rising_push(mpc.window_length, mpc.dt, -0.2, 1.5)
    sol = mpc.solve(state, flow, sched)
    assert sol.violation > 0.01


def _schedules() -> list[StepSchedule]:
    """Idle, the first step in flight (committed), between the steps, the second in flight; both
    directions, the stepping foot A on the downstream side (the module's convention)."""
    s: list[StepSchedule] = []
    for dn in (-1, 1):
        xa, xb = (-0.01, 0.02) if dn < 0 else (0.02, -0.01)
        p1 = xa + dn * 0.15
        s.append(StepSchedule(dn, xa, xb, 0.1, 0.61, 0.81, 1.32))
        s.append(StepSchedule(dn, xa, xb, -0.2, 0.31, 0.51, 1.02, p1_fixed=p1))
        s.append(StepSchedule(dn, xa, xb, -0.7, -0.19, 0.01, 0.52, p1_fixed=p1))
        s.append(StepSchedule(dn, xa, xb, -0.9, -0.4, -0.2, 0.31, p1_fixed=p1, p2_fixed=p1 + dn * 0.1))
    return s


@pytest.mark.parametrize("k", range(8))
def test_footstep_bounds_are_the_soles_support_less_the_predicted_uzmp(k: int) -> None:
    """The kernel's Uzmp rows: for any footholds ``p``, the lower and upper edges they give
    (bound + the predicted Uzmp of the state + the rows' ``p`` columns times ``p``) are the soles'
    support of :meth:`FootstepMpc.support` (feet in contact per phase, written with NumPy there)
    shrunk by the margin; the reach rows are ``reach_m`` about each foot in contact, the simple
    bounds hold a committed foothold."""
    params = Params()
    fp = params.footstep
    sched = _schedules()[k]
    mpc = _footstep(params)
    n = mpc.window_length
    flow = _rising_push(n, mpc.dt, -0.15, 0.4)
    state = np.array([0.01, -0.05, 0.2])
    mpc.solve(state, flow, sched)
    p = np.array([sched.foot_a_x + sched.direction * 0.12, sched.foot_b_x + sched.direction * 0.2])
    if sched.p1_fixed is not None:
        p[0] = sched.p1_fixed
    if sched.p2_fixed is not None:
        p[1] = sched.p2_fixed
    np_ = mpc.np
    a, bl, bu = mpc._A, mpc._bl[2:], mpc._bu[2:]
    u = mpc._px @ state + mpc.model.offset_m + mpc.fluid_window[1:]
    lo_rows = slice(mpc._r_lo, mpc._r_lo + np_)
    hi_rows = slice(mpc._r_hi, mpc._r_hi + np_)
    lower = bl[lo_rows] + u - a[lo_rows, :2] @ p
    upper = bu[hi_rows] + u - a[hi_rows, :2] @ p
    lo, hi = mpc.support(sched, p[0], p[1])
    margin = fp.support_margin_m
    np.testing.assert_allclose(lower, lo + margin, atol=1e-12)
    np.testing.assert_allclose(upper, hi - margin, atol=1e-12)
    # reach rows of foot A: |x_i - x_A| <= reach where A stands (unbounded while it swings)
    t = np.arange(1, np_ + 1) * mpc.dt
    xs = mpc._xx @ state
    for j, i in enumerate(range(REACH_STRIDE - 1, np_, REACH_STRIDE)):
        row = mpc._r_ra + j
        swinging = sched.t_lift1 <= t[i] < sched.t_land1
        foot = p[0] if t[i] >= sched.t_land1 else sched.foot_a_x
        if swinging:
            assert bu[row] > 1e19 and bl[row] < -1e19
        else:
            assert bu[row] + xs[i] - a[row, :2] @ p == pytest.approx(foot + fp.reach_m, abs=1e-12)
            assert bl[row] + xs[i] - a[row, :2] @ p == pytest.approx(foot - fp.reach_m, abs=1e-12)
    if sched.p1_fixed is not None:
        assert mpc._bl[0] == mpc._bu[0] == sched.p1_fixed


def test_footstep_phases_do_not_flip_on_a_round_off() -> None:
    """An event on a sample's time, computed two ways that differ by round-off (0.1 as the
    idle schedule's lift-off, 0.1 + 1e-16 once the step is under way), gives the same phases,
    constraint matrix and bounds: the phases are the counts of samples before each event."""
    params = Params()
    fp = params.footstep
    flow = np.full(params.mpc.prediction_horizon + 1, -0.1)
    state = np.array([0.0, -0.04, 0.0])
    out = []
    for lift in (0.1, 0.1 + 1e-16, 0.1 - 1e-16):
        mpc = _footstep(params)
        sched = StepSchedule(-1, 0.0, 0.02, lift, lift + fp.swing_s, lift + 1.0, lift + 1.5)
        mpc.solve(state, flow, sched)
        out.append((mpc._A.copy(), mpc._bl.copy(), mpc._bu.copy()))
    for a, bl, bu in out[1:]:
        np.testing.assert_array_equal(a, out[0][0])
        np.testing.assert_allclose(bl, out[0][1], atol=1e-12)
        np.testing.assert_allclose(bu, out[0][2], atol=1e-12)


def test_footstep_vectors_compiled_are_their_python_source() -> None:
    """The kernel's machine code and its source run as Python give the same bounds and cost."""
    params = Params()
    results = []
    for compiled in (True, False):
        slip = UnderwaterPendulum.from_params(params).slip_velocity_limit()
        mpc = FootstepMpc(
            _model(params), params.mpc, params.footstep, params.gait.foot_length, slip, compiled=compiled
        )
        flow = _rising_push(mpc.window_length, mpc.dt, -0.2, 0.5)
        for sched in _schedules():
            mpc.solve(np.array([0.01, -0.05, 0.2]), flow, sched)
            results.append(np.r_[mpc._bl, mpc._bu, mpc._f])
    half = len(results) // 2
    for fast, slow in zip(results[:half], results[half:], strict=True):
        np.testing.assert_allclose(fast, slow, rtol=1e-12, atol=1e-12)


def test_the_fluid_window_is_eq_13_14_compiled_or_not() -> None:
    """The compiled fluid term = its Python source = the pendulum's Uzmp_aux (Eq 13-14) at every
    sample, and its peak is the window's largest |v| (which picks the linearization)."""
    from aquawalk.planning.flow_mpc import FluidTerm

    pend = UnderwaterPendulum.from_params(Params())
    flow = np.random.default_rng(3).uniform(-0.4, 0.3, 91)
    out_c, out_py = np.empty(91), np.empty(91)
    fast, slow = FluidTerm(pend), FluidTerm(pend, compiled=False)
    fast.into(flow, out_c)
    slow.into(flow, out_py)
    assert np.array_equal(out_c, out_py)
    np.testing.assert_allclose(out_c, np.asarray(pend.uzmp_aux(flow)), rtol=1e-12, atol=1e-15)
    assert fast.peak_mps == slow.peak_mps == float(np.max(np.abs(flow)))
