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
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import Params

FloatArray = NDArray[np.float64]

#: Noise channels, in column order of :class:`NoiseBank`.
NOISE_CHANNELS: tuple[str, ...] = (
    "imu_accel_x",
    "imu_accel_y",
    "imu_accel_z",
    "imu_velocity_x",
    "imu_velocity_z",
    "leg_angle_1",
    "leg_angle_2",
    "leg_length_1",
    "leg_length_2",
    "joint_velocity_Q1",
    "joint_velocity_Q2",
    "joint_velocity_L1",
    "joint_velocity_L2",
    "deflection_x",
    "deflection_y",
    "deflection_z",
    "sphere_accel_x",
    "sphere_accel_y",
    "sphere_accel_z",
)

#: Columns of the fluid sensor's noises (3 deflection, 3 sphere acceleration) in a noise row.
SENSOR_NOISE_SLICE = slice(13, 19)

#: Rows of :attr:`FluidVelocitySensor.state`: sphere displacement from its mount (m), its rate
#: (m/s), the low-passed read-back force (N), the low-passed deflection (m), the rate of the
#: low-passed deflection (m/s), the low-passed sphere IMU (m/s^2), the Morison observer's flow
#: relative to the sphere (m/s), the estimate (m/s).
SENSOR_STATE_ROWS: tuple[str, ...] = ("s", "sd", "ff", "sf", "rate", "acc", "wr", "est")


class NoiseBank:
    """Scaled Gaussian noise drawn ``block`` samples at a time; :meth:`next` returns one row (a view).

    :meth:`draw` advances one row and returns its index into :attr:`block_array` without making
    a view; :attr:`sensor_rows` holds the same block's last six channels (the fluid sensor's) as
    Python floats, so the per-step sensor update touches no numpy scalar.
    """

    def __init__(self, params: Params, rng: np.random.Generator, block: int = 4096) -> None:
        s = params.robot.sensor
        self.sigma = np.array(
            [s.imu_accel_noise] * 3
            + [s.imu_velocity_noise] * 2
            + [s.leg_angle_noise] * 2
            + [s.leg_length_noise] * 2
            + [s.joint_velocity_noise] * 4
            + [s.deflection_noise] * 3
            + [s.sphere_accel_noise] * 3
        )
        self.rng = rng
        self.block = block
        self.block_array: FloatArray = np.empty((block, self.sigma.size))
        self.sensor_rows: list[list[float]] = []
        self._k = block

    def draw(self) -> int:
        """Advance one row; returns its index in :attr:`block_array` (valid until the next draw)."""
        k = self.peek()
        self._k = k + 1
        return k

    def peek(self) -> int:
        """The index the next :meth:`draw` returns, without advancing (a used-up block is drawn
        anew first, as :meth:`draw` would: the same numbers in the same order)."""
        if self._k >= self.block:
            buf = self.block_array
            self.rng.standard_normal(out=buf)
            buf *= self.sigma
            self.sensor_rows = buf[:, SENSOR_NOISE_SLICE].tolist()
            self._k = 0
        return self._k

    def next(self) -> FloatArray:
        row: FloatArray = self.block_array[self.draw()]
        return row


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
        self.mass_kg = rho * volume * (1.0 + s.sphere_added_mass_coefficient)
        self.drag_gain = 0.5 * rho * s.sphere_drag_coefficient * math.pi * r * r  # N s^2/m^2
        self.k = s.spring_stiffness
        self.c = s.spring_damping
        self.dt = dt
        self.filter_time = s.fluid_filter_time
        self.alpha = dt / (s.fluid_filter_time + dt)
        self.blend_time = s.morison_blend_time
        #: the state (x, y, z per row, rows :data:`SENSOR_STATE_ROWS`; row 8 holds the observer's
        #: started flag in its first element): one array, which the compiled simulator step
        #: (:func:`aquawalk.sim.step_kernel.sensor_advance`) advances in place as well
        self.state: FloatArray = np.zeros((len(SENSOR_STATE_ROWS) + 1, 3))

    # read-only copies of the state (m, m/s, N, m/s^2)
    @property
    def s(self) -> FloatArray:
        """Sphere displacement from its mount, m (a copy)."""
        out: FloatArray = self.state[0].copy()
        return out

    @property
    def sd(self) -> FloatArray:
        """Sphere velocity relative to its mount, m/s (a copy)."""
        out: FloatArray = self.state[1].copy()
        return out

    @property
    def force_filtered(self) -> FloatArray:
        """Low-passed read-back force ``k s + c s' + M a_sphere``, N (a copy)."""
        out: FloatArray = self.state[2].copy()
        return out

    @property
    def deflection_filtered(self) -> FloatArray:
        """Low-passed measured deflection, m (a copy)."""
        out: FloatArray = self.state[3].copy()
        return out

    @property
    def deflection_rate(self) -> FloatArray:
        """Rate of the low-passed deflection, m/s (a copy)."""
        out: FloatArray = self.state[4].copy()
        return out

    @property
    def accel_filtered(self) -> FloatArray:
        """Low-passed sphere IMU, m/s^2 (a copy)."""
        out: FloatArray = self.state[5].copy()
        return out

    @property
    def relative_flow(self) -> FloatArray:
        """Morison observer's flow relative to the sphere, m/s (a copy)."""
        out: FloatArray = self.state[6].copy()
        return out

    @property
    def estimate(self) -> FloatArray:
        """Fluid velocity relative to the trunk, m/s (a copy)."""
        out: FloatArray = self.state[7].copy()
        return out

    def estimate_floats(self) -> tuple[float, float, float]:
        """The estimate as plain floats (m/s), no allocation of an array."""
        e = self.state[7].tolist()
        return e[0], e[1], e[2]

    def reset(self, relative_velocity: ArrayLike | None = None) -> None:
        """Rest state; with ``relative_velocity`` (3,), the steady state in that flow."""
        st = self.state
        st[:] = 0.0
        if relative_velocity is None:
            return
        st[8, 0] = 1.0  # the observer starts from this steady state
        w = np.asarray(relative_velocity, dtype=float).reshape(3)
        force = self.drag_gain * float(np.linalg.norm(w)) * w
        st[6] = w  # wr
        st[0] = force / self.k  # s
        st[3] = st[0]  # sf
        st[2] = force  # ff
        st[7] = w  # est

    def step(
        self,
        v_trunk_x: float,
        v_trunk_z: float,
        a_trunk_x: float,
        a_trunk_z: float,
        v_fluid: ArrayLike,
        a_fluid: ArrayLike,
        noise: ArrayLike,
    ) -> FloatArray:
        """Advance one ``dt``; ``noise`` = 3 deflection then 3 acceleration noises. Returns the estimate."""
        self.advance(
            float(v_trunk_x),
            float(v_trunk_z),
            float(a_trunk_x),
            float(a_trunk_z),
            np.asarray(v_fluid, dtype=float).reshape(3).tolist(),
            np.asarray(a_fluid, dtype=float).reshape(3).tolist(),
            np.asarray(noise, dtype=float).reshape(6).tolist(),
            self.dt,
        )
        out: FloatArray = self.state[7].copy()
        return out

    def advance(
        self,
        v_trunk_x: float,
        v_trunk_z: float,
        a_trunk_x: float,
        a_trunk_z: float,
        v_fluid: Sequence[float],
        a_fluid: Sequence[float],
        noise: Sequence[float],
        dt: float,
        noise_scale: float = 1.0,
    ) -> None:
        """:meth:`step` on plain floats over ``dt`` s (no allocation of arrays), noise times ``noise_scale``.

        The simulator's fast path; ``v_fluid``, ``a_fluid`` (3 each) and ``noise`` (6) are
        sequences of floats. ``dt`` other than the constructor's (the multi-rate option of
        :meth:`aquawalk.sim.Simulator.step`) changes the filter's discrete gain to
        ``dt / (fluid_filter_time + dt)``, the same first-order low-pass.
        """
        m, k, c, gain = self.mass_kg, self.k, self.c, self.drag_gain
        alpha = self.alpha if dt == self.dt else dt / (self.filter_time + dt)
        state = self.state.tolist()
        s, sd, ff, sf, rate, acc, wr, est, flags = state
        w0 = v_fluid[0] - v_trunk_x - sd[0]
        w1 = v_fluid[1] - sd[1]
        w2 = v_fluid[2] - v_trunk_z - sd[2]
        w = (w0, w1, w2)
        g = gain * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        at = (a_trunk_x, 0.0, a_trunk_z)
        fsq = 0.0
        for i in range(3):
            sdd = (-k * s[i] - c * sd[i] + g * w[i]) / m + a_fluid[i] - at[i]
            sd[i] += dt * sdd
            s[i] += dt * sd[i]
            s_meas = s[i] + noise[i] * noise_scale
            step_s = alpha * (s_meas - sf[i])
            sf[i] += step_s
            rate[i] = step_s / dt
            # every term through the same low-pass: filter(k s + c s' + M a) = k sf + c sf' + M af
            # (the filter is linear and commutes with d/dt, so the inertial terms cancel as they
            # do in the unfiltered balance; filtering c s' a second time would not)
            acc[i] += alpha * (at[i] + sdd + noise[3 + i] * noise_scale - acc[i])
            f = k * sf[i] + c * rate[i] + m * acc[i]
            ff[i] = f
            fsq += f * f
        fn = math.sqrt(fsq)
        scale = 1.0 / math.sqrt(gain * fn) if fn > 0.0 else 0.0
        blend = self.blend_time
        if blend <= 0.0:
            for i in range(3):
                wr[i] = ff[i] * scale
        else:
            # Morison observer: M (dw/dt + a_sphere) = F - g |w| w, blended towards the steady
            # drag inversion w_qs = F / sqrt(g |F|) with time constant `blend` (see the docstring)
            if flags[0] == 0.0:  # the observer starts from the first drag inversion
                for i in range(3):
                    wr[i] = ff[i] * scale
                flags[0] = 1.0
            wn = math.sqrt(wr[0] * wr[0] + wr[1] * wr[1] + wr[2] * wr[2])
            for i in range(3):
                w_qs = ff[i] * scale
                dw = (ff[i] - gain * wn * wr[i]) / m - acc[i] + (w_qs - wr[i]) / blend
                wr[i] += dt * dw
        for i in range(3):
            est[i] = wr[i] + rate[i]
        self.state[:] = state
