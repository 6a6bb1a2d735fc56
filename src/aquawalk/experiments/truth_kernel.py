"""The run loop's work on the plant each tick as one compiled call: the raw capture of
:class:`~aquawalk.experiments.truth.TruthRecorder` and the outcome checks of
:mod:`aquawalk.experiments.runner`.

:func:`capture_tick` (:func:`capture_body`) copies the tick's raw MuJoCo buffers into its row of
the recorder's block (on the boom mount after ``mj_rnePostConstraint``, for the boom's moment),
with the readings' load cells and fluid sensor and the controller's references; computes the
ankles' positions, the contact centre of pressure (``Simulator.contact_cop_x``, through
``mj_contactForce``) and, on the free mount, the pitch, the lean over the soles and the soles'
tilts; checks that the captured values are finite; then runs :func:`outcome_checks`. The run
loop formats the failure's message from the numbers the kernel leaves in ``out``.
:func:`check_tick` runs the checks alone, for a tick whose capture was not finite (the run loop
first names the columns through the per-row path). Both are :func:`~aquawalk.compiled.kernel`
functions: with ``[control] compiled = false`` (or ``NUMBA_DISABLE_JIT=1``) the same source runs
as plain Python. ``tests/test_runner_oracle.py`` holds the whole loop to the per-row loop it
replaced, bit for bit.

The checks (see :mod:`aquawalk.experiments.runner` for what each failure means), in order, each
only while the tick has not failed yet unless said: ``"sank"``; the feet's slip from their
anchors (anchors and the largest slip updated every tick); ``"no_contact"``; on the free mount
``"tipped"`` and ``"foot_rolled"``; the actuators' time at their force limit (updated every tick).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable, kernel
from ..control.tick import np_maximum, np_minimum, py_max
from ..native import f64_at, frame_f64, frame_f64_2d, frame_i64, i32_at, mj_contactForce, mj_rnePostConstraint

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

# ---- calls (int64, in): the tick's row in the block, the contacts now, the tick failed already
CALL_ROW, CALL_NCON, CALL_FELL = 0, 1, 2
CALL_SIZE = 3

# ---- lay (int64): offsets in a raw row, addresses in MuJoCo's buffers, flags
L_WIDTH, L_CHECKED, L_FREE, L_N_REFERENCE = 0, 1, 2, 3
L_O_QPOS, L_O_QVEL, L_O_SD, L_O_SITES, L_O_XMAT = 4, 5, 6, 7, 8
L_O_CFRC, L_O_SUBCOM, L_O_XIPOS = 9, 10, 11
L_O_SCALARS, L_O_FLUID, L_O_REF, L_O_AF, L_O_AV, L_O_FF, L_O_CC = 12, 13, 14, 15, 16, 17, 18
#: the trunk's pitch in qpos (-1: none), the legs' Q and L in qpos
L_PITCH, L_Q1, L_L1, L_Q2, L_L2 = 19, 20, 21, 22, 23
#: sensordata: the heel and toe touch sensors of foot 1, then foot 2; the actuators' forces
L_TOUCH, L_FORCE = 24, 28
#: sites: heel and toe of foot 1, then foot 2; the feet's bodies; the floor's geom
L_SITES, L_FEET, L_FLOOR = 32, 36, 38
#: the references' stance flags of foot 1 and foot 2; the address of the 6-double contact force
L_STANCE, L_F6 = 39, 41
#: MuJoCo's model and data (addresses)
L_MODEL, L_DATA = 42, 43
#: the contacts: the address of ``d->contact`` (0 until known), ``sizeof(mjContact)``, and the
#: byte offsets of ``geom`` (2 ints) and ``pos`` (3 doubles) in it
L_CONTACT, L_CONTACT_SIZE, L_CONTACT_GEOM, L_CONTACT_POS = 44, 45, 46, 47
#: each geom's body (``m.geom_bodyid``), ``ngeom`` of them: the last entries
L_GEOM_BODY = 48

# ---- p (float64): the outcome limits
P_Z_MIN, P_THRESHOLD, P_SLIP, P_SLIP_FOOT_DOWN, P_NO_CONTACT = 0, 1, 2, 3, 4
P_SATURATION, P_PITCH_LIMIT, P_ROLL, P_ROLL_S, P_HIP_Z = 5, 6, 7, 8, 9
#: the four actuators' force limits, N
P_FORCE_LIMIT = 10
P_SIZE = 14

# ---- vals (float64, out): the checks' inputs: the time (s), the trunk's z (m), the ankles' x and
# z (foot 1, then 2; m), the feet's loads (N), the actuators' forces (Q1 Q2 L1 L2; N), on the free
# mount the pitch and the lean (rad) and the soles' tilts (rad), else 0
V_T, V_Z, V_FOOT_X, V_FOOT_Z, V_LOAD, V_FORCE = 0, 1, 2, 3, 6, 8
V_PITCH, V_LEAN, V_TILT = 12, 13, 14
V_SIZE = 16

# ---- state (float64): what the checks keep from tick to tick
S_ANCHOR, S_MAX_SLIP, S_UNLOADED_SINCE, S_SATURATED_SINCE, S_ROLLED_SINCE = 0, 2, 3, 4, 8
S_SIZE = 10

# ---- codes: what the tick found (out: the message's numbers)
OK, NOT_FINITE = 0, -1
#: out: z
SANK = 1
#: out: the foot (0, 1), its slip (m)
SLIP = 2
NO_CONTACT = 3
#: out: the pitch (rad)
TIPPED_PITCH = 4
#: out: the lean (rad)
TIPPED_LEAN = 5
#: out: the sole (0, 1), its tilt (rad)
FOOT_ROLLED = 6
#: out: the actuator (0-3) at its limit the longest
FORCE = 7


@jitable
def outcome_checks(
    fell: bool, vals: FloatArray, stance1: bool, stance2: bool, free: bool, p: FloatArray,
    state: FloatArray, out: FloatArray,
) -> int:  # fmt: skip
    """The tick's outcome (a code above, ``OK`` when nothing failed) from the check values
    ``vals`` and the planned stance of each foot; ``fell``: the tick failed before the checks (a
    workspace error, a diverged value): then only the state is updated."""
    code = OK
    t = vals[V_T]
    z = vals[V_Z]
    if not fell and z < p[P_Z_MIN]:
        fell, code = True, SANK
        out[0] = z
    # the slip: a stance foot keeps its anchor while it is briefly unloaded (a foot dragged over
    # the floor with the load passing from one foot to the other is still sliding; down: its sole
    # within SLIP_FOOT_DOWN_M of the floor); a foot lifted is re-anchored
    found = -1
    found_slip = 0.0
    thr = p[P_THRESHOLD]
    for i in range(2):
        down = vals[V_FOOT_Z + 2 * i] < p[P_SLIP_FOOT_DOWN]
        stance = stance1 if i == 0 else stance2
        anchor = state[S_ANCHOR + i]
        x = vals[V_FOOT_X + 2 * i]
        if vals[V_LOAD + i] > thr or (stance and down and not math.isnan(anchor)):
            if math.isnan(anchor):
                anchor = x
                state[S_ANCHOR + i] = x
            slip = abs(x - anchor)
            state[S_MAX_SLIP] = py_max(state[S_MAX_SLIP], slip)
            if slip > p[P_SLIP] and found < 0:
                found, found_slip = i, slip
        else:
            state[S_ANCHOR + i] = math.nan
    if found >= 0 and not fell:
        fell, code = True, SLIP
        out[0], out[1] = found, found_slip
    if not fell:
        if vals[V_LOAD] > thr or vals[V_LOAD + 1] > thr:
            state[S_UNLOADED_SINCE] = math.nan
        elif math.isnan(state[S_UNLOADED_SINCE]):
            state[S_UNLOADED_SINCE] = t
        if t - state[S_UNLOADED_SINCE] >= p[P_NO_CONTACT]:
            fell, code = True, NO_CONTACT
    if free and not fell:
        code = _balance(t, vals, p, state, out)
        fell = code != OK
    hit = False
    for k in range(4):
        since = state[S_SATURATED_SINCE + k]
        if abs(vals[V_FORCE + k]) >= p[P_FORCE_LIMIT + k]:
            if math.isnan(since):
                since = t
                state[S_SATURATED_SINCE + k] = t
            hit = hit or t - since >= p[P_SATURATION]
        else:
            state[S_SATURATED_SINCE + k] = math.nan
    if not fell and hit:
        first = -1
        for k in range(4):  # the earliest, the lowest index on ties
            s = state[S_SATURATED_SINCE + k]
            if not math.isnan(s) and (first < 0 or s < state[S_SATURATED_SINCE + first]):
                first = k
        code = FORCE
        out[0] = first
    return code


@jitable
def _balance(t: float, vals: FloatArray, p: FloatArray, state: FloatArray, out: FloatArray) -> int:
    """The free mount's falls by physics: ``TIPPED_PITCH``, ``TIPPED_LEAN``, ``FOOT_ROLLED``."""
    pitch, lean = vals[V_PITCH], vals[V_LEAN]
    if abs(pitch) > p[P_PITCH_LIMIT]:
        out[0] = pitch
        return TIPPED_PITCH
    if abs(lean) > p[P_PITCH_LIMIT]:
        out[0] = lean
        return TIPPED_LEAN
    for k in range(2):
        tilt = vals[V_TILT + k]
        if vals[V_LOAD + k] > p[P_THRESHOLD] and abs(tilt) > p[P_ROLL]:
            if math.isnan(state[S_ROLLED_SINCE + k]):
                state[S_ROLLED_SINCE + k] = t
            if t - state[S_ROLLED_SINCE + k] >= p[P_ROLL_S]:
                out[0], out[1] = k, tilt
                return FOOT_ROLLED
        else:
            state[S_ROLLED_SINCE + k] = math.nan
    return OK


@jitable
def _put(row: FloatArray, at: int, src: FloatArray) -> None:
    for k in range(src.size):
        row[at + k] = src[k]


@jitable
def _contact_cop_x(lay: IntArray, ncon: int, f6: FloatArray) -> float:
    """``Simulator.contact_cop_x()[0]``: the normal forces' centre on the floor, x (m, world), from
    the first ``ncon`` entries of MuJoCo's contact array (read in place: ``lay[L_CONTACT]``)."""
    if ncon == 0:
        return math.nan
    size = lay[L_CONTACT_SIZE]
    as_f64 = f64_at(lay[L_CONTACT], ncon * size // 8)
    as_i32 = i32_at(lay[L_CONTACT], ncon * size // 4)
    floor = lay[L_FLOOR]
    num = den = 0.0
    for i in range(ncon):
        g = (i * size + lay[L_CONTACT_GEOM]) // 4
        g1, g2 = as_i32[g], as_i32[g + 1]
        if g1 == floor:
            other = g2
        elif g2 == floor:
            other = g1
        else:
            continue
        body = lay[L_GEOM_BODY + other]
        if body != lay[L_FEET] and body != lay[L_FEET + 1]:
            continue
        mj_contactForce(lay[L_MODEL], lay[L_DATA], i, lay[L_F6])
        fn = f6[0]
        num += fn * as_f64[(i * size + lay[L_CONTACT_POS]) // 8]
        den += fn
    return num / den if den > 0 else math.nan


@kernel
def capture_tick(t: float, foot_force: FloatArray, fluid: FloatArray, ref: FloatArray, f: IntArray) -> int:
    """:func:`capture_body` for the tick at ``t`` (s), the readings' load cells and fluid
    sensor and the controller's references, the rest read from the frame ``f``
    (:data:`CAPTURE_FRAME`, built by the run loop)."""
    return capture_body(
        t, frame_i64(f, 0), frame_i64(f, 1), frame_f64(f, 2), frame_f64_2d(f, 3), frame_f64(f, 4),
        frame_f64(f, 5), frame_f64(f, 6), frame_f64(f, 7), frame_f64(f, 8), frame_f64(f, 9),
        frame_f64(f, 10), frame_f64(f, 11), frame_f64(f, 12), frame_f64(f, 13), frame_f64(f, 14),
        foot_force, fluid, ref, frame_f64(f, 15), frame_f64(f, 16), frame_f64(f, 17), frame_f64(f, 18),
    )  # fmt: skip


#: the arguments of :func:`capture_body` that :func:`capture_tick` takes in its frame
#: (:func:`aquawalk.native.frame_of`), slot by slot: the same arrays every tick
CAPTURE_FRAME: tuple[str, ...] = (
    "calls", "lay", "p", "raw", "qpos", "qvel", "qacc", "sd", "site_xpos", "xmat", "cfrc_int",
    "subtree_com", "xipos", "act_force", "act_vel", "f6", "vals", "state", "out",
)  # fmt: skip


@jitable
def capture_body(
    t: float, calls: IntArray, lay: IntArray, p: FloatArray, raw: FloatArray,
    qpos: FloatArray, qvel: FloatArray, qacc: FloatArray, sd: FloatArray, site_xpos: FloatArray,
    xmat: FloatArray, cfrc_int: FloatArray, subtree_com: FloatArray, xipos: FloatArray,
    act_force: FloatArray, act_vel: FloatArray, foot_force: FloatArray, fluid: FloatArray,
    ref: FloatArray, f6: FloatArray, vals: FloatArray, state: FloatArray, out: FloatArray,
) -> int:  # fmt: skip
    """Capture tick ``calls[CALL_ROW]`` of the block (time ``t``, s) into ``raw``, then
    :func:`outcome_checks`; ``NOT_FINITE`` (checks not run) when a checked raw value is not
    finite. The MuJoCo arrays are flat views of ``mjData``'s; the contacts, ``calls[CALL_NCON]``
    of them, are read in ``mjData``'s contact array (``lay[L_CONTACT]``)."""
    row = raw[calls[CALL_ROW]]
    free = lay[L_FREE] != 0
    _put(row, lay[L_O_QPOS], qpos)
    _put(row, lay[L_O_QVEL], qvel)
    _put(row, lay[L_O_SD], sd)
    _put(row, lay[L_O_SITES], site_xpos)
    _put(row, lay[L_O_XMAT], xmat)
    _put(row, lay[L_O_AF], act_force)
    _put(row, lay[L_O_AV], act_vel)
    if not free:  # the boom's moment from the trunk's interaction wrench
        mj_rnePostConstraint(lay[L_MODEL], lay[L_DATA])
        _put(row, lay[L_O_CFRC], cfrc_int)
        _put(row, lay[L_O_SUBCOM], subtree_com)
        _put(row, lay[L_O_XIPOS], xipos)
    o = lay[L_O_FF]
    row[o], row[o + 1], row[o + 2], row[o + 3] = (
        foot_force[0, 0], foot_force[0, 1], foot_force[1, 0], foot_force[1, 1]
    )  # fmt: skip
    _put(row, lay[L_O_FLUID], fluid)
    _put(row, lay[L_O_REF], ref)
    # the ankles: x0 + hz sin(th) + L sin(phi), z0 + hz cos(th) - L cos(phi), phi = Q - th
    th = qpos[lay[L_PITCH]] if lay[L_PITCH] >= 0 else 0.0
    hz = p[P_HIP_Z]
    phi1, phi2 = qpos[lay[L_Q1]] - th, qpos[lay[L_Q2]] - th
    hx = qpos[0] + hz * math.sin(th)
    hzz = qpos[1] + hz * math.cos(th)
    l1, l2 = qpos[lay[L_L1]], qpos[lay[L_L2]]
    f1x = hx + l1 * math.sin(phi1)
    f1z = hzz - l1 * math.cos(phi1)
    f2x = hx + l2 * math.sin(phi2)
    f2z = hzz - l2 * math.cos(phi2)
    o = lay[L_O_SCALARS]
    row[o], row[o + 1], row[o + 2], row[o + 3], row[o + 4], row[o + 5] = t, qacc[0], f1x, f1z, f2x, f2z
    row[lay[L_O_CC]] = _contact_cop_x(lay, calls[CALL_NCON], f6)
    nh1, nt1 = sd[lay[L_TOUCH]], sd[lay[L_TOUCH + 1]]
    nh2, nt2 = sd[lay[L_TOUCH + 2]], sd[lay[L_TOUCH + 3]]
    vals[V_T], vals[V_Z] = t, qpos[1]
    vals[V_FOOT_X], vals[V_FOOT_Z], vals[V_FOOT_X + 2], vals[V_FOOT_Z + 2] = f1x, f1z, f2x, f2z
    vals[V_LOAD], vals[V_LOAD + 1] = nh1 + nt1, nh2 + nt2
    for k in range(4):
        vals[V_FORCE + k] = sd[lay[L_FORCE + k]]
    vals[V_PITCH] = vals[V_LEAN] = vals[V_TILT] = vals[V_TILT + 1] = 0.0
    if free:
        _balance_values(lay, p, row, qpos, th, nh1, nt1, nh2, nt2, vals)
    for k in range(lay[L_CHECKED]):
        if not math.isfinite(row[k]):
            return NOT_FINITE
    s1 = ref[lay[L_STANCE]] > 0.5
    s2 = ref[lay[L_STANCE + 1]] > 0.5
    return outcome_checks(calls[CALL_FELL] != 0, vals, s1, s2, free, p, state, out)


@jitable
def _balance_values(
    lay: IntArray, p: FloatArray, row: FloatArray, qpos: FloatArray, th: float, nh1: float,
    nt1: float, nh2: float, nt2: float, vals: FloatArray,
) -> None:  # fmt: skip
    """Pitch, lean and the soles' tilts of the tick (as ``TruthRecorder.fill_row``), rad."""
    s, xm = lay[L_O_SITES], lay[L_O_XMAT]
    hx1, tx1 = row[s + 3 * lay[L_SITES]], row[s + 3 * lay[L_SITES + 1]]
    hx2, tx2 = row[s + 3 * lay[L_SITES + 2]], row[s + 3 * lay[L_SITES + 3]]
    thr = p[P_THRESHOLD]
    mid = n_loaded = 0.0
    if nh1 + nt1 > thr:
        mid += 0.5 * (hx1 + tx1)
        n_loaded += 1.0
    if nh2 + nt2 > thr:
        mid += 0.5 * (hx2 + tx2)
        n_loaded += 1.0
    if n_loaded == 0.0:
        mid, n_loaded = 0.5 * ((hx1 + hx2) + (tx1 + tx2)) / 2.0, 1.0
    a, b = lay[L_FEET], lay[L_FEET + 1]
    vals[V_PITCH] = th
    vals[V_LEAN] = math.atan2(qpos[0] - mid / n_loaded, qpos[1])
    vals[V_TILT] = math.atan2(row[xm + 9 * a + 6], row[xm + 9 * a])
    vals[V_TILT + 1] = math.atan2(row[xm + 9 * b + 6], row[xm + 9 * b])


@kernel
def check_tick(
    calls: IntArray, lay: IntArray, p: FloatArray, ref: FloatArray, vals: FloatArray,
    state: FloatArray, out: FloatArray,
) -> int:  # fmt: skip
    """:func:`outcome_checks` alone, on the check values :func:`capture_tick` left in ``vals``."""
    s1 = ref[lay[L_STANCE]] > 0.5
    s2 = ref[lay[L_STANCE + 1]] > 0.5
    return outcome_checks(calls[CALL_FELL] != 0, vals, s1, s2, lay[L_FREE] != 0, p, state, out)


# ---- dl (int64): the derived values' log columns (TRUTH_COLUMNS positions) and addresses
D_T, D_X, D_Z, D_XD, D_ZD, D_XDD = 0, 1, 2, 3, 4, 5
#: the actuated joints' columns (Q1 Q2 L1 L2) and their places in qpos
D_JOINT_COL, D_JOINT_ADR = 6, 10
#: per foot: the ankle's x and z, the heel's and the toe's touch sensor
D_FOOT_X, D_FOOT_Z, D_TOUCH_HEEL, D_TOUCH_TOE = 14, 16, 18, 20
#: the actuators' forces; the current (x y z); the sensed fluid (x y z)
D_FORCE, D_CURRENT, D_SENSED = 22, 26, 29
D_COP, D_SUPPORT_LOWER, D_SUPPORT_UPPER, D_PITCH, D_PITCH_RATE = 32, 33, 34, 35, 36
#: the ankles' and the soles' tilts columns (per foot)
D_ANKLE, D_TILT = 37, 39
D_LEAN, D_BOOM_MOMENT, D_COP_CONTACT, D_N_TRUTH = 41, 42, 43, 44
#: the pitch's place in qvel (-1: none), the ankles' in qpos (-1: none), the trunk's body and its root
D_PITCH_DOF, D_ANKLE_ADR, D_TRUNK, D_TRUNK_ROOT = 45, 46, 48, 49
D_SIZE = 50


@kernel
def derive_block(
    n: int, raw: FloatArray, lay: IntArray, dl: IntArray, threshold: float, cur: FloatArray,
    rows: FloatArray, energy: FloatArray,
) -> None:  # fmt: skip
    """The log rows of the block's first ``n`` ticks (``TruthRecorder.derive``): the truth
    columns from the raw values (``uzmp_true`` left as it is), the references after them, and
    column 3 of ``energy`` (the cylinders' mechanical power, W). ``cur`` (n, 3): the plant's
    current at each tick's time (m/s). The same operations as the per-row path
    (``TruthRecorder.fill_row``), in the same order; NaN where a value is undefined."""
    o_q, o_v, o_sd, o_s = lay[L_O_QPOS], lay[L_O_QVEL], lay[L_O_SD], lay[L_O_SITES]
    o_sc, o_xm, o_ff = lay[L_O_SCALARS], lay[L_O_XMAT], lay[L_O_FF]
    free = lay[L_FREE] != 0
    for i in range(n):
        r = raw[i]
        row = rows[i]
        row[dl[D_T]] = r[o_sc]
        row[dl[D_X]], row[dl[D_Z]] = r[o_q], r[o_q + 1]
        row[dl[D_XD]], row[dl[D_ZD]] = r[o_v], r[o_v + 1]
        row[dl[D_XDD]] = r[o_sc + 1]
        for k in range(4):
            row[dl[D_JOINT_COL + k]] = r[o_q + dl[D_JOINT_ADR + k]]
            row[dl[D_FORCE + k]] = r[o_sd + lay[L_FORCE + k]]
        for k in range(2):
            row[dl[D_FOOT_X + k]] = r[o_sc + 2 + 2 * k]
            row[dl[D_FOOT_Z + k]] = r[o_sc + 3 + 2 * k]
            row[dl[D_TOUCH_HEEL + k]] = r[o_sd + lay[L_TOUCH + 2 * k]]
            row[dl[D_TOUCH_TOE + k]] = r[o_sd + lay[L_TOUCH + 2 * k + 1]]
        for k in range(3):
            row[dl[D_CURRENT + k]] = cur[i, k]
            row[dl[D_SENSED + k]] = r[lay[L_O_FLUID] + k]
        # the balance columns (fill_row's _fill_balance): the support of the loaded heel and toe
        # points, the middle of the loaded soles, the measured centre of pressure
        lo, hi = math.inf, -math.inf
        mid = n_loaded = 0.0
        heel0 = r[o_s + 3 * lay[L_SITES]]
        toe0 = r[o_s + 3 * lay[L_SITES + 1]]
        heel1 = r[o_s + 3 * lay[L_SITES + 2]]
        toe1 = r[o_s + 3 * lay[L_SITES + 3]]
        for k in range(2):
            heel = heel0 if k == 0 else heel1
            toe = toe0 if k == 0 else toe1
            nh = r[o_sd + lay[L_TOUCH + 2 * k]]
            nt = r[o_sd + lay[L_TOUCH + 2 * k + 1]]
            if nh > threshold:
                lo, hi = np_minimum(lo, heel), np_maximum(hi, heel)
            if nt > threshold:
                lo, hi = np_minimum(lo, toe), np_maximum(hi, toe)
            if nh + nt > threshold:
                mid = mid + 0.5 * (heel + toe)
                n_loaded = n_loaded + 1.0
        f0, f1, f2, f3 = r[o_ff], r[o_ff + 1], r[o_ff + 2], r[o_ff + 3]  # [heel 1, toe 1, heel 2, toe 2]
        num = f0 * heel0 + f1 * toe0 + f2 * heel1 + f3 * toe1
        den = f0 + f1 + f2 + f3
        row[dl[D_COP]] = num / den if den > 0.5 else math.nan
        defined = math.isfinite(lo)
        row[dl[D_SUPPORT_LOWER]] = lo if defined else math.nan
        row[dl[D_SUPPORT_UPPER]] = hi if defined else math.nan
        row[dl[D_PITCH]] = r[o_q + lay[L_PITCH]] if lay[L_PITCH] >= 0 else 0.0
        row[dl[D_PITCH_RATE]] = r[o_v + dl[D_PITCH_DOF]] if dl[D_PITCH_DOF] >= 0 else 0.0
        for k in range(2):
            a = dl[D_ANKLE_ADR + k]
            row[dl[D_ANKLE + k]] = r[o_q + a] if a >= 0 else 0.0
            b = lay[L_FEET + k]
            row[dl[D_TILT + k]] = math.atan2(r[o_xm + 9 * b + 6], r[o_xm + 9 * b])
        if n_loaded == 0.0:
            mid, n_loaded = 0.5 * ((heel0 + heel1) + (toe0 + toe1)) / 2.0, 1.0
        row[dl[D_LEAN]] = math.atan2(r[o_q] - mid / n_loaded, r[o_q + 1])
        if free:
            row[dl[D_BOOM_MOMENT]] = 0.0
        else:  # Simulator.boom_pitch_moment: tau_y + r_z F_x - r_x F_z, r = subtree CoM - trunk CoM
            cf = lay[L_O_CFRC] + 6 * dl[D_TRUNK]
            p = lay[L_O_SUBCOM] + 3 * dl[D_TRUNK_ROOT]
            x = lay[L_O_XIPOS] + 3 * dl[D_TRUNK]
            r0, r2 = r[p] - r[x], r[p + 2] - r[x + 2]
            row[dl[D_BOOM_MOMENT]] = r[cf + 1] + r2 * r[cf + 3] - r0 * r[cf + 5]
        row[dl[D_COP_CONTACT]] = r[lay[L_O_CC]]
        o_r, n_t = lay[L_O_REF], dl[D_N_TRUTH]
        for k in range(lay[L_N_REFERENCE]):
            row[n_t + k] = r[o_r + k]
        power = 0.0
        for k in range(4):
            power += abs(r[lay[L_O_AF] + k] * r[lay[L_O_AV] + k])
        energy[i, 3] = power
