"""Sensors of the prototype (Fig 9, Fig 11), with noise from a seeded ``numpy.random.Generator``.

- Trunk IMU: accelerometer (MuJoCo ``accelerometer`` at the trunk's centre of mass: specific
  force ``a - g`` in the trunk frame, which is the world frame as the trunk does not rotate; at
  rest it reads ``(0, 0, +g)``), and a fused velocity estimate (true trunk x, z velocity + noise).
- Leg IMUs: leg angles Q1, Q2; flex sensors: leg lengths L1, L2; encoders' velocities.
- Two contact switches per foot (heel, toe): MuJoCo ``touch`` sensors above a force threshold.
- The fluid-velocity sensor of Fig 11 (:class:`FluidVelocitySensor`).

All noises are white Gaussian, drawn in blocks (:class:`NoiseBank`) so that a step allocates
nothing; their standard deviations are ``[robot.sensor]``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import jitable
from ..params import Params
from ..records import f8, new_record, record_type

FloatArray = NDArray[np.float64]

#: one row of the trunk and leg sensors' noise (:class:`NoiseBank`), in the order it is drawn
NOISE = record_type(
    (
        f8("imu_accel", 3, "accelerometer, m/s^2"),
        f8("imu_velocity", 2, "trunk velocity x, z, m/s"),
        f8("joint_position", 4, "Q1, Q2 (rad), L1, L2 (m)"),
        f8("joint_velocity", 4, "Q1d, Q2d (rad/s), L1d, L2d (m/s)"),
        f8("deflection", 3, "the fluid sensor's deflection, m"),
        f8("sphere_accel", 3, "the fluid sensor's sphere IMU, m/s^2"),
    )
)
#: one row of the noise of the sensors added for the free mount (their own stream)
EXTRA_NOISE = record_type(
    (
        f8("pitch", doc="trunk IMU pitch, rad"),
        f8("pitch_rate", doc="trunk gyro, rad/s"),
        f8("ankle_angle", 2, "ankle encoders, rad"),
        f8("ankle_velocity", 2, "ankle encoder rates, rad/s"),
        f8("foot_force", 4, "load cells heel 1, toe 1, heel 2, toe 2, N"),
    )
)

#: the fluid sensor's constants (:class:`FluidVelocitySensor`)
FLUID_SENSOR_CONSTANTS = record_type(
    (
        f8("mass_kg", doc="the sphere's mass with its added mass, M = rho V (1 + C_m)"),
        f8("k", doc="spring stiffness per axis, N/m"),
        f8("c", doc="spring damping per axis, N s/m"),
        f8("drag_gain", doc="1/2 rho C_d A, N s^2/m^2"),
        f8("dt", doc="the step the low-pass gain alpha is for, s"),
        f8("alpha", doc="the read-back low-pass gain over dt"),
        f8("filter_time", doc="the read-back low-pass time constant, s"),
        f8("blend_time", doc="the Morison observer's blend time constant, s (0: drag-only read-back)"),
    )
)
#: the fluid sensor's state (x, y, z each)
FLUID_SENSOR_STATE = record_type(
    (
        f8("s", 3, "sphere displacement from its mount, m"),
        f8("sd", 3, "sphere velocity relative to its mount, m/s"),
        f8("ff", 3, "low-passed read-back force k s + c s' + M a_sphere, N"),
        f8("sf", 3, "low-passed measured deflection, m"),
        f8("rate", 3, "rate of the low-passed deflection, m/s"),
        f8("acc", 3, "low-passed sphere IMU, m/s^2"),
        f8("wr", 3, "the Morison observer's flow relative to the sphere, m/s"),
        f8("est", 3, "the estimate: the fluid velocity relative to the trunk, m/s"),
        f8("started", doc="1 once the observer has started"),
    )
)


@jitable
def fluid_sensor_rest(c: NDArray[np.void], st: NDArray[np.void], w: FloatArray) -> None:
    """The sensor (constants ``c[0]``, state ``st[0]``) at rest in the flow ``w`` (3,, m/s,
    relative to its mount): the sphere deflected by its steady drag ``g |w| w`` against the
    springs, the read-back and the observer at that flow (started)."""
    k0, r = c[0], st[0]
    gain = k0["drag_gain"] * math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    r["started"] = 1.0  # the observer starts from this steady state
    for i in range(3):
        force = gain * w[i]
        r["wr"][i] = w[i]
        r["s"][i] = force / k0["k"]
        r["sf"][i] = r["s"][i]
        r["ff"][i] = force
        r["est"][i] = w[i]
        r["sd"][i], r["rate"][i], r["acc"][i] = 0.0, 0.0, 0.0


@jitable
def fluid_sensor_advance(
    c: NDArray[np.void], st: NDArray[np.void], v_trunk: FloatArray, a_trunk: FloatArray,
    flow: FloatArray, deflection_noise: FloatArray, accel_noise: FloatArray, dt: float,
    noise_scale: float,
) -> None:  # fmt: skip
    """Advance the Fig 11 sensor (constants ``c[0]``, state ``st[0]``) over ``dt`` s (semi-implicit
    Euler): ``M s'' = -k s - c s' + 1/2 rho C_d A |w| w + M (a_fluid - a_trunk)``, the
    low-passed read-back and the Morison observer (see :class:`FluidVelocitySensor`). ``v_trunk``,
    ``a_trunk`` (3,): the mount's velocity (m/s) and acceleration (m/s^2), world axes (the planar
    biped's y parts are 0); ``flow`` (6,): the current's velocity (m/s) and acceleration (m/s^2);
    ``deflection_noise`` (3, m) and ``accel_noise`` (3, m/s^2), times ``noise_scale``. A ``dt``
    other than ``c.dt`` (the multi-rate step) gives the low-pass the gain
    ``dt / (filter_time + dt)``, the same first-order filter."""
    k0 = c[0]
    m, k, cd, gain = k0["mass_kg"], k0["k"], k0["c"], k0["drag_gain"]
    alpha = k0["alpha"] if dt == k0["dt"] else dt / (k0["filter_time"] + dt)
    r = st[0]
    s, sd, ff, sf, rate, acc, wr, est = (
        r["s"], r["sd"], r["ff"], r["sf"], r["rate"], r["acc"], r["wr"], r["est"]
    )  # fmt: skip
    w0 = flow[0] - v_trunk[0] - sd[0]
    w1 = flow[1] - v_trunk[1] - sd[1]
    w2 = flow[2] - v_trunk[2] - sd[2]
    g = gain * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    fsq = 0.0
    for i in range(3):
        wi = w0 if i == 0 else (w1 if i == 1 else w2)
        ati = a_trunk[i]
        sdd = (-k * s[i] - cd * sd[i] + g * wi) / m + flow[3 + i] - ati
        sd[i] += dt * sdd
        s[i] += dt * sd[i]
        s_meas = s[i] + deflection_noise[i] * noise_scale
        step_s = alpha * (s_meas - sf[i])
        sf[i] += step_s
        rate[i] = step_s / dt
        # every term through the same low-pass: filter(k s + c s' + M a) = k sf + c sf' + M af
        # (the filter is linear and commutes with d/dt, so the inertial terms cancel as they
        # do in the unfiltered balance; filtering c s' a second time would not)
        acc[i] += alpha * (ati + sdd + accel_noise[i] * noise_scale - acc[i])
        f = k * sf[i] + cd * rate[i] + m * acc[i]
        ff[i] = f
        fsq += f * f
    fn = math.sqrt(fsq)
    scale = 1.0 / math.sqrt(gain * fn) if fn > 0.0 else 0.0
    blend = k0["blend_time"]
    if blend <= 0.0:
        for i in range(3):
            wr[i] = ff[i] * scale
    else:
        # Morison observer: M (dw/dt + a_sphere) = F - g |w| w, blended towards the steady drag
        # inversion w_qs = F / sqrt(g |F|) with time constant `blend` (see FluidVelocitySensor)
        if r["started"] == 0.0:  # the observer starts from the first drag inversion
            for i in range(3):
                wr[i] = ff[i] * scale
            r["started"] = 1.0
        wn = math.sqrt(wr[0] * wr[0] + wr[1] * wr[1] + wr[2] * wr[2])
        for i in range(3):
            w_qs = ff[i] * scale
            dw = (ff[i] - gain * wn * wr[i]) / m - acc[i] + (w_qs - wr[i]) / blend
            wr[i] += dt * dw
    for i in range(3):
        est[i] = wr[i] + rate[i]


class NoiseBank:
    """Scaled Gaussian noise drawn ``block`` rows of ``dtype`` (:data:`NOISE`, :data:`EXTRA_NOISE`)
    at a time, every field ``sigma`` times a standard normal (in field order, C order within).

    :meth:`draw` advances one row and returns its index into :attr:`block_array`; the compiled
    step reads the row itself. ``sigma``: one standard deviation per float of a row.
    """

    def __init__(
        self, sigma: ArrayLike, rng: np.random.Generator, dtype: np.dtype[np.void] = NOISE, block: int = 4096
    ) -> None:
        self.sigma = np.asarray(sigma, dtype=float).reshape(-1)
        if self.sigma.size != dtype.itemsize // 8:
            raise ValueError(
                f"{self.sigma.size} standard deviations for rows of {dtype.itemsize // 8} floats"
            )
        self.rng = rng
        self.block = block
        self.block_array: NDArray[np.void] = np.zeros(block, dtype=dtype)
        self._floats = self.block_array.view(np.float64).reshape(block, self.sigma.size)
        self._k = block

    @classmethod
    def for_sensors(cls, params: Params, rng: np.random.Generator, block: int = 4096) -> NoiseBank:
        """The trunk and leg sensors' noise (:data:`NOISE`) of ``[robot.sensor]``."""
        s = params.robot.sensor
        sigma = (
            [s.imu_accel_noise] * 3 + [s.imu_velocity_noise] * 2 + [s.leg_angle_noise] * 2
            + [s.leg_length_noise] * 2 + [s.joint_velocity_noise] * 4 + [s.deflection_noise] * 3
            + [s.sphere_accel_noise] * 3
        )  # fmt: skip
        return cls(sigma, rng, NOISE, block)

    @classmethod
    def for_extra_sensors(cls, params: Params, rng: np.random.Generator, block: int = 1024) -> NoiseBank:
        """The pitch IMU's, ankle encoders' and load cells' noise (:data:`EXTRA_NOISE`)."""
        s = params.robot.sensor
        sigma = (
            [s.pitch_noise, s.pitch_rate_noise] + [s.ankle_angle_noise] * 2 + [s.joint_velocity_noise] * 2
            + [s.load_cell_noise] * 4
        )  # fmt: skip
        return cls(sigma, rng, EXTRA_NOISE, block)

    def draw(self) -> int:
        """Advance one row; returns its index in :attr:`block_array` (valid until the next draw)."""
        k = self.peek()
        self._k = k + 1
        return k

    def peek(self) -> int:
        """The index the next :meth:`draw` returns, without advancing (a used-up block is drawn
        anew first, as :meth:`draw` would: the same numbers in the same order)."""
        if self._k >= self.block:
            buf = self._floats
            buf[:] = self.rng.standard_normal(buf.shape) * self.sigma
            self._k = 0
        return self._k

    def next(self) -> NDArray[np.void]:
        """The next row (a view)."""
        return self.block_array[self.draw() : self._k]


class FluidVelocitySensor:
    """The mechanical fluid-velocity sensor of Fig 11: a sphere on springs, read back through its drag.

    Physics (integrated alongside MuJoCo, semi-implicit Euler at the simulator's ``dt``): a
    neutrally buoyant sphere of diameter ``d`` (mass ``m = rho V``, added mass ``C_m rho V``,
    ``M = m + C_m rho V``) hangs on springs (stiffness ``k``, damping ``c`` per axis) from a mount
    on the trunk. Its displacement ``s`` relative to the mount obeys, with the fluid velocity
    relative to the sphere ``w = v_fluid - (v_trunk + s')``,

        M s'' = -k s - c s' + 1/2 rho C_d A |w| w + M (a_fluid - a_trunk)

    (the last term: Morison inertia ``(rho V + m') a_fluid`` and the mount's acceleration).

    Read-back, as the real sensor (spring forces from the platform's deformation, sphere
    acceleration from its IMU): ``F = k s_meas + c s'_est + M a_sphere_meas`` (``s'_est``: the
    derivative of the low-passed deflection), low-pass filtered (time
    constant ``fluid_filter_time``), then ``w_hat = F / sqrt(1/2 rho C_d A |F|)`` (for one axis:
    ``sign(F) sqrt(2 |F| / (rho C_d A))``), plus the sphere's rate relative to its mount (the
    derivative of the low-passed deflection) to give the fluid velocity relative to the trunk, the
    quantity of Eq 17.

    In an accelerating flow the measured force also holds the Morison inertia term
    ``M a_fluid`` (``M = rho V (1 + C_m)``), which a drag-only inversion reads as drag: with the
    paper's pushes (-0.15 m/s rising in 0.3 s) it reads -0.57 m/s. The read-back therefore runs a
    Morison observer of the flow relative to the sphere, ``M (dw/dt + a_sphere) = F - g |w| w``
    (``g = 1/2 rho C_d A``; ``a_sphere`` from the sphere's IMU), blended towards the steady drag
    inversion with time constant ``morison_blend_time`` (which also removes the observer's drift
    in still water, where the drag term no longer restores it). ``morison_blend_time = 0`` gives
    the drag-only read-back.
    """

    def __init__(self, params: Params, dt: float) -> None:
        s = params.robot.sensor
        rho = params.fluid.density
        r = 0.5 * s.sphere_diameter
        volume = 4.0 / 3.0 * math.pi * r**3
        #: the constants (:data:`FLUID_SENSOR_CONSTANTS`) and the state (:data:`FLUID_SENSOR_STATE`),
        #: records the compiled simulator step advances in place
        self.constants = new_record(
            FLUID_SENSOR_CONSTANTS,
            {
                "mass_kg": rho * volume * (1.0 + s.sphere_added_mass_coefficient),
                "drag_gain": 0.5 * rho * s.sphere_drag_coefficient * math.pi * r * r,
                "k": s.spring_stiffness,
                "c": s.spring_damping,
                "dt": dt,
                "alpha": dt / (s.fluid_filter_time + dt),
                "filter_time": s.fluid_filter_time,
                "blend_time": s.morison_blend_time,
            },
        )
        self.state = new_record(FLUID_SENSOR_STATE)
        self.dt = dt

    def _field(self, name: str) -> FloatArray:
        out: FloatArray = self.state[0][name].copy()
        return out

    @property
    def mass_kg(self) -> float:
        return float(self.constants[0]["mass_kg"])

    @property
    def drag_gain(self) -> float:
        return float(self.constants[0]["drag_gain"])

    @property
    def s(self) -> FloatArray:
        """Sphere displacement from its mount, m (a copy)."""
        return self._field("s")

    @property
    def sd(self) -> FloatArray:
        """Sphere velocity relative to its mount, m/s (a copy)."""
        return self._field("sd")

    @property
    def force_filtered(self) -> FloatArray:
        """Low-passed read-back force ``k s + c s' + M a_sphere``, N (a copy)."""
        return self._field("ff")

    @property
    def estimate(self) -> FloatArray:
        """Fluid velocity relative to the trunk, m/s (a copy)."""
        return self._field("est")

    def reset(self, relative_velocity: ArrayLike | None = None) -> None:
        """Rest state; with ``relative_velocity`` (3,), the steady state in that flow
        (:func:`fluid_sensor_rest`)."""
        self.state[:] = np.zeros(1, dtype=FLUID_SENSOR_STATE)
        if relative_velocity is None:
            return
        fluid_sensor_rest(self.constants, self.state, np.asarray(relative_velocity, dtype=float).reshape(3))

    def step(
        self, v_trunk_x: float, v_trunk_z: float, a_trunk_x: float, a_trunk_z: float,
        v_fluid: ArrayLike, a_fluid: ArrayLike, noise: ArrayLike, dt: float | None = None,
        noise_scale: float = 1.0, v_trunk_y: float = 0.0, a_trunk_y: float = 0.0,
    ) -> FloatArray:  # fmt: skip
        """Advance over ``dt`` (default: the constructor's) with the trunk's x, z (and, in 3-D,
        y) velocity and acceleration, the current's velocity and acceleration (3 each) and
        ``noise`` (3 deflection then 3 acceleration noises): :func:`fluid_sensor_advance`.
        Returns the estimate."""
        flow = np.concatenate([np.ravel(v_fluid), np.ravel(a_fluid)]).astype(float)
        nz = np.asarray(noise, dtype=float).reshape(6)
        h = self.dt if dt is None else float(dt)
        v = np.array([v_trunk_x, v_trunk_y, v_trunk_z], dtype=float)
        a = np.array([a_trunk_x, a_trunk_y, a_trunk_z], dtype=float)
        fluid_sensor_advance(self.constants, self.state, v, a, flow, nz[:3], nz[3:], h, float(noise_scale))
        return self.estimate
