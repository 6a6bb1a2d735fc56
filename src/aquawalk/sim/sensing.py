"""The twin's sensors after a step: what the controller may see, made from MuJoCo's state.

:func:`sense` runs once per :meth:`~aquawalk.sim.simulator.Simulator.step` call, after
``mujoco.mj_step`` (which computed the water at every physics step, :mod:`aquawalk.water`): the
divergence check, the fluid-velocity sensor of Fig 11 over the call
(:func:`~aquawalk.sim.sensors.fluid_sensor_advance`, with the trunk's mean acceleration over it)
and the readings (:class:`~aquawalk.interface.Readings`, filled in place as a record): the trunk
IMU and its velocity estimate, the legs' encoders, the contact switches and load cells, the fluid
sensor; on the free mount the trunk's pitch and the ankles' encoders. Every sensor is read from
``sensordata`` at the address MuJoCo gives it by name (:data:`SIM_CONSTANTS`). It is a
:func:`~aquawalk.compiled.kernel` on a :data:`SENSE_BUNDLE`; with ``[control] compiled = false``
the same source runs as Python.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from ..bundles import BundleKind
from ..compiled import jitable, kernel
from ..records import f8, i8, record_type
from ..water.law import current_at
from .sensors import fluid_sensor_advance

#: the sensors' addresses (``sensordata``, by name) and the step's constants
SIM_CONSTANTS = record_type(
    (
        f8("dt", doc="physics time step, s"),
        f8("contact_threshold", doc="a contact switch closes above this touch force, N"),
        f8("divergence_position", doc="trunk excursion beyond which the run diverged, m"),
        f8("divergence_speed", doc="trunk speed beyond which the run diverged, m/s"),
        i8("free", doc="1 on the free mount (pitch, ankles), 0 on the boom"),
        i8("dof_x", doc="qpos/qvel address of the trunk's x slide"),
        i8("dof_z", doc="qpos/qvel address of the trunk's z slide"),
        i8("adr_accel", doc="sensordata address of imu_accel (3)"),
        i8("adr_joint_pos", 4, "of Q1_pos, Q2_pos, L1_pos, L2_pos"),
        i8("adr_joint_vel", 4, "of Q1_vel ... L2_vel"),
        i8("adr_touch", 4, "of leg1_heel_touch, leg1_toe_touch, leg2_heel_touch, leg2_toe_touch"),
        i8("adr_pitch", doc="of pitch_pos (-1: none)"),
        i8("adr_gyro", doc="of imu_gyro (3; -1: none)"),
        i8("adr_ankle_pos", 2, "of ankle1_pos, ankle2_pos (-1: none)"),
        i8("adr_ankle_vel", 2, "of ankle1_vel, ankle2_vel (-1: none)"),
        i8("n_act", doc="the valves in ctrl: the cylinders, then the free mount's ankles"),
        i8("n_thrusters", doc="thrusters (0: none)"),
        i8("thruster_ctrl", 16, "each thruster's ctrl address"),
    )
)
#: one call's inputs: the steps taken, the noise rows, the time before and after, the trunk's
#: velocity before (for its mean acceleration over the call)
SIM_CALL = record_type(
    (
        i8("nstep", doc="physics steps the call took (0: a reset; the readings alone)"),
        i8("noise_row", doc="this call's row of the sensors' noise block"),
        i8("extra_row", doc="this call's row of the extra sensors' noise block"),
        f8("t0", doc="time at the start of the call, s"),
        f8("t", doc="time at its end, s"),
        f8("vx0", doc="trunk x velocity at the start, m/s"),
        f8("vz0", doc="trunk z velocity at the start, m/s"),
    )
)

#: :func:`sense`'s and :func:`apply_command`'s return codes
OK, DIVERGED, NOT_FINITE = 0, 1, 2
#: MuJoCo's warnings of a bad state
_BAD_STATE = (
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQACC),
)

#: what :func:`sense` works on
SENSE_BUNDLE = BundleKind(
    "SenseBundle",
    (
        "consts", "call", "sensor_constants", "sensor_state", "constant", "pulses", "noise", "extra",
        "qpos", "qvel", "qacc", "sensordata", "warning", "readings", "command", "ctrl", "act",
        "saved_qpos", "saved_qvel", "saved_act",
    ),
    __name__,
)  # fmt: skip


@kernel
def apply_command(b: Any, t0: float) -> int:
    """Before a step at ``t0`` (s): the command record into MuJoCo's ``ctrl`` (the valves, the
    ankles, the thrusters), the state kept for a divergence report; :data:`NOT_FINITE` (and no
    step) for a command that is not finite."""
    c = b.consts[0]
    cmd = b.command[0]
    n = c["n_act"]
    total = 0.0
    for a in range(n):
        u = cmd["valve_command"][a] if a < 4 else cmd["ankle_command"][a - 4]
        b.ctrl[a] = u
        total += u
    for k in range(c["n_thrusters"]):
        b.ctrl[c["thruster_ctrl"][k]] = cmd["thrust_command"][k]
        total += cmd["thrust_command"][k]
    if not math.isfinite(total):
        return NOT_FINITE
    keep_state(b, t0)
    return OK


@kernel
def save_state(b: Any, t0: float) -> None:
    """:func:`keep_state` (a step whose command was written into ``ctrl`` directly)."""
    keep_state(b, t0)


@jitable
def keep_state(b: Any, t0: float) -> None:
    """The state before a step at ``t0`` (s), for the divergence report and the trunk's mean
    acceleration over the call."""
    for a in range(b.qpos.size):
        b.saved_qpos[a] = b.qpos[a]
    for a in range(b.qvel.size):
        b.saved_qvel[a] = b.qvel[a]
    for a in range(b.act.size):
        b.saved_act[a] = b.act[a]
    io = b.call[0]
    c = b.consts[0]
    io["t0"], io["vx0"], io["vz0"] = t0, b.qvel[c["dof_x"]], b.qvel[c["dof_z"]]


@kernel
def sense(b: Any, nstep: int, noise_row: int, extra_row: int, t: float) -> int:
    """The step's checks, fluid sensor and readings for the bundle ``b`` (:data:`SENSE_BUNDLE`);
    :data:`OK`, or :data:`DIVERGED` (the sensor and the readings left as they were). A call of 0
    steps (a reset) fills the readings alone."""
    c = b.consts[0]
    io = b.call[0]
    io["nstep"], io["noise_row"], io["extra_row"], io["t"] = nstep, noise_row, extra_row, t
    if nstep == 0:
        fill_readings(b, b.noise[io["noise_row"]])
        return OK
    qp, qv = b.qpos, b.qvel
    ix, iz = c["dof_x"], c["dof_z"]
    x, z, xd, zd = qp[ix], qp[iz], qv[ix], qv[iz]
    w = b.warning
    bad = w[_BAD_STATE[0]] + w[_BAD_STATE[1]] + w[_BAD_STATE[2]]
    lim_x, lim_v = c["divergence_position"], c["divergence_speed"]
    if (
        bad
        or not math.isfinite(x + z + xd + zd)
        or abs(x) > lim_x
        or abs(z) > lim_x
        or abs(xd) + abs(zd) > lim_v
    ):
        return DIVERGED
    noise = b.noise[noise_row]
    flow = np.empty(6)
    current_at(b.constant, b.pulses, io["t0"], flow)  # held over the call, as the sensor samples it
    if nstep == 1:
        ax, az, h, scale = b.qacc[ix], b.qacc[iz], c["dt"], 1.0
    else:
        h = nstep * c["dt"]
        ax, az, scale = (xd - io["vx0"]) / h, (zd - io["vz0"]) / h, 1.0 / math.sqrt(nstep)
    v_mount = np.empty(3)
    a_mount = np.empty(3)
    v_mount[0], v_mount[1], v_mount[2] = xd, 0.0, zd  # the planar trunk: no y motion
    a_mount[0], a_mount[1], a_mount[2] = ax, 0.0, az
    fluid_sensor_advance(
        b.sensor_constants, b.sensor_state, v_mount, a_mount, flow, noise["deflection"],
        noise["sphere_accel"], h, scale,
    )  # fmt: skip
    fill_readings(b, noise)
    return OK


@jitable
def fill_readings(b: Any, noise: Any) -> None:
    """The readings' record from ``sensordata``, the velocities, the fluid sensor and the noise rows."""
    c = b.consts[0]
    r = b.readings[0]
    sd = b.sensordata
    extra = b.extra[b.call[0]["extra_row"]]
    r["t"] = b.call[0]["t"]
    acc = r["imu_accel"]
    for i in range(3):
        acc[i] = sd[c["adr_accel"] + i] + noise["imu_accel"][i]
    r["imu_velocity"][0] = b.qvel[c["dof_x"]] + noise["imu_velocity"][0]
    r["imu_velocity"][1] = b.qvel[c["dof_z"]] + noise["imu_velocity"][1]
    thr = c["contact_threshold"]
    for i in range(4):
        r["joint_position"][i] = sd[c["adr_joint_pos"][i]] + noise["joint_position"][i]
        r["joint_velocity"][i] = sd[c["adr_joint_vel"][i]] + noise["joint_velocity"][i]
        touch = sd[c["adr_touch"][i]]
        r["contacts"][i // 2, i % 2] = 1 if touch > thr else 0
        r["foot_force"][i // 2, i % 2] = touch + extra["foot_force"][i]
    est = b.sensor_state[0]["est"]
    for i in range(3):
        r["fluid_velocity"][i] = est[i]
    free = c["free"] != 0
    r["pitch"] = (sd[c["adr_pitch"]] if free else 0.0) + extra["pitch"]
    r["pitch_rate"] = (sd[c["adr_gyro"] + 1] if free else 0.0) + extra["pitch_rate"]
    for k in range(2):
        r["ankle_angle"][k] = (sd[c["adr_ankle_pos"][k]] if free else 0.0) + extra["ankle_angle"][k]
        r["ankle_velocity"][k] = (sd[c["adr_ankle_vel"][k]] if free else 0.0) + extra["ankle_velocity"][k]


__all__ = [
    "DIVERGED",
    "NOT_FINITE",
    "OK",
    "SENSE_BUNDLE",
    "SIM_CALL",
    "SIM_CONSTANTS",
    "apply_command",
    "fill_readings",
    "keep_state",
    "save_state",
    "sense",
]
