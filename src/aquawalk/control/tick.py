"""The controller's per-period arithmetic: three compiled stages around MuJoCo's inverse dynamics.

One controller period (:meth:`~aquawalk.control.controller.WalkingController.step`), after the
balance strategy has run:

1. :func:`tick_references` — the paper's MPC sample when it is due and the strategy is the
   paper's (the reference window, the gain's jerk, the exact step of Eq 10-11); the CoM reference
   of the held jerk; the walking state machine of the feet; the legs' inverse kinematics
   (:func:`~aquawalk.control.legs.leg_ik`); the reference pose written into the controller's own
   MuJoCo model, and the sensed flow into its water;
2. ``mujoco.mj_inverse`` on that model: Eq 15's left-hand side, the water it believes in
   included (:mod:`aquawalk.water`, with the sensed flow);
3. :func:`tick_command` — the loaded soles and the ground wrench the motion needs, distributed
   over the soles by the QP of Eq 16-18 (:mod:`~aquawalk.control.sole_qp`), the sole wrenches
   back into joint efforts (``J^T``), the actuators' forces, the PI with dynamic compensation of
   Fig 6 (:func:`~aquawalk.control.pi.pi_law`), the free mount's pitch loop and ankle bounds: the
   :class:`~aquawalk.interface.Command`.

Each stage is a :func:`~aquawalk.compiled.kernel` on one :data:`~.records.TICK_BUNDLE` (the
records of :mod:`~aquawalk.control.records`, the gait grids, the model's buffers); with
``[control] compiled = false`` the same source runs as plain Python.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable, kernel
from ..kinematics import add_wrench
from ..numerics import clip, larger, smaller
from ..planning.mpc import mpc_jerk
from ..planning.planner import jerk_step
from .legs import IK_LENGTH, IK_OK, leg_ik
from .pi import pi_law
from .sole_qp import sole_qp

FloatArray = NDArray[np.float64]

#: share of a sole's extent the ankle may use for its centre of pressure (free mount)
SOLE_MARGIN = 0.9
#: a stance foot planned to carry less than this share of the load is "light" (see step 4)
LIGHT_FOOT_SHARE = 0.15
#: leak rate (1/s) of the hip integrator of such a light stance foot
LIGHT_FOOT_LEAK_PER_S = 5.0
#: ``[control] remeasure_stance_feet``: the time constant with which the lighter of two stance
#: feet's target follows its measured place, s
REMEASURE_TIME_S = 0.1

#: the stages' return codes
OK, ERR_LEG_LENGTH, ERR_LEG_ANGLE, ERR_WRENCH = 0, 1, 2, 3


@jitable
def grid_index(t: float, step_s: float, dt: float, i: int, n: int) -> int:
    """The grid index of ``t + i step_s`` on a grid of ``dt``: ``rint``, at most ``n - 1``."""
    v = np.rint(float(i) * (step_s / dt) + t / dt)
    return int(v if v < n - 1 else float(n - 1))


@jitable
def fill_window(
    t: float, step_s: float, offset: float, clipped: bool, ref_dt: float, uzmp_ref: FloatArray,
    shift: FloatArray, feet_dt: float, support_lower: FloatArray, support_upper: FloatArray,
    window: FloatArray, lower: FloatArray, upper: FloatArray,
) -> None:  # fmt: skip
    """The planner's Uzmp reference window (m) at ``t + i step_s`` plus ``offset`` and the
    standing shift, the support bounds of the feet's grid, the window held inside them."""
    n_ref, n_feet = uzmp_ref.size, support_lower.size
    for i in range(window.size):
        kr = grid_index(t, step_s, ref_dt, i, n_ref)
        window[i] = uzmp_ref[kr] + offset
        window[i] += shift[kr]
        kf = grid_index(t, step_s, feet_dt, i, n_feet)
        lower[i], upper[i] = support_lower[kf], support_upper[kf]
        if clipped:
            window[i] = clip(window[i], lower[i], upper[i])


@jitable
def advance_segment(st: Any, t: float, jerk: float, step: float) -> None:
    """Hold ``jerk`` (m/s^3) from ``t`` (s) for ``step`` s: the CoM reference's segment starts at
    the planner's state, which steps exactly over it (Eq 10-11), and the next planning time."""
    ps, ss = st["plan_state"], st["seg_state"]
    ss[0], ss[1], ss[2] = ps[0], ps[1], ps[2]
    st["seg_t0"], st["seg_jerk"] = t, jerk
    ps[0], ps[1], ps[2] = jerk_step(ps[0], ps[1], ps[2], jerk, step)
    st["next_plan_t"] = t + step


@jitable
def index_of(t: float, dt: float, n: int) -> int:
    """The index of time ``t`` on a grid of ``dt`` and ``n`` samples (rounded, held in the grid)."""
    v = np.rint(t / dt)
    return 0 if v < 0.0 else (n - 1 if v >= n else int(v))


@kernel
def tick_flow(b: Any) -> tuple[float, float]:
    """Stage 0: the readings' time and the sensed flow in the world along x (m/s): the sensor's
    reading (relative to the trunk) plus the trunk velocity through the sensor's own low-pass,
    so that both terms lag alike (the strategy's input)."""
    r, st = b.readings[0], b.state[0]
    a = b.consts[0]["alpha_sensor"]
    lp, iv = st["v_trunk_lp"], r["imu_velocity"]
    lp[0] += a * (iv[0] - lp[0])
    lp[1] += a * (iv[1] - lp[1])
    t = r["t"]
    b.inp[0]["t"] = t
    return t, r["fluid_velocity"][0] + lp[0]


@kernel
def reference_window(b: Any, t: float, offset: float) -> None:
    """:func:`fill_window` into the bundle's window for ``t`` (s) and ``offset`` (m)."""
    c = b.consts[0]
    fill_window(
        t, c["plan_dt"], offset, c["clip"] != 0, c["grid_dt"], b.uzmp_ref, b.shift, c["grid_dt"], b.lower,
        b.upper, b.window, b.lower_w, b.upper_w,
    )  # fmt: skip


@kernel
def advance_plan(b: Any, t: float, jerk: float) -> None:
    """:func:`advance_segment` over the replanning period (a strategy's own planner sample)."""
    advance_segment(b.state[0], t, jerk, b.consts[0]["replan_s"])


@jitable
def plan_sample(b: Any, t: float, shift: float) -> None:
    """The paper's MPC sample (Np, Nc; unconstrained: a gain): the window plus ``shift``, the jerk
    ``gain_const + gain_ref . window - gain_state . state``, the exact step."""
    c = b.consts[0]
    fill_window(
        t, c["plan_dt"], shift, c["clip"] != 0, c["grid_dt"], b.uzmp_ref, b.shift, c["grid_dt"], b.lower,
        b.upper, b.window, b.lower_w, b.upper_w,
    )  # fmt: skip
    st = b.state[0]
    jerk = mpc_jerk(c["gain_const"], b.gain_ref, b.window, b.gain_state, st["plan_state"])
    advance_segment(st, t, jerk, c["replan_s"])


@jitable
def foot_stance(b: Any, i: int, k: int) -> bool:
    """The walking state machine of foot ``i`` at feet-grid index ``k``: a stance foot now?"""
    st = b.state[0]
    con = b.readings[0]["contacts"]
    switch = con[i, 0] != 0 or con[i, 1] != 0
    if b.contact[i, k]:
        if not switch and st["touched"][i] == 0.0 and b.foot_z[i, k] <= 0.0:
            # planned down but not touching yet: keep descending slowly (late touch-down)
            st["descent"][i] = smaller(st["descent"][i] + 0.02 * b.consts[0]["period"], 0.02)
            return False
        st["touched"][i] = 1.0
        return True
    # swinging: a touch-down late in the descent ends the swing early (the foot stays down)
    if switch and b.foot_vz[i, k] < 0.0 and b.foot_z[i, k] < 0.25 * b.consts[0]["swing_height"]:
        st["touched"][i] = 1.0
        return True
    st["touched"][i] = 0.0
    st["descent"][i] = 0.0
    return False


@jitable
def correct_landing(b: Any, i: int, k: int) -> None:
    """At touch-down of foot ``i``: where it really landed relative to the other foot, from the
    legs' encoders (``L_i sin(Q_i - pitch) - L_j sin(Q_j - pitch)``), so that the two stance legs
    do not hold inconsistent targets (a closed loop through the floor)."""
    st = b.state[0]
    r = b.readings[0]
    jp = r["joint_position"]
    th = r["pitch"] if b.consts[0]["free"] != 0 else 0.0
    j = 1 - i
    measured = jp[2 + i] * math.sin(jp[i] - th) - jp[2 + j] * math.sin(jp[j] - th)
    planned = b.foot_x[i, k] - (b.foot_x[j, k] + st["landing"][j])
    st["landing"][i] = measured - planned


@jitable
def lighter_stance_foot(b: Any, i: int) -> bool:
    """Foot ``i`` bore less of the planned load than the other last period, both stance feet."""
    st = b.state[0]
    j = 1 - i
    load = st["foot_load"]
    lighter: bool = st["was_stance"][i] != 0.0 and st["was_stance"][j] != 0.0 and load[i] < load[j]
    return lighter


@jitable
def lifted_foot(b: Any, i: int) -> bool:
    """``[control] unload_lifted_feet``: foot ``i``, a stance foot last period as the other one
    was, shows no closed switch while the other does: it has lifted off the floor (the robot rocks
    onto the other foot), and it is neither loaded by the force QP nor remeasured (where it is
    measured is no foothold) until a switch closes again."""
    st, con = b.state[0], b.readings[0]["contacts"]
    j = 1 - i
    on_i = con[i, 0] != 0 or con[i, 1] != 0
    on_j = con[j, 0] != 0 or con[j, 1] != 0
    lifted: bool = (
        b.consts[0]["unload_lifted"] != 0
        and st["was_stance"][i] != 0.0
        and st["was_stance"][j] != 0.0
        and on_j
        and not on_i
    )
    return lifted


@jitable
def remeasure_landing(b: Any, i: int, k: int, gain: float) -> None:
    """``[control] remeasure_stance_feet``: stance foot ``i``'s landing correction moved by
    ``gain`` of the way to :func:`correct_landing`'s measure now (a foot that slid, or whose legs
    disagree with the floor, is targeted where it is: the two stance legs then hold consistent
    targets and do not press the feet apart)."""
    st = b.state[0]
    old = st["landing"][i]
    correct_landing(b, i, k)
    st["landing"][i] = old + gain * (st["landing"][i] - old)


@jitable
def light_foot(b: Any, i: int) -> bool:
    """Foot ``i`` bore under the light share of the planned load last period while the other foot
    is a stance foot too."""
    st = b.state[0]
    load = st["foot_load"]
    total = load[0] + load[1]
    light: bool = (
        st["was_stance"][1 - i] != 0.0 and total > 0.0 and load[i] < b.consts[0]["light_share"] * total
    )
    return light


@jitable
def leg_targets(
    b: Any, i: int, k: int, stance: bool, cx: float, cxd: float, cxdd: float, ik: FloatArray
) -> int:
    """Foot ``i``'s sole target and the leg's inverse kinematics into ``ik``, the reference pose
    and the joint references; a code (:data:`OK` or a leg's workspace error)."""
    c, st, tl = b.consts[0], b.state[0], b.telemetry[0]
    hip_z = c["com_height"] + c["hip_z"]
    fx = b.foot_x[i, k] - c["ankle_offset"] + st["landing"][i]
    fz = b.foot_z[i, k] - st["descent"][i]
    vx, vz, ax, az = b.foot_vx[i, k], b.foot_vz[i, k], b.foot_ax[i, k], b.foot_az[i, k]
    if stance:
        fz = smaller(fz, 0.0)
        vx = vz = ax = az = 0.0
    lmin, lmax, amax = c["min_length"], c["max_length"], c["max_angle"]
    if c["free"] != 0:
        # the ankle keeps the sole flat: the leg's world angle is the IK's, the trunk upright
        dx, dz = fx - cx, fz - hip_z
        code = leg_ik(lmin, lmax, amax, dx, dz, vx - cxd, vz, ax - cxdd, az, ik)
        if code != IK_OK:
            return _workspace(st, code, i, dx, dz, ik[0])
        ia = c["dof_ankle"][i]
        b.qpos[ia], b.qvel[ia], b.qacc[ia] = -ik[0], -ik[2], -ik[4]
        st["q_ref"][4 + i], st["qd_ref"][4 + i] = -ik[0], -ik[2]
    else:
        # the foot is rigid with the leg: tilted by Q, its heel (Q > 0) or toe (Q < 0) is the
        # lowest point; lift the ankle so that point, not the ankle, is at the planned height
        lift = st["lift"][i]
        for _ in range(2):
            dx, dz = fx - cx, fz + lift - hip_z
            code = leg_ik(lmin, lmax, amax, dx, dz, vx - cxd, vz, ax - cxdd, az, ik)
            if code != IK_OK:
                return _workspace(st, code, i, dx, dz, ik[0])
            sq = math.sin(ik[0])
            lift = larger(larger(c["heel"] * sq, -c["toe"] * sq), 0.0)
        st["lift"][i] = lift
        fz += lift
    iq, il = c["dof_q"][i], c["dof_l"][i]
    b.qpos[iq], b.qpos[il] = ik[0], ik[1]
    b.qvel[iq], b.qvel[il] = ik[2], ik[3]
    b.qacc[iq], b.qacc[il] = ik[4], ik[5]
    st["q_ref"][i], st["q_ref"][2 + i] = ik[0], ik[1]
    st["qd_ref"][i], st["qd_ref"][2 + i] = ik[2], ik[3]
    if i == 0:
        tl["foot_1_ref_x"], tl["foot_1_ref_z"], tl["foot_1_stance"] = (
            fx + c["ankle_offset"],
            fz,
            1.0 if stance else 0.0,
        )
    else:
        tl["foot_2_ref_x"], tl["foot_2_ref_z"], tl["foot_2_stance"] = (
            fx + c["ankle_offset"],
            fz,
            1.0 if stance else 0.0,
        )
    return OK


@jitable
def _workspace(st: Any, code: int, i: int, dx: float, dz: float, value: float) -> int:
    e = st["error"]
    out = ERR_LEG_LENGTH if code == IK_LENGTH else ERR_LEG_ANGLE
    e[0], e[1], e[2], e[3], e[4] = out, i, dx, dz, value
    return out


@jitable
def com_reference(b: Any) -> tuple[float, float, float]:
    """The CoM reference of the held jerk at the period's time, the planned Uzmp, the reference
    and the support into the telemetry."""
    c, st, inp, tl = b.consts[0], b.state[0], b.inp[0], b.telemetry[0]
    t, k, kr = inp["t"], inp["k"], inp["k_ref"]
    tau = t - st["seg_t0"]
    s0, j = st["seg_state"], st["seg_jerk"]
    cx = s0[0] + s0[1] * tau + 0.5 * s0[2] * tau * tau + j * math.pow(tau, 3.0) / 6.0
    cxd = s0[1] + s0[2] * tau + 0.5 * j * tau * tau
    cxdd = s0[2] + j * tau
    cp = inp["cp"]
    tl["com_ref_x"], tl["com_ref_xd"], tl["com_ref_xdd"] = cx, cxd, cxdd
    tl["uzmp_plan"] = (cp[0] * cx + cp[1] * cxd + cp[2] * cxdd) + inp["cp_offset"] + inp["fluid_share"]
    lo, hi = b.lower[k], b.upper[k]
    ref = b.uzmp_ref[kr] + inp["offset"] + b.shift[kr]
    tl["uzmp_ref"] = smaller(larger(ref, lo), hi) if c["clip"] != 0 else ref
    tl["uzmp_aux_offset"], tl["support_lower"], tl["support_upper"] = inp["offset"], lo, hi
    return cx, cxd, cxdd


@kernel
def tick_references(
    b: Any, offset: float, cp_offset: float, fluid_share: float, plan: bool, shift: float
) -> int:  # fmt: skip
    """Stage 1 (see the module docstring) for the strategy's Uzmp ``offset`` (m), the planner's
    output offset and fluid share (m), and, with ``plan``, the paper's MPC sample with the reference
    shifted by ``shift`` (m): :data:`OK` or a leg's workspace error (then the bundle's
    ``state.error`` holds the code, the leg, the target and the value)."""
    c, st, inp, tl, r = b.consts[0], b.state[0], b.inp[0], b.telemetry[0], b.readings[0]
    t = inp["t"]
    inp["k"] = index_of(t, c["grid_dt"], b.lower.size)
    inp["k_ref"] = index_of(t, c["grid_dt"], b.uzmp_ref.size)
    inp["offset"], inp["cp_offset"], inp["fluid_share"] = offset, cp_offset, fluid_share
    inp["plan"], inp["shift"] = 1 if plan else 0, shift
    if plan:
        plan_sample(b, inp["t"], inp["shift"])
    cx, cxd, cxdd = com_reference(b)
    b.qpos[c["dof_x"]], b.qpos[c["dof_z"]] = cx, c["com_height"]
    b.qvel[c["dof_x"]], b.qvel[c["dof_z"]] = cxd, 0.0
    b.qacc[c["dof_x"]], b.qacc[c["dof_z"]] = cxdd, 0.0
    ik = np.empty(6)
    k = inp["k"]
    for i in range(2):
        stance = foot_stance(b, i, k)
        if stance and st["was_stance"][i] == 0.0:
            correct_landing(b, i, k)
        elif stance and c["remeasure_gain"] > 0.0 and lighter_stance_foot(b, i) and not lifted_foot(b, i):
            remeasure_landing(b, i, k, c["remeasure_gain"])
        # a stance foot that carries (almost) nothing lets its hip integrator leak: two
        # position-controlled legs closing a loop through the floor would otherwise fight
        st["leak"][i] = c["light_leak"] if (stance and light_foot(b, i)) else 0.0
        st["was_stance"][i] = 1.0 if stance else 0.0
        code = leg_targets(b, i, k, stance, cx, cxd, cxdd, ik)
        if code != OK:
            return code
        # the QP loads the heel and toe whose switches are closed (the foot rolls on its toe or
        # heel as the leg tilts); both when a stance foot shows no switch yet (and see below)
        heel_on, toe_on = r["contacts"][i, 0] != 0, r["contacts"][i, 1] != 0
        if not (heel_on or toe_on):
            heel_on = toe_on = True
        st["active"][2 * i] = 1.0 if (stance and heel_on) else 0.0
        st["active"][2 * i + 1] = 1.0 if (stance and toe_on) else 0.0
    # ``[control] unload_lifted_feet``: a lifted stance foot is loaded with nothing, so that its
    # leg is not driven to push on a floor it does not touch
    for i in range(2):
        if lifted_foot(b, i):
            st["active"][2 * i] = st["active"][2 * i + 1] = 0.0
    q = st["q_ref"]
    tl["Q1_ref"], tl["Q2_ref"], tl["L1_ref"], tl["L2_ref"] = q[0], q[1], q[2], q[3]
    tl["ankle1_ref"], tl["ankle2_ref"] = (q[4], q[5]) if c["free"] != 0 else (0.0, 0.0)
    # the flow the inverse dynamics sees (Eq 15): the sensor's reading (relative to the trunk) plus
    # the trunk's measured velocity, in the world; no acceleration (the sensor gives none)
    w = b.water[0]
    fv, iv = r["fluid_velocity"], r["imu_velocity"]
    w["given"] = 1.0
    w["velocity"][0], w["velocity"][1], w["velocity"][2] = fv[0] + iv[0], fv[1], fv[2] + iv[1]
    for i in range(3):
        w["acceleration"][i] = 0.0
    return OK


@jitable
def sole_extents(b: Any) -> tuple[float, float, bool]:
    """The loaded soles of the reference pose: ankle points, extents from the ankle of the heel
    and toe points loaded, which feet carry; the span of the loaded soles (x)."""
    c, st = b.consts[0], b.state[0]
    lo, hi, any_foot = math.inf, -math.inf, False
    for i in range(2):
        fb = b.feet[i]["body"]
        axp = b.xpos[fb, 0]
        st["ankles"][2 * i], st["ankles"][2 * i + 1] = axp, b.xpos[fb, 2]
        n_on, e_min, e_max = 0, 0.0, 0.0
        for kk in range(2):
            if st["active"][2 * i + kk] != 0.0:
                xs = b.site_xpos[c["sites"][2 * i + kk], 0] - axp
                e_min = xs if n_on == 0 else smaller(e_min, xs)
                e_max = xs if n_on == 0 else larger(e_max, xs)
                n_on += 1
        st["feet_on"][i] = 1.0 if n_on > 0 else 0.0
        st["extent"][2 * i], st["extent"][2 * i + 1] = e_min, e_max
        if n_on > 0:
            lo_i, hi_i = axp + e_min, axp + e_max
            lo, hi = (lo_i, hi_i) if not any_foot else (smaller(lo, lo_i), larger(hi, hi_i))
            any_foot = True
    return lo, hi, any_foot


@jitable
def sole_wrenches(b: Any) -> int:
    """The ground wrench of the motion (Eq 15's trunk rows less the thrust) about the CoM, with the
    centre of pressure at the planned Uzmp held inside the loaded soles, distributed over the soles
    (Eq 16-18, :func:`~aquawalk.control.sole_qp.sole_qp`) into ``qp_x``: :data:`OK`, or
    :data:`ERR_WRENCH` for a value that is not finite."""
    c, st, tl, inp = b.consts[0], b.state[0], b.telemetry[0], b.inp[0]
    lo, hi, any_foot = sole_extents(b)
    u = tl["uzmp_plan"]
    if c["dcm_gain"] != 0.0:  # DCM feedback: the CoP moves ahead of a DCM that runs ahead
        lead = tl["dcm_x_est"] - (tl["com_ref_x"] + tl["com_ref_xd"] / c["dcm_rate"])
        if math.isfinite(lead):
            u += c["dcm_gain"] * lead
    cop = smaller(larger(u, lo), hi) if any_foot else u
    tl["cop_target"] = cop
    # what the ground must supply: the trunk's generalized forces less the thrust's
    ix, iz = c["dof_x"], c["dof_z"]
    thrust = inp["thrust"]
    wfx, wfz = b.qfrc_inverse[ix] - thrust[0], b.qfrc_inverse[iz] - thrust[2]
    com_x, com_z = b.qpos[ix], b.qpos[iz]
    w = st["wrench"]
    w[0], w[1], w[2] = wfx, wfz, -com_z * wfx - (cop - com_x) * wfz
    rel = np.empty((2, 2))
    ext = np.empty((2, 2))
    total = 0.0
    for i in range(2):
        rel[i, 0], rel[i, 1] = st["ankles"][2 * i] - com_x, st["ankles"][2 * i + 1] - com_z
        ext[i, 0], ext[i, 1] = st["extent"][2 * i], st["extent"][2 * i + 1]
        total += rel[i, 0] + rel[i, 1] + ext[i, 0] + ext[i, 1]
    if not (math.isfinite(total) and math.isfinite(w[0] + w[1] + w[2])):
        st["error"][0] = ERR_WRENCH
        return ERR_WRENCH
    inp["qp_exitflag"] = sole_qp(
        b.qp_g, b.qp_h0, b.qp_h, b.qp_f, b.qp_a, b.qp_bu, b.qp_bl, c["force_weight"], c["moment_weight"],
        c["mu"], rel, ext, st["feet_on"], w, b.qp_x,
    )  # fmt: skip
    return OK


@jitable
def joint_efforts(b: Any, x: FloatArray, effort: FloatArray) -> None:
    """``tau = (M qdd + C + g - Q_h) - J_c^T f - J_trunk^T thrust``: the trunk's thrust and each
    loaded sole's wrench (its force at the ankle, its moment) taken off Eq 15's efforts; the sole
    QP's load shares into ``state.foot_load``."""
    st, inp = b.state[0], b.inp[0]
    for a in range(effort.size):
        effort[a] = b.qfrc_inverse[a]
    force, torque = np.zeros(3), np.zeros(3)
    th = inp["thrust"]
    tr = b.trunk[0]
    force[0], force[1], force[2] = -th[0], -th[1], -th[2]
    if force[0] != 0.0 or force[1] != 0.0 or force[2] != 0.0:
        add_wrench(tr, b.xpos[tr["body"]], force, torque, b.cdof, b.subtree_com, effort)
    for i in range(2):
        if st["feet_on"][i] == 0.0:
            st["foot_load"][i] = 0.0
            continue
        wx, wz, mo = x[3 * i], x[3 * i + 1], x[3 * i + 2]
        force[0], force[1], force[2] = -wx, 0.0, -wz
        torque[0], torque[1], torque[2] = 0.0, mo, 0.0  # the ground's pure moment about +y is -m
        fb = b.feet[i]
        add_wrench(fb, b.xpos[fb["body"]], force, torque, b.cdof, b.subtree_com, effort)
        st["foot_load"][i] = wz


@jitable
def actuator_forces(b: Any, effort: FloatArray) -> None:
    """Each actuator's force: its joint's effort over its moment arm (the hip's slider of Fig 10)."""
    c, st = b.consts[0], b.state[0]
    for a in range(c["n_act"]):
        dof = c["actuated"][a]
        arm = 0.0
        start = b.moment_rowadr[a]
        for kk in range(start, start + b.moment_rownnz[a]):
            if b.moment_colind[kk] == dof:
                arm = b.actuator_moment[kk]
                break
        st["force"][a] = effort[dof] / arm if arm != 0.0 else 0.0


@jitable
def measured_joints(b: Any) -> None:
    """The encoders, low-passed while standing still with the feet side by side (holding a pose
    needs no bandwidth; the filter halves the encoder noise the hips turn into torque)."""
    c, st, inp, r = b.consts[0], b.state[0], b.inp[0], b.readings[0]
    a_enc = c["alpha_encoder"] if b.standing[inp["k_ref"]] else 1.0
    init = st["q_meas_init"] != 0.0
    qm = st["q_meas"]
    jp, an = r["joint_position"], r["ankle_angle"]
    for a in range(c["n_act"]):
        v = jp[a] if a < 4 else an[a - 4]
        qm[a] = qm[a] + a_enc * (v - qm[a]) if init else v
    st["q_meas_init"] = 1.0


@kernel
def tick_command(b: Any) -> int:
    """Stages 3-4 (see the module docstring), after ``mj_inverse``: the sole wrenches, the efforts
    and the command; :data:`OK`, or :data:`ERR_WRENCH` (then no command was made)."""
    c, st, tl, r = b.consts[0], b.state[0], b.telemetry[0], b.readings[0]
    if sole_wrenches(b) != OK:
        return ERR_WRENCH
    x = b.qp_x
    ach0, ach1 = 0.0, 0.0
    for a in range(x.size):
        ach0 += b.qp_g[0, a] * x[a]
        ach1 += b.qp_g[1, a] * x[a]
    tl["wrench_error_x"], tl["wrench_error_z"] = ach0 - st["wrench"][0], ach1 - st["wrench"][1]
    effort = np.empty(b.qfrc_inverse.size)
    joint_efforts(b, x, effort)
    actuator_forces(b, effort)
    f = st["force"]
    tl["force_id_Q1"], tl["force_id_Q2"], tl["force_id_L1"], tl["force_id_L2"] = f[0], f[1], f[2], f[3]
    tl["pitch_residual"] = effort[c["dof_pitch"]] if c["dof_pitch"] >= 0 else 0.0
    # 6. PI + dynamic compensation (Fig 6); cylinder speeds: hip r cos(Q) Qd, leg Ld, ankle its rate
    qr, qdr, vc = st["q_ref"], st["qd_ref"], st["v_cyl"]
    for i in range(2):
        vc[i] = c["hip_arm"] * math.cos(qr[i]) * qdr[i]
        vc[2 + i] = qdr[2 + i]
    free = c["free"] != 0
    if free:
        vc[4], vc[5] = qdr[4], qdr[5]
    measured_joints(b)
    if free and c["pitch_servo"] != 0:
        # a stance hip servos the trunk upright whatever its leg does (its reference: the leg's
        # measured angle in the world plus the pitch reference 0); the ankles place the legs
        for i in range(2):
            if (tl["foot_1_stance"] if i == 0 else tl["foot_2_stance"]) > 0.5:
                qr[i] = st["q_meas"][i] - r["pitch"]
    n = c["n_act"]
    v_ref = np.empty(n)
    for a in range(n):
        v_ref[a] = vc[a] / c["max_speed"][a]
    u = np.empty(n)
    pi_law(
        n, c["kp"], c["ki"], c["kc"], c["kv"], st["integral"], st["leak"], qr, st["q_meas"], v_ref, f,
        c["period"], c["u_limit"], u,
    )  # fmt: skip
    if free:
        pitch_loop(b, u)
    cmd = b.command[0]
    for a in range(4):
        cmd["valve_command"][a] = u[a]
    for a in range(2):
        cmd["ankle_command"][a] = u[4 + a] if free else 0.0
    return OK


@jitable
def pitch_loop(b: Any, u: FloatArray) -> None:
    """The free mount's pitch loop through the stance hips (a hip's torque on its leg reacts on
    the trunk: a positive Q torque pitches it forward), and each ankle's bound: its torque puts the
    sole's centre of pressure at ``-t_A / F`` (F: the load cells' normal force), kept inside the
    sole less a margin, so that the ankle alone cannot roll the foot. With ``hold_untouched``
    (``[control] hold_untouched_soles``) a stance foot whose heel and toe cells both read no
    more than the contact switches' threshold is not bounded: nothing it could roll on touches,
    and its ankle holds its reference as a swinging foot's does."""
    c, tl, r = b.consts[0], b.telemetry[0], b.readings[0]
    corr = -(c["kd_pitch"] * r["pitch_rate"] + c["kp_pitch"] * r["pitch"])
    for i in range(2):
        if (tl["foot_1_stance"] if i == 0 else tl["foot_2_stance"]) > 0.5:
            u[i] = smaller(larger(u[i] + corr, -1.0), 1.0)
            ff = r["foot_force"]
            thr = c["contact_threshold"]
            if c["hold_untouched"] != 0 and ff[i, 0] <= thr and ff[i, 1] <= thr:
                continue  # its switches open: the ankle holds its reference, as a swinging foot's
            load = larger(ff[i, 0] + ff[i, 1], 0.0) * c["sole_margin"]
            lo = -c["toe"] * load / c["max_force"][4 + i]
            hi = c["heel"] * load / c["max_force"][4 + i]
            spin = r["ankle_velocity"][i] / c["max_speed"][4 + i]
            u[4 + i] = smaller(larger(u[4 + i], lo + spin), hi + spin)


__all__ = [
    "ERR_LEG_ANGLE",
    "ERR_LEG_LENGTH",
    "ERR_WRENCH",
    "LIGHT_FOOT_LEAK_PER_S",
    "LIGHT_FOOT_SHARE",
    "OK",
    "REMEASURE_TIME_S",
    "SOLE_MARGIN",
    "advance_plan",
    "advance_segment",
    "fill_window",
    "index_of",
    "reference_window",
    "tick_command",
    "tick_flow",
    "tick_references",
]
