"""The run loop's work on the plant each tick: the experimenter's log row and the outcome checks.

:func:`capture` (a :func:`~aquawalk.compiled.kernel` on a :data:`CAPTURE_BUNDLE`) writes one row
of the run log — the truth columns (:data:`TRUTH_COLUMNS`) from the plant's MuJoCo sensors,
joints and readings, then the controller's telemetry — and runs the outcome checks that keep a
state from tick to tick. Every value is read from ``sensordata`` at the address MuJoCo gives its
sensor by name (the feet's positions and tilts, the heel and toe points, the touch sensors, the
actuators' forces, the floor's contact sensor for the contact centre of pressure, on the boom
the torque sensor of the trunk's moment) and from the joints' addresses by name. With
``[control] compiled = false`` the same source runs as Python.

The checks (see :mod:`aquawalk.experiments.runner` for what each failure means), in order, each
only while the tick has not failed yet unless said: ``"sank"``; the feet's slip from their
anchors (anchors and the largest slip updated every tick); ``"no_contact"``; on the free mount
``"tipped"`` and ``"foot_rolled"``; the actuators' time at their force limit (updated every tick).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..bundles import BundleKind
from ..compiled import jitable, kernel
from ..numerics import larger, smaller
from ..records import f8, i8, record_type
from ..water.law import current_at

#: columns of the run log filled from the plant, in order (SI units)
TRUTH_COLUMNS: tuple[str, ...] = (
    "t", "x", "z", "xd", "zd", "xdd", "Q1", "Q2", "L1", "L2", "foot_1_x", "foot_1_z", "foot_2_x",
    "foot_2_z", "touch_1_heel", "touch_1_toe", "touch_2_heel", "touch_2_toe", "force_Q1", "force_Q2",
    "force_L1", "force_L2", "current_x", "current_y", "current_z", "sensed_fluid_x", "sensed_fluid_y",
    "sensed_fluid_z", "uzmp_true", "cop_x", "support_true_lower", "support_true_upper", "pitch",
    "pitch_rate", "ankle1", "ankle2", "sole_1_tilt", "sole_2_tilt", "lean", "boom_pitch_moment",
    "cop_contact_x", "fluid_force_x",
)  # fmt: skip
#: log columns that are NaN by design where they are undefined (no foot on the floor)
MAY_BE_UNDEFINED: frozenset[str] = frozenset(
    {"cop_x", "cop_contact_x", "support_true_lower", "support_true_upper"}
)


def log_row_type(n_reference: int) -> np.dtype[Any]:
    """A run log's row: the truth columns by name, then the controller's telemetry (all float64,
    so that the log is also a matrix of floats)."""
    return record_type((*(f8(c) for c in TRUTH_COLUMNS), f8("telemetry", n_reference)))


#: the sensors' and joints' addresses and the outcome limits
CAPTURE_CONSTANTS = record_type(
    (
        i8("free", doc="1 on the free mount"),
        i8("references_known", doc="1: the telemetry is checked for finite values"),
        i8("dof_x"),
        i8("dof_z"),
        i8("dof_pitch", doc="-1: none"),
        i8("joints", 4, "qpos addresses of Q1, Q2, L1, L2"),
        i8("ankles", 2, "qpos addresses of ankle1, ankle2 (-1: none)"),
        i8("touch", 4, "sensordata of leg1_heel_touch, leg1_toe_touch, leg2_heel_touch, leg2_toe_touch"),
        i8("force", 4, "of Q1_force ... L2_force"),
        i8("ankle_pos", 2, "of foot1_ankle, foot2_ankle (framepos, 3 each)"),
        i8("sole_axis", 2, "of foot1_axis, foot2_axis (framexaxis, 3 each)"),
        i8("points", 4, "of leg1_heel_pos, leg1_toe_pos, leg2_heel_pos, leg2_toe_pos (framepos)"),
        i8("floor_contact", doc="of floor_contact (found, force 3, pos 3)"),
        i8("boom_moment", doc="of boom_moment (torque, 3; -1: none)"),
        i8("stance", 2, "the telemetry's foot_1_stance and foot_2_stance"),
        f8("z_min", doc="'sank' below this trunk height, m"),
        f8("threshold", doc="contact threshold, N"),
        f8("slip", doc="'slip' beyond this, m"),
        f8("slip_foot_down", doc="a planned stance foot this close to the floor keeps its anchor, m"),
        f8("no_contact", doc="'no_contact' after this long without a loaded foot, s"),
        f8("saturation", doc="'force' after this long at a force limit, s"),
        f8("pitch_limit", doc="'tipped' past this pitch or lean, rad"),
        f8("roll", doc="'foot_rolled' past this sole tilt, rad"),
        f8("roll_s", doc="... held this long, s"),
        f8("force_limit", 4, "the cylinders' force limits, N"),
    )
)
#: what the checks keep from tick to tick, and the failure's numbers
CHECK_STATE = record_type(
    (
        f8("anchor", 2, "where each foot was anchored (NaN: not anchored), m"),
        f8("max_slip", doc="the largest slip so far, m"),
        f8("unloaded_since", doc="since when no foot is loaded (NaN: one is), s"),
        f8("saturated_since", 4, "since when each cylinder is at its force limit (NaN: not), s"),
        f8("rolled_since", 2, "since when each loaded sole is tilted (NaN: not), s"),
        f8("out", 2, "the failure's numbers (see the codes)"),
    )
)

# the tick's outcome codes (out: the message's numbers)
OK, NOT_FINITE = 0, -1
SANK = 1  # out: z
SLIP = 2  # out: the foot (0, 1), its slip (m)
NO_CONTACT = 3
TIPPED_PITCH = 4  # out: the pitch (rad)
TIPPED_LEAN = 5  # out: the lean (rad)
FOOT_ROLLED = 6  # out: the sole (0, 1), its tilt (rad)
FORCE = 7  # out: the actuator (0-3) at its limit the longest

#: what :func:`capture` works on
CAPTURE_BUNDLE = BundleKind(
    "CaptureBundle",
    (
        "consts", "state", "log", "energy", "qpos", "qvel", "qacc", "sensordata", "actuator_force",
        "actuator_velocity", "readings", "telemetry", "constant", "pulses", "wrenches",
    ),
    __name__,
)  # fmt: skip


@jitable
def truth_row(b: Any, row: Any) -> None:
    """The truth columns of the tick into ``row`` (``uzmp_true`` NaN: the run loop computes it on
    the whole log)."""
    c = b.consts[0]
    sd, qp, qv = b.sensordata, b.qpos, b.qvel
    row["t"] = b.readings[0]["t"]
    row["x"], row["z"], row["xd"], row["zd"] = qp[c["dof_x"]], qp[c["dof_z"]], qv[c["dof_x"]], qv[c["dof_z"]]
    row["xdd"] = b.qacc[c["dof_x"]]
    j = c["joints"]
    row["Q1"], row["Q2"], row["L1"], row["L2"] = qp[j[0]], qp[j[1]], qp[j[2]], qp[j[3]]
    a1, a2 = c["ankle_pos"][0], c["ankle_pos"][1]
    row["foot_1_x"], row["foot_1_z"], row["foot_2_x"], row["foot_2_z"] = (
        sd[a1],
        sd[a1 + 2],
        sd[a2],
        sd[a2 + 2],
    )
    tc = c["touch"]
    row["touch_1_heel"], row["touch_1_toe"] = sd[tc[0]], sd[tc[1]]
    row["touch_2_heel"], row["touch_2_toe"] = sd[tc[2]], sd[tc[3]]
    fc = c["force"]
    row["force_Q1"], row["force_Q2"], row["force_L1"], row["force_L2"] = (
        sd[fc[0]],
        sd[fc[1]],
        sd[fc[2]],
        sd[fc[3]],
    )
    flow = np.empty(6)
    current_at(b.constant, b.pulses, row["t"], flow)
    row["current_x"], row["current_y"], row["current_z"] = flow[0], flow[1], flow[2]
    fv = b.readings[0]["fluid_velocity"]
    row["sensed_fluid_x"], row["sensed_fluid_y"], row["sensed_fluid_z"] = fv[0], fv[1], fv[2]
    row["uzmp_true"] = math.nan
    force = 0.0
    for i in range(b.wrenches.shape[0]):
        force += b.wrenches[i, 0]
    row["fluid_force_x"] = force
    balance_columns(b, row)


@jitable
def balance_columns(b: Any, row: Any) -> None:
    """The measured centre of pressure (the load cells at the heel and toe points), the support of
    the heel and toe points loaded, pitch, ankles, the soles' tilts, the lean over the loaded
    soles, the boom's moment, the contact centre of pressure (MuJoCo's contact sensor)."""
    c = b.consts[0]
    sd, qp = b.sensordata, b.qpos
    thr = c["threshold"]
    pts = c["points"]
    heel0, toe0, heel1, toe1 = sd[pts[0]], sd[pts[1]], sd[pts[2]], sd[pts[3]]
    lo, hi = math.inf, -math.inf
    mid, n_loaded = 0.0, 0.0
    for k in range(2):
        heel = heel0 if k == 0 else heel1
        toe = toe0 if k == 0 else toe1
        nh, nt = sd[c["touch"][2 * k]], sd[c["touch"][2 * k + 1]]
        if nh > thr:
            lo, hi = smaller(lo, heel), larger(hi, heel)
        if nt > thr:
            lo, hi = smaller(lo, toe), larger(hi, toe)
        if nh + nt > thr:
            mid += 0.5 * (heel + toe)
            n_loaded += 1.0
    ff = b.readings[0]["foot_force"]
    num = ff[0, 0] * heel0 + ff[0, 1] * toe0 + ff[1, 0] * heel1 + ff[1, 1] * toe1
    den = ff[0, 0] + ff[0, 1] + ff[1, 0] + ff[1, 1]
    row["cop_x"] = num / den if den > 0.5 else math.nan
    defined = math.isfinite(lo)
    row["support_true_lower"] = lo if defined else math.nan
    row["support_true_upper"] = hi if defined else math.nan
    ip = c["dof_pitch"]
    row["pitch"] = qp[ip] if ip >= 0 else 0.0
    row["pitch_rate"] = b.qvel[ip] if ip >= 0 else 0.0
    an = c["ankles"]
    row["ankle1"] = qp[an[0]] if an[0] >= 0 else 0.0
    row["ankle2"] = qp[an[1]] if an[1] >= 0 else 0.0
    s1, s2 = c["sole_axis"][0], c["sole_axis"][1]
    row["sole_1_tilt"] = math.atan2(sd[s1 + 2], sd[s1])
    row["sole_2_tilt"] = math.atan2(sd[s2 + 2], sd[s2])
    if n_loaded == 0.0:
        mid, n_loaded = 0.5 * ((heel0 + heel1) + (toe0 + toe1)) / 2.0, 1.0
    row["lean"] = math.atan2(row["x"] - mid / n_loaded, row["z"])
    row["boom_pitch_moment"] = sd[c["boom_moment"] + 1] if c["boom_moment"] >= 0 else 0.0
    fl = c["floor_contact"]
    row["cop_contact_x"] = sd[fl + 4] if sd[fl] > 0.0 else math.nan


@kernel
def capture(b: Any, k: int, fell: bool) -> int:
    """Row ``k`` of the run log (:func:`truth_row`, then the telemetry) and the cylinders' power
    into ``energy[k, 3]``, then :func:`outcome_checks`: the tick's code; :data:`NOT_FINITE` (the
    checks not run) when a value that must be finite is not. ``fell``: the tick failed already
    (a workspace error): then only the checks' state is updated."""
    row = b.log[k]
    truth_row(b, row)
    tel, src = row["telemetry"], b.telemetry
    for i in range(tel.size):
        tel[i] = src[i]
    power = 0.0
    for a in range(4):
        power += abs(b.actuator_force[a] * b.actuator_velocity[a])
    b.energy[k, 3] = power
    c = b.consts[0]
    finite = math.isfinite(
        row["t"] + row["x"] + row["z"] + row["xd"] + row["zd"] + row["xdd"] + row["Q1"] + row["Q2"]
        + row["L1"] + row["L2"] + row["foot_1_x"] + row["foot_1_z"] + row["foot_2_x"] + row["foot_2_z"]
        + row["force_Q1"] + row["force_Q2"] + row["force_L1"] + row["force_L2"] + row["sensed_fluid_x"]
        + row["sensed_fluid_z"] + row["pitch"] + row["pitch_rate"] + row["ankle1"] + row["ankle2"]
        + row["sole_1_tilt"] + row["sole_2_tilt"] + row["lean"] + row["boom_pitch_moment"]
        + row["touch_1_heel"] + row["touch_1_toe"] + row["touch_2_heel"] + row["touch_2_toe"]
    )  # fmt: skip
    if c["references_known"] != 0:
        for i in range(tel.size):
            finite = finite and math.isfinite(tel[i])
    if not finite:
        return NOT_FINITE
    return outcome_checks(b, row, fell)


@jitable
def outcome_checks(b: Any, row: Any, fell: bool) -> int:
    """The tick's outcome (a code above, :data:`OK` when nothing failed), the checks' state updated;
    ``fell``: the tick failed before the checks (then only the state is updated)."""
    c, st = b.consts[0], b.state[0]
    out = st["out"]
    code = OK
    t, z = row["t"], row["z"]
    if not fell and z < c["z_min"]:
        fell, code = True, SANK
        out[0] = z
    tel = b.telemetry
    found, found_slip = feet_slip(b, row, tel[c["stance"][0]] > 0.5, tel[c["stance"][1]] > 0.5)
    if found >= 0 and not fell:
        fell, code = True, SLIP
        out[0], out[1] = found, found_slip
    load1 = row["touch_1_heel"] + row["touch_1_toe"]
    load2 = row["touch_2_heel"] + row["touch_2_toe"]
    thr = c["threshold"]
    if not fell:
        if load1 > thr or load2 > thr:
            st["unloaded_since"] = math.nan
        elif math.isnan(st["unloaded_since"]):
            st["unloaded_since"] = t
        if t - st["unloaded_since"] >= c["no_contact"]:
            fell, code = True, NO_CONTACT
    if c["free"] != 0 and not fell:
        code = balance_checks(b, row, load1, load2)
        fell = code != OK
    hit = False
    forces = (row["force_Q1"], row["force_Q2"], row["force_L1"], row["force_L2"])
    since = st["saturated_since"]
    for k in range(4):
        if abs(forces[k]) >= c["force_limit"][k]:
            if math.isnan(since[k]):
                since[k] = t
            hit = hit or t - since[k] >= c["saturation"]
        else:
            since[k] = math.nan
    if not fell and hit:
        first = -1
        for k in range(4):  # the earliest, the lowest index on ties
            if not math.isnan(since[k]) and (first < 0 or since[k] < since[first]):
                first = k
        code = FORCE
        out[0] = first
    return code


@jitable
def feet_slip(b: Any, row: Any, stance1: bool, stance2: bool) -> tuple[int, float]:
    """Each loaded foot's slip from where it was anchored (a stance foot keeps its anchor while
    briefly unloaded: a foot dragged over the floor with the load passing from one foot to the
    other is still sliding; down: its sole within ``slip_foot_down`` of the floor); a foot lifted
    is re-anchored. The first foot past the limit and its slip (-1: none)."""
    c, st = b.consts[0], b.state[0]
    found, found_slip = -1, 0.0
    anchor = st["anchor"]
    for i in range(2):
        x = row["foot_1_x"] if i == 0 else row["foot_2_x"]
        zf = row["foot_1_z"] if i == 0 else row["foot_2_z"]
        load = (
            (row["touch_1_heel"] + row["touch_1_toe"])
            if i == 0
            else (row["touch_2_heel"] + row["touch_2_toe"])
        )
        stance = stance1 if i == 0 else stance2
        down = zf < c["slip_foot_down"]
        if load > c["threshold"] or (stance and down and not math.isnan(anchor[i])):
            if math.isnan(anchor[i]):
                anchor[i] = x
            slip = abs(x - anchor[i])
            st["max_slip"] = larger(st["max_slip"], slip)
            if slip > c["slip"] and found < 0:
                found, found_slip = i, slip
        else:
            anchor[i] = math.nan
    return found, found_slip


@jitable
def balance_checks(b: Any, row: Any, load1: float, load2: float) -> int:
    """The free mount's falls by physics: ``TIPPED_PITCH``, ``TIPPED_LEAN``, ``FOOT_ROLLED``."""
    c, st = b.consts[0], b.state[0]
    out = st["out"]
    if abs(row["pitch"]) > c["pitch_limit"]:
        out[0] = row["pitch"]
        return TIPPED_PITCH
    if abs(row["lean"]) > c["pitch_limit"]:
        out[0] = row["lean"]
        return TIPPED_LEAN
    since = st["rolled_since"]
    for k in range(2):
        tilt = row["sole_1_tilt"] if k == 0 else row["sole_2_tilt"]
        load = load1 if k == 0 else load2
        if load > c["threshold"] and abs(tilt) > c["roll"]:
            if math.isnan(since[k]):
                since[k] = row["t"]
            if row["t"] - since[k] >= c["roll_s"]:
                out[0], out[1] = k, tilt
                return FOOT_ROLLED
        else:
            since[k] = math.nan
    return OK


__all__ = [
    "CAPTURE_BUNDLE",
    "CAPTURE_CONSTANTS",
    "CHECK_STATE",
    "FOOT_ROLLED",
    "FORCE",
    "MAY_BE_UNDEFINED",
    "NOT_FINITE",
    "NO_CONTACT",
    "OK",
    "SANK",
    "SLIP",
    "TIPPED_LEAN",
    "TIPPED_PITCH",
    "TRUTH_COLUMNS",
    "capture",
    "log_row_type",
    "outcome_checks",
]
