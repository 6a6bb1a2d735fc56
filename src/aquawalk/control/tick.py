"""The controller's per-tick arithmetic as one compiled call (steps 3-6 of :mod:`.controller`).

:func:`control_tick` does, for one controller period, what
:meth:`~aquawalk.control.controller.WalkingController.step` does after the balance strategy
and the thrusters have run: the centre-of-mass reference of the held jerk (Eq 10-11), the
walking state machine of the feet, the legs' inverse kinematics (:mod:`.legs`), the inverse
dynamics of Eq 15 on the controller's own MuJoCo model (``mj_inverse``, the hydrodynamic force
of Eq 4 mapped with ``mj_applyFT``), the sole wrenches of Eq 16-18 (:mod:`.foot_wrench_qp`,
solved by daqp through its C API), and the PI with dynamic compensation of Fig 6 (:mod:`.pi`).
It is a :func:`~aquawalk.compiled.kernel`: numba compiles it once (cached on disk) and it calls
MuJoCo's and daqp's C functions directly (:mod:`aquawalk.native`).

The Python tick (``[control] compiled = false``) is its oracle: the same operations in the same
order, so the two agree to rounding (``tests/test_compiled_tick.py`` holds them to 1e-9 on the
valve commands over walks and pushes on both mounts). Where NumPy's and Python's ``min``,
``max`` and ``clip`` treat ties and NaN differently, the helpers below copy each one's rule.

Layouts (built once by the controller, :class:`~aquawalk.control.controller.WalkingController`):

- ``P`` (float constants): see the ``P_*`` indices; ``I`` (int constants): the ``I_*`` indices
  and, from :data:`I_ACTUATED`, the degree of freedom of each actuator.
- ``S`` (float state): the feet's state machine and the PI's first-sample flag (``S_*``).
- ``err`` (float, 6): on a non-zero return, what went wrong (see :func:`control_tick`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable, kernel
from ..native import (
    DAQP_UPDATE_D,
    DAQP_UPDATE_M,
    DAQP_UPDATE_RINV,
    DAQP_UPDATE_V,
    daqp_setup,
    daqp_solve,
    daqp_update,
    frame_bool,
    frame_bool_2d,
    frame_f64,
    frame_f64_2d,
    frame_i32,
    frame_i64,
    frame_int,
    mj_applyFT,
    mj_inverse,
)
from ..sim.hydrodynamics import boom_fluid_forces, free_fluid_forces

FloatArray = NDArray[np.float64]

#: share of a sole's extent the ankle may use for its centre of pressure (free mount)
SOLE_MARGIN = 0.9
#: a stance foot planned to carry less than this share of the load is "light" (see step 6)
LIGHT_FOOT_SHARE = 0.15
#: leak rate (1/s) of the hip integrator of such a light stance foot
LIGHT_FOOT_LEAK_PER_S = 5.0

# ---- P: float constants
P_PERIOD, P_COM_HEIGHT, P_HIP_Z, P_ANKLE_OFFSET, P_HEEL, P_TOE, P_SWING_HEIGHT = 0, 1, 2, 3, 4, 5, 6
P_HIP_ARM, P_ALPHA_ENCODER, P_KD_PITCH, P_KP_PITCH = 7, 8, 9, 10
P_MIN_LENGTH, P_MAX_LENGTH, P_MAX_ANGLE, P_MU, P_WF, P_WM, P_U_LIMIT = 11, 12, 13, 14, 15, 16, 17
P_LIGHT_SHARE, P_LIGHT_LEAK, P_SOLE_MARGIN, P_MAX_WRENCH = 18, 19, 20, 21
P_PITCH_LINEAR, P_PITCH_QUADRATIC, P_UPPER_COM, P_LOWER_COM = 22, 23, 24, 25
P_PLAN_DT, P_GRID_DT, P_REPLAN, P_GAIN_CONST = 26, 27, 28, 29
P_SIZE = 30
# ---- I: int constants
I_FREE, I_PITCH_SERVO, I_CLIP, I_NBODY, I_PITCH_DOF, I_N_ACT = 0, 1, 2, 3, 4, 5
I_Q1, I_L1, I_Q2, I_L2, I_A1, I_A2 = 6, 7, 8, 9, 10, 11  # qpos indices (the ankles: -1 on the boom)
I_FOOT_BODY, I_SITES, I_FLUID_BODIES = 12, 14, 18  # 2 foot bodies, 4 sites, 6 fluid bodies
I_ACTUATED = 24
# ---- S: float state
S_TOUCHED, S_DESCENT, S_LIFT, S_WAS_STANCE, S_LANDING, S_FOOT_LOAD, S_Q_MEAS_INIT = 0, 2, 4, 6, 8, 10, 12
S_SIZE = 13
#: daqp exit flags below this are failures (the Python tick's rule: no force then)
_DAQP_OK = 1

#: ``control_tick`` return codes
OK, ERR_LEG_LENGTH, ERR_LEG_ANGLE, ERR_WRENCH = 0, 1, 2, 3


@jitable
def py_min(a: float, b: float) -> float:
    """Python's ``min(a, b)``: ``a`` unless ``b < a``."""
    return b if b < a else a


@jitable
def py_max(a: float, b: float) -> float:
    """Python's ``max(a, b)``: ``a`` unless ``b > a``."""
    return b if b > a else a


@jitable
def np_minimum(a: float, b: float) -> float:
    """``np.minimum``: NaN propagates, ties give ``b``."""
    if math.isnan(a):
        return a
    if math.isnan(b):
        return b
    return a if a < b else b


@jitable
def np_maximum(a: float, b: float) -> float:
    """``np.maximum``: NaN propagates, ties give ``b``."""
    if math.isnan(a):
        return a
    if math.isnan(b):
        return b
    return a if a > b else b


@jitable
def np_clip(x: float, lo: float, hi: float) -> float:
    """``np.clip`` of one float (NumPy 2: NaN propagates, ties keep ``x``)."""
    y = x if math.isnan(x) else (lo if x < lo else x)
    return y if math.isnan(y) else (hi if hi < y else y)


@jitable
def two_prod(a: float, b: float) -> tuple[float, float]:
    """``a b`` as the exact sum ``hi + lo`` (Dekker's product with Veltkamp's split)."""
    p = a * b
    c = 134217729.0  # 2**27 + 1
    t = c * a
    ah = t - (t - a)
    al = a - ah
    t = c * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@jitable
def py_hypot(x: float, y: float) -> float:
    """Python's ``math.hypot(x, y)`` bit for bit (CPython's ``vector_norm``: scaled, squared and
    summed without loss, one differential correction); the C library's ``hypot`` that numba
    would call differs from it in the last bit for about 1 argument pair in 200."""
    ax, ay = abs(x), abs(y)
    if math.isinf(ax) or math.isinf(ay):
        return math.inf
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    mx = ay if ay > ax else ax
    if mx == 0.0:
        return mx
    _m, e = math.frexp(mx)
    if e < -1021:  # subnormal: far below any length the robot has
        return math.sqrt(ax * ax + ay * ay)
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (ax * scale, ay * scale):
        hi, lo = two_prod(v, v)
        sm = csum + hi
        frac2 += (csum - sm) + hi
        csum = sm
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = two_prod(-h, h)
    sm = csum + hi
    frac2 += (csum - sm) + hi
    csum = sm
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale


@jitable
def leg_ik(
    p: FloatArray, dx: float, dz: float, vx: float, vz: float, ax: float, az: float, out: FloatArray
) -> int:
    """:meth:`.legs.LegKinematics.solve` into ``out`` = (Q, L, Qd, Ld, Qdd, Ldd); 0, or the
    :data:`ERR_LEG_LENGTH` / :data:`ERR_LEG_ANGLE` code (``out[0]`` the offending L or Q)."""
    length = py_hypot(dx, dz)
    if not (p[P_MIN_LENGTH] <= length <= p[P_MAX_LENGTH]):
        out[0] = length
        return ERR_LEG_LENGTH
    q = math.atan2(dx, -dz)
    if abs(q) > p[P_MAX_ANGLE]:
        out[0] = q
        return ERR_LEG_ANGLE
    s, c = math.sin(q), math.cos(q)
    qd = (c * vx + s * vz) / length
    ld = s * vx - c * vz
    rx = ax - 2.0 * ld * qd * c + length * qd * qd * s
    rz = az - 2.0 * ld * qd * s - length * qd * qd * c
    out[0], out[1], out[2], out[3] = q, length, qd, ld
    out[4] = (c * rx + s * rz) / length
    out[5] = s * rx - c * rz
    return OK


@jitable
def tick_body(
    t: float, k: int, k_ref: int, offset: float, cp: FloatArray, cp_offset: float, fluid_share: float,
    plan: bool, shift_m: float,
    r_joint: FloatArray, r_contacts: NDArray[np.bool_], r_fluid: FloatArray, r_imu_v: FloatArray,
    r_ankle: FloatArray, r_ankle_v: FloatArray, r_foot_force: FloatArray,
    r_pitch: float, r_pitch_rate: float,
    uzmp_ref: FloatArray, shift: FloatArray, standing: NDArray[np.bool_],
    lower: FloatArray, upper: FloatArray, contact: NDArray[np.bool_],
    fx_g: FloatArray, fz_g: FloatArray, vx_g: FloatArray, vz_g: FloatArray,
    ax_g: FloatArray, az_g: FloatArray,
    # ---- the same objects every period (CompiledTick.static)
    seg_state: FloatArray, seg: FloatArray, state: FloatArray, window: FloatArray, lower_w: FloatArray,
    upper_w: FloatArray, gain_ref: FloatArray, gain_state: FloatArray,
    p: FloatArray, ints: NDArray[np.int64], s: FloatArray, coef: FloatArray, ext: FloatArray,
    ref: FloatArray, q_ref: FloatArray, qd_ref: FloatArray, v_cyl: FloatArray, q_meas: FloatArray,
    gains: FloatArray, integral: FloatArray, leak: FloatArray, u: FloatArray,
    qpos: FloatArray, qvel: FloatArray, qacc: FloatArray, active: NDArray[np.bool_],
    m: int, d: int, d_qpos: FloatArray, d_qvel: FloatArray, d_qacc: FloatArray, d_qfrc_inv: FloatArray,
    d_xfrc: FloatArray, d_xpos: FloatArray, d_xipos: FloatArray, d_site_xpos: FloatArray, d_xmat: FloatArray,
    mom_rowadr: NDArray[np.int32], mom_rownnz: NDArray[np.int32], mom_colind: NDArray[np.int32],
    mom: FloatArray,
    work: FloatArray, qp_h: FloatArray, qp_f: FloatArray, qp_a: FloatArray, qp_bu: FloatArray,
    qp_bl: FloatArray, qp_g: FloatArray, qp_h0: FloatArray, qp_x: FloatArray, qp_state: NDArray[np.int64],
    daqp_work: int, daqp_problem: int, daqp_result: int, result_int: NDArray[np.int32],
    err: FloatArray,
) -> int:  # fmt: skip
    """One controller period after the strategy (see the module docstring); writes ``ref``,
    ``q_ref``, ``qd_ref``, the state and the valve commands ``u``.

    ``t`` (s), ``k``/``k_ref`` the feet's and the reference's grid indices, ``offset`` (m) the
    strategy's Uzmp offset (Eq 14), ``cp``/``cp_offset``/``fluid_share`` the planner's output row
    (the planned Uzmp, m), ``seg`` the jerk segment (Eq 10-11: its start s, jerk m/s^3, and the
    next planning time s) and the readings' arrays. With ``plan`` (the paper's strategy with the
    unconstrained MPC, its sample due) the kernel first runs that sample: the reference window
    plus ``shift_m``, the MPC's jerk ``gain_const + gain_ref . window - gain_state . state``, and
    the exact step of ``state`` over the replanning period. ``work`` holds
    scratch rows (see the controller). Returns :data:`OK`, or a code with ``err`` = (code, leg,
    dx, dz, value, 0) for a leg target out of the workspace, or (code, ...) for a non-finite wrench.
    """
    free = ints[I_FREE] != 0
    n_act = ints[I_N_ACT]
    period = p[P_PERIOD]
    if plan:
        # the paper's strategy with the MPC (WalkingController._plan): its sample, Eq 10-11
        fill_window(
            t, p[P_PLAN_DT], shift_m, ints[I_CLIP] != 0, p[P_GRID_DT], uzmp_ref, shift,
            p[P_GRID_DT], lower, upper, window, lower_w, upper_w,
        )  # fmt: skip
        jerk = p[P_GAIN_CONST] + np.dot(gain_ref, window) - np.dot(gain_state, state)
        step = p[P_REPLAN]
        seg_state[0], seg_state[1], seg_state[2] = state[0], state[1], state[2]
        seg[0], seg[1] = t, jerk
        x, xd, xdd = state[0], state[1], state[2]
        state[0] = x + step * xd + 0.5 * step * step * xdd + math.pow(step, 3.0) / 6.0 * jerk
        state[1] = xd + step * xdd + 0.5 * step * step * jerk
        state[2] = xdd + step * jerk
        seg[2] = t + step
    seg_t0, seg_jerk = seg[0], seg[1]
    # 1-2. the CoM reference of the held jerk and the planned Uzmp (planner.output)
    tau = t - seg_t0
    s0, s1, s2, j = seg_state[0], seg_state[1], seg_state[2], seg_jerk
    cx = s0 + s1 * tau + 0.5 * s2 * tau * tau + j * math.pow(tau, 3.0) / 6.0  # Python's tau**3
    cxd = s1 + s2 * tau + 0.5 * j * tau * tau
    cxdd = s2 + j * tau
    ref[0], ref[1], ref[2] = cx, cxd, cxdd
    ref[3] = (cp[0] * cx + cp[1] * cxd + cp[2] * cxdd) + cp_offset
    ref[3] += fluid_share
    ref[4] = uzmp_ref[k_ref] + offset + shift[k_ref]
    ref[5] = offset
    ref[6], ref[7] = lower[k], upper[k]
    if ints[I_CLIP] != 0:
        ref[4] = py_min(py_max(ref[4], ref[6]), ref[7])
    # 3-4. feet with the walking state machine, then inverse kinematics
    hip_x, hip_z = cx, p[P_COM_HEIGHT] + p[P_HIP_Z]
    qpos[0], qpos[1] = cx, p[P_COM_HEIGHT]
    qvel[0], qvel[1] = cxd, 0.0
    qacc[0], qacc[1] = cxdd, 0.0
    ik = work[0, :6]
    th_meas = r_pitch if free else 0.0
    for i in range(2):
        # the walking state machine (WalkingController._foot_state)
        planned = contact[i, k]
        switch = r_contacts[i, 0] or r_contacts[i, 1]
        if planned:
            if not switch and s[S_TOUCHED + i] == 0.0 and fz_g[i, k] <= 0.0:
                s[S_DESCENT + i] = py_min(s[S_DESCENT + i] + 0.02 * period, 0.02)
                stance = False
            else:
                s[S_TOUCHED + i] = 1.0
                stance = True
        else:
            descending = vz_g[i, k] < 0.0
            low = fz_g[i, k] < 0.25 * p[P_SWING_HEIGHT]
            if switch and descending and low:
                s[S_TOUCHED + i] = 1.0
                stance = True
            else:
                s[S_TOUCHED + i] = 0.0
                s[S_DESCENT + i] = 0.0
                stance = False
        if stance and s[S_WAS_STANCE + i] == 0.0:
            # WalkingController._correct_landing: where the foot landed relative to the other
            jj = 1 - i
            measured = r_joint[2 + i] * math.sin(r_joint[i] - th_meas) - r_joint[2 + jj] * math.sin(
                r_joint[jj] - th_meas
            )
            planned_x = fx_g[i, k] - (fx_g[jj, k] + s[S_LANDING + jj])
            s[S_LANDING + i] = measured - planned_x
        # WalkingController._light: a stance foot planned to carry little lets its hip leak
        total = s[S_FOOT_LOAD] + s[S_FOOT_LOAD + 1]
        light = (
            s[S_WAS_STANCE + 1 - i] != 0.0 and total > 0.0 and s[S_FOOT_LOAD + i] < p[P_LIGHT_SHARE] * total
        )
        leak[i] = p[P_LIGHT_LEAK] if (stance and light) else 0.0
        s[S_WAS_STANCE + i] = 1.0 if stance else 0.0
        fx = fx_g[i, k] - p[P_ANKLE_OFFSET] + s[S_LANDING + i]
        fz = fz_g[i, k] - s[S_DESCENT + i]
        vx, vz = vx_g[i, k], vz_g[i, k]
        ax, az = ax_g[i, k], az_g[i, k]
        if stance:
            fz = py_min(fz, 0.0)
            vx = vz = ax = az = 0.0
        if free:
            dx, dz = fx - hip_x, fz - hip_z
            code = leg_ik(p, dx, dz, vx - cxd, vz, ax - cxdd, az, ik)
            if code != OK:
                err[0], err[1], err[2], err[3], err[4] = code, i, dx, dz, ik[0]
                return code
            ia = ints[I_A1 + i]
            qpos[ia], qvel[ia], qacc[ia] = -ik[0], -ik[2], -ik[4]
            q_ref[4 + i], qd_ref[4 + i] = -ik[0], -ik[2]
            ref[27 + i] = -ik[0]
        else:
            lift = s[S_LIFT + i]
            for _ in range(2):
                dx, dz = fx - hip_x, fz + lift - hip_z
                code = leg_ik(p, dx, dz, vx - cxd, vz, ax - cxdd, az, ik)
                if code != OK:
                    err[0], err[1], err[2], err[3], err[4] = code, i, dx, dz, ik[0]
                    return code
                sq = math.sin(ik[0])
                lift = py_max(py_max(p[P_HEEL] * sq, -p[P_TOE] * sq), 0.0)
            s[S_LIFT + i] = lift
            fz += lift
        iq, il = ints[I_Q1 + 2 * i], ints[I_L1 + 2 * i]
        qpos[iq], qpos[il] = ik[0], ik[1]
        qvel[iq], qvel[il] = ik[2], ik[3]
        qacc[iq], qacc[il] = ik[4], ik[5]
        q_ref[i], q_ref[2 + i] = ik[0], ik[1]
        qd_ref[i], qd_ref[2 + i] = ik[2], ik[3]
        ref[12 + 2 * i], ref[13 + 2 * i] = fx + p[P_ANKLE_OFFSET], fz
        ref[20 + i] = 1.0 if stance else 0.0
        heel_on, toe_on = r_contacts[i, 0], r_contacts[i, 1]
        if not (heel_on or toe_on):
            heel_on = toe_on = True
        active[2 * i] = stance and heel_on
        active[2 * i + 1] = stance and toe_on
    for a in range(4):
        ref[8 + a] = q_ref[a]
    # 5. inverse dynamics (Eq 15) with the fluid velocity in the world
    vfx = r_fluid[0] + r_imu_v[0]
    vfz = r_fluid[2] + r_imu_v[1]
    nv = d_qpos.size
    for a in range(nv):
        d_qpos[a], d_qvel[a], d_qacc[a] = qpos[a], qvel[a], qacc[a]
    mj_inverse(m, d)
    d_xfrc[:, :] = 0.0
    if free:
        free_fluid_forces(
            m, d, coef, p[P_PITCH_LINEAR], p[P_PITCH_QUADRATIC], ints[I_FLUID_BODIES : I_FLUID_BODIES + 6],
            vfx, vfz, 0.0, 0.0, ext, d_xfrc, d_xmat, work[1, :6], work[1, 6:9],
        )  # fmt: skip
    else:
        boom_fluid_forces(
            coef, p[P_UPPER_COM], p[P_LOWER_COM], d_qpos, d_qvel, vfx, vfz, 0.0, 0.0, ext, d_xfrc,
            work[1, 6:9],
        )  # fmt: skip
    qh = work[2, :nv]
    qh[:] = 0.0
    for b in range(1, ints[I_NBODY]):
        if d_xfrc[b, 0] != 0.0 or d_xfrc[b, 2] != 0.0 or d_xfrc[b, 4] != 0.0:
            row = d_xfrc[b]
            mj_applyFT(
                m, d, row[0:3].ctypes.data, row[3:6].ctypes.data, d_xipos[b].ctypes.data, b, qh.ctypes.data
            )
    tau_g = work[3, :nv]
    for a in range(nv):
        tau_g[a] = d_qfrc_inv[a] - qh[a]
    com_x, com_z = qpos[0], qpos[1]
    # the loaded soles (InverseDynamics.sole_extent)
    ankles = work[4, :4]  # (x1, z1, x2, z2)
    extent = work[5, :4]  # (r1, t1, r2, t2)
    feet0 = feet1 = False
    lo_cop, hi_cop = math.inf, -math.inf
    any_foot = False
    for i in range(2):
        fb = ints[I_FOOT_BODY + i]
        axp = d_xpos[fb, 0]
        ankles[2 * i], ankles[2 * i + 1] = axp, d_xpos[fb, 2]
        n_on = 0
        e_min = e_max = 0.0
        for kk in range(2):
            if active[2 * i + kk]:
                xs = d_site_xpos[ints[I_SITES + 2 * i + kk], 0] - axp
                if n_on == 0:
                    e_min = e_max = xs
                else:
                    e_min = py_min(e_min, xs)
                    e_max = py_max(e_max, xs)
                n_on += 1
        on = n_on > 0
        if i == 0:
            feet0 = on
        else:
            feet1 = on
        extent[2 * i], extent[2 * i + 1] = (e_min, e_max) if on else (0.0, 0.0)
        if on:
            lo_i, hi_i = axp + extent[2 * i], axp + extent[2 * i + 1]
            if not any_foot:
                lo_cop, hi_cop = lo_i, hi_i
            else:
                lo_cop, hi_cop = py_min(lo_cop, lo_i), py_max(hi_cop, hi_i)
            any_foot = True
    cop = py_min(py_max(ref[3], lo_cop), hi_cop) if any_foot else ref[3]
    wfx, wfz = tau_g[0], tau_g[1]
    w0, w1, w2 = wfx, wfz, -com_z * wfx - (cop - com_x) * wfz
    rel = work[6, :4]
    rel[0], rel[1], rel[2], rel[3] = (
        ankles[0] - com_x,
        ankles[1] - com_z,
        ankles[2] - com_x,
        ankles[3] - com_z,
    )
    if not (math.isfinite(rel[0] + rel[1] + rel[2] + rel[3] + extent[0] + extent[1] + extent[2] + extent[3])):
        err[0] = ERR_WRENCH
        return ERR_WRENCH
    if not math.isfinite(w0 + w1 + w2):
        err[0] = ERR_WRENCH
        return ERR_WRENCH
    # FootWrenchQP.solve: the moment row of G, H = G^T W G + eps I, f = -G^T W w (Eq 16)
    wf, wm = p[P_WF], p[P_WM]
    g2 = qp_g[2]
    for i in range(2):
        g2[3 * i] = rel[2 * i + 1]
        g2[3 * i + 1] = -rel[2 * i]
    nx = 6
    for a in range(nx):
        for b in range(nx):
            qp_h[a, b] = g2[a] * (wm * g2[b]) + qp_h0[a, b]
    wm2 = -wm * w2
    for a in range(nx):
        qp_f[a] = g2[a] * wm2
    for i in range(2):
        qp_f[3 * i] -= wf * w0
        qp_f[3 * i + 1] -= wf * w1
    changed = False
    for i in range(2):
        r_e, t_e = extent[2 * i], extent[2 * i + 1]
        if qp_a[4 * i + 2, 3 * i + 1] != -t_e or qp_a[4 * i + 3, 3 * i + 1] != r_e:
            qp_a[4 * i + 2, 3 * i + 1] = -t_e
            qp_a[4 * i + 3, 3 * i + 1] = r_e
            changed = True
    big_w = p[P_MAX_WRENCH]
    for i in range(2):
        on = feet0 if i == 0 else feet1
        big = big_w if on else 0.0
        qp_bu[3 * i], qp_bu[3 * i + 1], qp_bu[3 * i + 2] = big, big, big
        qp_bl[3 * i], qp_bl[3 * i + 1], qp_bl[3 * i + 2] = -big, 0.0, -big
    if qp_state[0] == 0:
        daqp_setup(daqp_problem, daqp_work)
        qp_state[0] = 1
    else:
        mask = DAQP_UPDATE_RINV | DAQP_UPDATE_V | DAQP_UPDATE_D
        if changed:
            mask |= DAQP_UPDATE_M
        daqp_update(mask, daqp_work, daqp_problem)
    daqp_solve(daqp_result, daqp_work)
    x = work[7, :6]
    if result_int[8] < _DAQP_OK:
        x[:] = 0.0
    else:
        x[:] = qp_x
    # PlanarWrenchQP._clean, then the moment inside the sole
    mu = p[P_MU]
    for i in range(2):
        on = feet0 if i == 0 else feet1
        if not on:
            x[3 * i], x[3 * i + 1], x[3 * i + 2] = 0.0, 0.0, 0.0
        x[3 * i + 1] = np_maximum(x[3 * i + 1], 0.0)
        x[3 * i] = np_clip(x[3 * i], -mu * x[3 * i + 1], mu * x[3 * i + 1])
        x[3 * i + 2] = np_clip(x[3 * i + 2], extent[2 * i] * x[3 * i + 1], extent[2 * i + 1] * x[3 * i + 1])
    ach0 = ach1 = 0.0
    for a in range(nx):
        ach0 += qp_g[0, a] * x[a]
        ach1 += qp_g[1, a] * x[a]
    # tau - J_c^T f: apply minus the ground's wrench on each foot
    effort = work[8, :nv]
    effort[:] = tau_g
    f3, t3 = work[9, 0:3], work[9, 3:6]
    forces = work[10, :8]  # heel1 (x, z), toe1, heel2, toe2
    forces[:] = 0.0
    for i in range(2):
        on = feet0 if i == 0 else feet1
        if not on:
            continue
        wx, wz, mo = x[3 * i], x[3 * i + 1], x[3 * i + 2]
        f3[0], f3[1], f3[2] = -wx, 0.0, -wz
        t3[0], t3[1], t3[2] = 0.0, mo, 0.0
        fb = ints[I_FOOT_BODY + i]
        mj_applyFT(m, d, f3.ctypes.data, t3.ctypes.data, d_xpos[fb].ctypes.data, fb, effort.ctypes.data)
        r_e, t_e = extent[2 * i], extent[2 * i + 1]
        share_toe = (mo / wz - r_e) / (t_e - r_e) if wz > 0 and t_e > r_e else 0.5
        forces[4 * i], forces[4 * i + 1] = wx * (1 - share_toe), wz * (1 - share_toe)
        forces[4 * i + 2], forces[4 * i + 3] = wx * share_toe, wz * share_toe
    force = work[11, :n_act]
    for a in range(n_act):
        dof = ints[I_ACTUATED + a]
        arm = 0.0
        start = mom_rowadr[a]
        for kk in range(start, start + mom_rownnz[a]):
            if mom_colind[kk] == dof:
                arm = mom[kk]
                break
        force[a] = effort[dof] / arm if arm != 0.0 else 0.0
    pitch_dof = ints[I_PITCH_DOF]
    residual = effort[pitch_dof] if pitch_dof >= 0 else 0.0
    for a in range(4):
        ref[16 + a] = force[a]
    s[S_FOOT_LOAD] = forces[1] + forces[3]
    s[S_FOOT_LOAD + 1] = forces[5] + forces[7]
    ref[22], ref[23] = ach0 - w0, ach1 - w1
    ref[25], ref[26] = cop, residual
    # 6. PI + dynamic compensation (Fig 6); cylinder speeds: hip r cos(Q) Qd, leg Ld
    for i in range(2):
        v_cyl[i] = p[P_HIP_ARM] * math.cos(q_ref[i]) * qd_ref[i]
        v_cyl[2 + i] = qd_ref[2 + i]
    a_enc = p[P_ALPHA_ENCODER] if standing[k_ref] else 1.0
    init = s[S_Q_MEAS_INIT] != 0.0
    for a in range(4):
        q_meas[a] = q_meas[a] + a_enc * (r_joint[a] - q_meas[a]) if init else r_joint[a]
    if free:
        v_cyl[4], v_cyl[5] = qd_ref[4], qd_ref[5]
        for a in range(2):
            q_meas[4 + a] = q_meas[4 + a] + a_enc * (r_ankle[a] - q_meas[4 + a]) if init else r_ankle[a]
    s[S_Q_MEAS_INIT] = 1.0
    if free and ints[I_PITCH_SERVO] != 0:
        for i in range(2):
            if ref[20 + i] > 0.5:
                q_ref[i] = q_meas[i] - r_pitch
    lim = p[P_U_LIMIT]
    dt = period
    for a in range(n_act):
        e = q_ref[a] - q_meas[a]
        ua = (
            gains[0, a] * e
            + gains[1, a] * integral[a]
            + gains[3, a] * (v_cyl[a] / gains[5, a])
            + gains[2, a] * force[a]
        )
        sat = (ua > lim and e > 0) or (ua < -lim and e < 0)
        integral[a] = integral[a] + ((0.0 if sat else e * dt) - leak[a] * integral[a] * dt)
        u[a] = np_clip(ua, -lim, lim)
    if free:
        corr = -(p[P_KD_PITCH] * r_pitch_rate + p[P_KP_PITCH] * r_pitch)
        for i in range(2):
            if ref[20 + i] > 0.5:
                u[i] = py_min(py_max(u[i] + corr, -1.0), 1.0)
                load = py_max(r_foot_force[i, 0] + r_foot_force[i, 1], 0.0) * p[P_SOLE_MARGIN]
                lo = -p[P_TOE] * load / gains[4, 4 + i]
                hi = p[P_HEEL] * load / gains[4, 4 + i]
                spin = r_ankle_v[i] / gains[5, 4 + i]
                u[4 + i] = py_min(py_max(u[4 + i], lo + spin), hi + spin)
    return OK


#: the arguments of :func:`tick_body` that :func:`control_tick` takes in its frame
#: (:func:`aquawalk.native.frame_of`), slot by slot: the arrays that are the same objects from one
#: period to the next (the gait grids until a reaction step rebuilds them) and the C pointers
TICK_FRAME: tuple[str, ...] = (
    "cp",
    "uzmp_ref",
    "shift",
    "standing",
    "lower",
    "upper",
    "contact",
    "fx_g",
    "fz_g",
    "vx_g",
    "vz_g",
    "ax_g",
    "az_g",
    "seg_state",
    "seg",
    "state",
    "window",
    "lower_w",
    "upper_w",
    "gain_ref",
    "gain_state",
    "p",
    "ints",
    "s",
    "coef",
    "ext",
    "ref",
    "q_ref",
    "qd_ref",
    "v_cyl",
    "q_meas",
    "gains",
    "integral",
    "leak",
    "u",
    "qpos",
    "qvel",
    "qacc",
    "active",
    "m",
    "d",
    "d_qpos",
    "d_qvel",
    "d_qacc",
    "d_qfrc_inv",
    "d_xfrc",
    "d_xpos",
    "d_xipos",
    "d_site_xpos",
    "d_xmat",
    "mom_rowadr",
    "mom_rownnz",
    "mom_colind",
    "mom",
    "work",
    "qp_h",
    "qp_f",
    "qp_a",
    "qp_bu",
    "qp_bl",
    "qp_g",
    "qp_h0",
    "qp_x",
    "qp_state",
    "daqp_work",
    "daqp_problem",
    "daqp_result",
    "result_int",
    "err",
)


@kernel
def control_tick(
    t: float, k: int, k_ref: int, offset: float, cp_offset: float, fluid_share: float, plan: bool,
    shift_m: float,
    r_joint: FloatArray, r_contacts: NDArray[np.bool_], r_fluid: FloatArray, r_imu_v: FloatArray,
    r_ankle: FloatArray, r_ankle_v: FloatArray, r_foot_force: FloatArray,
    r_pitch: float, r_pitch_rate: float, f: NDArray[np.int64],
) -> int:  # fmt: skip
    """:func:`tick_body` for the period's values and readings, the rest of its arguments read from
    the frame ``f`` (:data:`TICK_FRAME`, built by ``CompiledTick``): one argument instead of 69
    (each argument's crossing from Python into the machine code costs about 0.1 µs)."""
    return tick_body(
        t, k, k_ref, offset, frame_f64(f, 0), cp_offset, fluid_share, plan, shift_m,
        r_joint, r_contacts, r_fluid, r_imu_v, r_ankle, r_ankle_v, r_foot_force, r_pitch,
        r_pitch_rate, frame_f64(f, 1), frame_f64(f, 2), frame_bool(f, 3), frame_f64(f, 4),
        frame_f64(f, 5), frame_bool_2d(f, 6), frame_f64_2d(f, 7), frame_f64_2d(f, 8), frame_f64_2d(f, 9),
        frame_f64_2d(f, 10), frame_f64_2d(f, 11), frame_f64_2d(f, 12), frame_f64(f, 13),
        frame_f64(f, 14), frame_f64(f, 15), frame_f64(f, 16), frame_f64(f, 17), frame_f64(f, 18),
        frame_f64(f, 19), frame_f64(f, 20), frame_f64(f, 21), frame_i64(f, 22), frame_f64(f, 23),
        frame_f64(f, 24), frame_f64(f, 25), frame_f64(f, 26), frame_f64(f, 27), frame_f64(f, 28),
        frame_f64(f, 29), frame_f64(f, 30), frame_f64_2d(f, 31), frame_f64(f, 32), frame_f64(f, 33),
        frame_f64(f, 34), frame_f64(f, 35), frame_f64(f, 36), frame_f64(f, 37), frame_bool(f, 38),
        frame_int(f, 39), frame_int(f, 40), frame_f64(f, 41), frame_f64(f, 42), frame_f64(f, 43),
        frame_f64(f, 44), frame_f64_2d(f, 45), frame_f64_2d(f, 46), frame_f64_2d(f, 47),
        frame_f64_2d(f, 48), frame_f64_2d(f, 49), frame_i32(f, 50), frame_i32(f, 51), frame_i32(f, 52),
        frame_f64(f, 53), frame_f64_2d(f, 54), frame_f64_2d(f, 55), frame_f64(f, 56), frame_f64_2d(f, 57),
        frame_f64(f, 58), frame_f64(f, 59), frame_f64_2d(f, 60), frame_f64_2d(f, 61), frame_f64(f, 62),
        frame_i64(f, 63), frame_int(f, 64), frame_int(f, 65), frame_int(f, 66), frame_i32(f, 67),
        frame_f64(f, 68),
    )  # fmt: skip


@jitable
def _grid_index(t: float, step_s: float, dt: float, i: int, n: int) -> int:
    """:meth:`.reference.GaitGrid.window_indices`' ``i``-th index: ``rint(i step/dt + t/dt)``,
    at most ``n - 1``."""
    v = np.rint(float(i) * (step_s / dt) + t / dt)
    v = v if v < n - 1 else float(n - 1)  # np.minimum (no NaN here)
    return int(v)


@jitable
def fill_window(
    t: float, step_s: float, offset: float, clip: bool,
    ref_dt: float, uzmp_ref: FloatArray, shift: FloatArray,
    feet_dt: float, support_lower: FloatArray, support_upper: FloatArray,
    window: FloatArray, lower: FloatArray, upper: FloatArray,
) -> None:  # fmt: skip
    """:meth:`~aquawalk.control.controller.WalkingController._reference_window` compiled: the
    planner's Uzmp reference window (m) at ``t + i step_s`` plus ``offset`` and the standing
    shift, the support bounds of the feet's grid, the window clipped into them."""
    n_ref, n_feet = uzmp_ref.size, support_lower.size
    for i in range(window.size):
        kr = _grid_index(t, step_s, ref_dt, i, n_ref)
        window[i] = uzmp_ref[kr] + offset
        window[i] += shift[kr]
        kf = _grid_index(t, step_s, feet_dt, i, n_feet)
        lower[i], upper[i] = support_lower[kf], support_upper[kf]
        if clip:
            window[i] = np_clip(window[i], lower[i], upper[i])


@kernel
def reference_window(
    t: float, step_s: float, offset: float, clip: bool,
    ref_dt: float, uzmp_ref: FloatArray, shift: FloatArray,
    feet_dt: float, support_lower: FloatArray, support_upper: FloatArray,
    window: FloatArray, lower: FloatArray, upper: FloatArray,
) -> None:  # fmt: skip
    """:func:`fill_window` as a kernel of its own (the strategies other than the paper's)."""
    fill_window(
        t, step_s, offset, clip, ref_dt, uzmp_ref, shift, feet_dt, support_lower, support_upper,
        window, lower, upper,
    )  # fmt: skip
