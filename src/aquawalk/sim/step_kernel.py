"""The simulator's step as one compiled call: :func:`sim_step` does what
:meth:`aquawalk.sim.simulator.Simulator.step` does after the valve command was checked and the
current evaluated.

In order: the hydrodynamic forces of Eq 4 with the Morison inertia term (:mod:`.hydrodynamics`,
from the state at the start of the call, held over it), ``n`` MuJoCo steps (``mj_step`` through
MuJoCo's C API, :mod:`aquawalk.native`), the divergence check, the fluid-velocity sensor's ODE
(Fig 11, :func:`sensor_advance`, with the noise row the Python side drew) and the readings' arrays
(the sensors of Fig 9 with their noise rows). It is a :func:`~aquawalk.compiled.kernel`: numba
compiles it once (cached on disk). The Python step (``Simulator(compiled=False)``) is its oracle:
the same operations in the same order, so the two agree bit for bit
(``tests/test_compiled_step.py``). The random numbers are drawn on the Python side, from the same
generators in the same order as the Python step draws them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable, kernel
from ..native import frame_bool_2d, frame_f64, frame_f64_2d, frame_i64, frame_int, mj_step
from .hydrodynamics import boom_fluid_forces, free_fluid_forces

FloatArray = NDArray[np.float64]

# ---- P: float constants of sim_step
P_UPPER_COM, P_LOWER_COM, P_PITCH_LINEAR, P_PITCH_QUADRATIC = 0, 1, 2, 3
P_SENSOR_MASS, P_SENSOR_K, P_SENSOR_C, P_SENSOR_GAIN = 4, 5, 6, 7
P_SENSOR_ALPHA, P_SENSOR_DT, P_SENSOR_FILTER, P_SENSOR_BLEND = 8, 9, 10, 11
P_DT, P_CONTACT_THRESHOLD, P_DIVERGENCE_POSITION, P_DIVERGENCE_SPEED = 12, 13, 14, 15
P_SIZE = 16
#: columns of the fluid sensor's noises in a noise row (:data:`.sensors.SENSOR_NOISE_SLICE`)
SENSOR_NOISE_COLUMN = 13
#: rows of ``saved``: the state at the start of the call (for the divergence report)
SAVED_QPOS, SAVED_QVEL, SAVED_ACT = 0, 1, 2
#: ``calls`` (in): the number of physics steps, this call's noise row, the extra sensors' noise row
CALL_NSTEP, CALL_NOISE_ROW, CALL_EXTRA_ROW = 0, 1, 2
#: ``sim_step`` return codes
OK, DIVERGED = 0, 1
#: ``scalars`` (out): pitch, pitch rate readings (rad, rad/s)
SCALAR_PITCH, SCALAR_PITCH_RATE = 0, 1


@jitable
def sensor_advance(
    state: FloatArray, p: FloatArray, v_trunk_x: float, v_trunk_z: float, a_trunk_x: float,
    a_trunk_z: float, vf: FloatArray, af: FloatArray, noise: FloatArray, dt: float, noise_scale: float,
) -> None:  # fmt: skip
    """:meth:`.sensors.FluidVelocitySensor.advance` on its ``state`` (9, 3) in place: the sphere's
    ODE ``M s'' = -k s - c s' + 1/2 rho C_d A |w| w + M (a_fluid - a_trunk)`` (semi-implicit
    Euler over ``dt`` s), the low-passed read-back, the Morison observer. ``vf``, ``af`` (3,): the
    current (m/s, m/s^2); ``noise`` (6,): 3 deflection then 3 acceleration noises."""
    m, k, c, gain = p[P_SENSOR_MASS], p[P_SENSOR_K], p[P_SENSOR_C], p[P_SENSOR_GAIN]
    alpha = p[P_SENSOR_ALPHA] if dt == p[P_SENSOR_DT] else dt / (p[P_SENSOR_FILTER] + dt)
    s, sd, ff, sf, rate, acc, wr, est = (
        state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7]
    )  # fmt: skip
    w0 = vf[0] - v_trunk_x - sd[0]
    w1 = vf[1] - sd[1]
    w2 = vf[2] - v_trunk_z - sd[2]
    g = gain * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    fsq = 0.0
    for i in range(3):
        wi = w0 if i == 0 else (w1 if i == 1 else w2)
        ati = a_trunk_x if i == 0 else (0.0 if i == 1 else a_trunk_z)
        sdd = (-k * s[i] - c * sd[i] + g * wi) / m + af[i] - ati
        sd[i] += dt * sdd
        s[i] += dt * sd[i]
        s_meas = s[i] + noise[i] * noise_scale
        step_s = alpha * (s_meas - sf[i])
        sf[i] += step_s
        rate[i] = step_s / dt
        acc[i] += alpha * (ati + sdd + noise[3 + i] * noise_scale - acc[i])
        f = k * sf[i] + c * rate[i] + m * acc[i]
        ff[i] = f
        fsq += f * f
    fn = math.sqrt(fsq)
    scale = 1.0 / math.sqrt(gain * fn) if fn > 0.0 else 0.0
    blend = p[P_SENSOR_BLEND]
    if blend <= 0.0:
        for i in range(3):
            wr[i] = ff[i] * scale
    else:
        if state[8, 0] == 0.0:  # the observer starts from the first drag inversion
            for i in range(3):
                wr[i] = ff[i] * scale
            state[8, 0] = 1.0
        wn = math.sqrt(wr[0] * wr[0] + wr[1] * wr[1] + wr[2] * wr[2])
        for i in range(3):
            w_qs = ff[i] * scale
            dw = (ff[i] - gain * wn * wr[i]) / m - acc[i] + (w_qs - wr[i]) / blend
            wr[i] += dt * dw
    for i in range(3):
        est[i] = wr[i] + rate[i]


@jitable
def step_body(
    m: int, d: int, calls: NDArray[np.int64], free: bool, p: FloatArray, coef: FloatArray,
    bodies: NDArray[np.int64],
    vf: FloatArray, af: FloatArray, ext: FloatArray,
    qpos: FloatArray, qvel: FloatArray, qacc: FloatArray, act: FloatArray, xfrc: FloatArray,
    xmat: FloatArray, warning_number: NDArray[np.int32], sd: FloatArray,
    trunk_out: FloatArray, saved: FloatArray, v6: FloatArray,
    sensor_state: FloatArray, noise_block: FloatArray, extra_block: FloatArray,
    r_accel: FloatArray, r_velocity: FloatArray, r_position: FloatArray, r_joint_velocity: FloatArray,
    r_contacts: NDArray[np.bool_], r_fluid: FloatArray, r_ankle: FloatArray, r_ankle_rate: FloatArray,
    r_load: FloatArray, scalars: FloatArray,
) -> int:  # fmt: skip
    """One call of :meth:`Simulator.step` over ``calls[CALL_NSTEP]`` physics steps of ``p[P_DT]`` s.

    ``m``, ``d``: the addresses of the plant's ``MjModel`` and ``MjData``; ``qpos`` ... ``sd``: views
    of its buffers (``warning_number``: ``d.warning.number``, ``sd``: ``d.sensordata``). ``vf``,
    ``af`` (3,): the current at the start of the call (m/s, m/s^2), held over it; ``ext`` (3,): the
    external force on the trunk (N). ``noise_block`` (block, 19): the
    :class:`.sensors.NoiseBank`'s block, ``calls[CALL_NOISE_ROW]`` this call's row;
    ``extra_block`` (block, 10): the extra sensors' noise, ``calls[CALL_EXTRA_ROW]`` the row the
    readings take next. Writes ``trunk_out`` (the trunk's own hydrodynamic force x, z and pitch
    moment), ``saved`` (the state at the start), the sensor's state, the readings' arrays and
    ``scalars``. Returns :data:`OK`, or :data:`DIVERGED` (then the sensor and the readings are
    left as they were: the caller raises).
    """
    nstep = calls[CALL_NSTEP]
    noise = noise_block[calls[CALL_NOISE_ROW]]
    extra = extra_block[calls[CALL_EXTRA_ROW]]
    nv = qpos.size
    n_act = act.size
    for a in range(nv):
        saved[SAVED_QPOS, a] = qpos[a]
        saved[SAVED_QVEL, a] = qvel[a]
    for a in range(n_act):
        saved[SAVED_ACT, a] = act[a]
    # Eq 4 and the Morison term, from the state at the start (explicit, held over the call)
    if free:
        free_fluid_forces(
            m, d, coef, p[P_PITCH_LINEAR], p[P_PITCH_QUADRATIC], bodies, vf[0], vf[2], af[0], af[2],
            ext, xfrc, xmat, v6, trunk_out,
        )  # fmt: skip
    else:
        boom_fluid_forces(
            coef, p[P_UPPER_COM], p[P_LOWER_COM], qpos, qvel, vf[0], vf[2], af[0], af[2], ext, xfrc,
            trunk_out,
        )  # fmt: skip
    for _ in range(nstep):
        mj_step(m, d)
    x, z, xd, zd = qpos[0], qpos[1], qvel[0], qvel[1]
    bad = warning_number[3] + warning_number[4] + warning_number[5]  # mjWARN_BADQPOS, BADQVEL, BADQACC
    limit_x, limit_v = p[P_DIVERGENCE_POSITION], p[P_DIVERGENCE_SPEED]
    if (
        bad
        or not math.isfinite(x + z + xd + zd)
        or abs(x) > limit_x
        or abs(z) > limit_x
        or abs(xd) + abs(zd) > limit_v
    ):
        return DIVERGED
    # the fluid-velocity sensor (Fig 11); over n steps with the trunk's mean acceleration
    nz = noise[SENSOR_NOISE_COLUMN : SENSOR_NOISE_COLUMN + 6]
    if nstep == 1:
        sensor_advance(sensor_state, p, xd, zd, qacc[0], qacc[1], vf, af, nz, p[P_DT], 1.0)
    else:
        h = nstep * p[P_DT]
        sensor_advance(
            sensor_state, p, xd, zd, (xd - saved[SAVED_QVEL, 0]) / h, (zd - saved[SAVED_QVEL, 1]) / h,
            vf, af, nz, h, 1.0 / math.sqrt(nstep),
        )  # fmt: skip
    # the readings (Simulator._fill_readings)
    r_accel[0] = sd[0] + noise[0]
    r_accel[1] = sd[1] + noise[1]
    r_accel[2] = sd[2] + noise[2]
    r_velocity[0] = qvel[0] + noise[3]
    r_velocity[1] = qvel[1] + noise[4]
    thr = p[P_CONTACT_THRESHOLD]
    for i in range(4):
        r_position[i] = sd[3 + i] + noise[5 + i]
        r_joint_velocity[i] = sd[7 + i] + noise[9 + i]
        r_contacts[i // 2, i % 2] = sd[15 + i] > thr
    for i in range(3):
        r_fluid[i] = sensor_state[7, i]
    if free:
        scalars[SCALAR_PITCH], scalars[SCALAR_PITCH_RATE] = sd[19] + extra[0], sd[21] + extra[1]
        r_ankle[0], r_ankle[1] = sd[23] + extra[2], sd[24] + extra[3]
        r_ankle_rate[0], r_ankle_rate[1] = sd[25] + extra[4], sd[26] + extra[5]
    else:
        scalars[SCALAR_PITCH], scalars[SCALAR_PITCH_RATE] = extra[0], extra[1]
        r_ankle[0], r_ankle[1], r_ankle_rate[0], r_ankle_rate[1] = extra[2], extra[3], extra[4], extra[5]
    for i in range(4):
        r_load[i // 2, i % 2] = sd[15 + i] + extra[6 + i]
    return OK


#: the arguments of :func:`step_body` that :func:`sim_step` takes in its frame
#: (:func:`aquawalk.native.frame_of`), slot by slot: the same arrays and pointers every call
STEP_FRAME: tuple[str, ...] = (
    "m",
    "d",
    "calls",
    "p",
    "coef",
    "bodies",
    "vf",
    "af",
    "ext",
    "qpos",
    "qvel",
    "qacc",
    "act",
    "xfrc",
    "xmat",
    "sd",
    "trunk_out",
    "saved",
    "v6",
    "sensor_state",
    "noise_block",
    "extra_block",
    "r_accel",
    "r_velocity",
    "r_position",
    "r_joint_velocity",
    "r_contacts",
    "r_fluid",
    "r_ankle",
    "r_ankle_rate",
    "r_load",
    "scalars",
)


@kernel
def sim_step(free: bool, warning_number: NDArray[np.int32], f: NDArray[np.int64]) -> int:
    """:func:`step_body`, its arguments but ``free`` and ``warning_number`` (a strided view of
    ``d.warning``) read from the frame ``f`` (:data:`STEP_FRAME`, built by the simulator): one
    argument instead of 32 (each argument's crossing into the machine code costs about 0.1 µs)."""
    return step_body(
        frame_int(f, 0), frame_int(f, 1), frame_i64(f, 2), free, frame_f64(f, 3), frame_f64(f, 4),
        frame_i64(f, 5), frame_f64(f, 6), frame_f64(f, 7), frame_f64(f, 8), frame_f64(f, 9), frame_f64(f, 10),
        frame_f64(f, 11), frame_f64(f, 12), frame_f64_2d(f, 13), frame_f64_2d(f, 14), warning_number,
        frame_f64(f, 15), frame_f64(f, 16), frame_f64_2d(f, 17), frame_f64(f, 18), frame_f64_2d(f, 19),
        frame_f64_2d(f, 20), frame_f64_2d(f, 21), frame_f64(f, 22), frame_f64(f, 23), frame_f64(f, 24),
        frame_f64(f, 25), frame_bool_2d(f, 26), frame_f64(f, 27), frame_f64(f, 28), frame_f64(f, 29),
        frame_f64_2d(f, 30), frame_f64(f, 31),
    )  # fmt: skip
