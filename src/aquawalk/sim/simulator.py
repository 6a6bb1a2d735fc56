"""The simulator: the MuJoCo twin stepped with valve commands, returning sensor readings.

A controller sees only :class:`~aquawalk.interface.Readings` (what the prototype's sensors give,
with noise); the :meth:`Simulator.truth` and :attr:`Simulator.log` are for logging and
evaluation. Order of the four actuators everywhere: ``Q1, Q2, L1, L2``
(:data:`aquawalk.interface.ACTUATOR_NAMES`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, SimulationError
from ..interface import Readings
from ..native import Frame
from ..params import Params
from ..robot import actuator_constants, check_robot, mass_properties, standing_leg_length
from ._buffers import bool_view, float_view
from .current import CurrentField
from .hydrodynamics import make_fluid_forces
from .log import LOG_COLUMNS, SimLog
from .model import JOINT_NAMES, actuator_names, compile_model, joint_names
from .sensors import FluidVelocitySensor, NoiseBank
from .thrusters import ThrusterBank, thrusters_enabled
from .truth import Truth
from .upstream import UpstreamFlowSensor

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Keys accepted by :meth:`Simulator.reset`: joint positions and ``<name>d`` velocities.
STATE_KEYS: tuple[str, ...] = JOINT_NAMES + tuple(f"{n}d" for n in JOINT_NAMES)

#: Trunk excursion (m) and speed (m/s) beyond which the run is declared diverged.
DIVERGENCE_POSITION_M = 100.0
DIVERGENCE_SPEED_MPS = 50.0


def _check_substeps(substeps: object) -> None:
    if not (isinstance(substeps, int) and not isinstance(substeps, bool) and substeps >= 1):
        raise ParameterError("substeps", substeps, "must be an integer >= 1")


class Simulator:
    """The robot in water: ``reset()``, then ``step(valve_command)`` -> :class:`Readings`.

    ``params``: the true robot and water. ``seed``: sensor noise. ``dt``: MuJoCo time step, s.
    ``n_steps``: log capacity (grown in chunks if exceeded). ``log_every``: log one step in that
    many (0: no log). ``copy_readings``: return a fresh :class:`Readings` each step (default);
    with ``False`` the same object is overwritten in place by every step (faster; the compiled
    step writes its arrays at the step, the Python step at their first read).
    ``locked``: joints held by constraints (for checks), see :func:`compile_model`.
    ``compiled``: run :meth:`step` as one compiled call (:mod:`.step_kernel`, numba; the same
    numbers as the Python step, its oracle); ``None`` (the default) follows ``[control] compiled``.
    """

    def __init__(
        self,
        params: Params,
        seed: int = 0,
        dt: float = 0.001,
        n_steps: int = 10_000,
        *,
        log_every: int = 1,
        copy_readings: bool = True,
        locked: Mapping[str, float] | None = None,
        compiled: bool | None = None,
    ) -> None:
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 1e-5 <= dt <= 0.01):
            raise ParameterError("dt", dt, "must be in [1e-05, 0.01] s")
        if not (isinstance(n_steps, int) and n_steps >= 1):
            raise ParameterError("n_steps", n_steps, "must be an integer >= 1")
        if not (isinstance(log_every, int) and log_every >= 0):
            raise ParameterError("log_every", log_every, "must be an integer >= 0")
        check_robot(params)
        self.params = params
        self.dt = float(dt)
        self.model = compile_model(params, locked=locked)
        self.model.opt.timestep = self.dt
        self.data = mujoco.MjData(self.model)
        self.rng = np.random.default_rng(seed)
        self._seed = seed
        self.current = CurrentField(params.current)
        self.fluid = make_fluid_forces(params, self.model)
        #: ``robot.mount``; the model's joints (qpos order) and actuators (ctrl order)
        self.mount = params.robot.mount
        self.joint_names = joint_names(params)
        self.actuator_names = actuator_names(params)
        self.state_keys = self.joint_names + tuple(f"{n}d" for n in self.joint_names)
        self._jid = {n: k for k, n in enumerate(self.joint_names)}
        self._foot_bodies = tuple(
            int(
                self.model.geom_bodyid[
                    mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f"leg{i}_heel")
                ]
            )
            for i in (1, 2)
        )
        self._floor = int(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "floor"))
        self._trunk = int(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "trunk"))
        self._trunk_root = int(self.model.body_rootid[self._trunk])
        self._f6 = np.zeros(6)
        self._f6_view = float_view(self._f6)
        self._geom_body: list[int] = self.model.geom_bodyid.tolist()
        self.sensor = FluidVelocitySensor(params, self.dt)
        # its own generator (seeded from the run's seed, stream 2), so the other sensors' noise is unchanged
        self.upstream = UpstreamFlowSensor(params, self.current, np.random.default_rng([seed, 2]))
        self.noise = NoiseBank(params, self.rng)
        # the pitch IMU, ankle encoders and load cells draw from their own stream, so that adding
        # them left the boom mount's noise (and its results) as they were
        sp = params.robot.sensor
        self._extra_rng = np.random.default_rng([seed, 1])
        self._extra_sigma = np.array(
            [sp.pitch_noise, sp.pitch_rate_noise]
            + [sp.ankle_angle_noise] * 2
            + [sp.joint_velocity_noise] * 2
            + [sp.load_cell_noise] * 4
        )
        self._extra_noise = np.zeros((1024, self._extra_sigma.size))
        self._extra_k = self._extra_noise.shape[0]
        self.copy_readings = copy_readings
        self.log_every = log_every
        self.log = SimLog(n_steps // max(log_every, 1) + 2 if log_every else 1)
        self.actuators = actuator_constants(params)
        self._contact_threshold = params.robot.sensor.contact_threshold
        m = self.model
        for k, name in enumerate(self.joint_names):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            assert m.jnt_qposadr[jid] == k and m.jnt_dofadr[jid] == k, "joint layout changed"
        sd = self.data.sensordata
        adr = int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "imu_accel")])
        # the free mount appends pitch (1), gyro (3) and the ankles' position, velocity, torque (6)
        assert adr == 0 and sd.size == 3 + 4 * 4 + (10 if self.mount == "free" else 0)
        self._sd = sd
        self._sd_accel = sd[0:3]
        self._sd_pos = sd[3:7]
        self._sd_vel = sd[7:11]
        self._sd_force = sd[11:15]
        self._sd_touch = sd[15:19]
        self._sd_tail = sd[3:19]
        self._qpos = self.data.qpos
        self._qvel = self.data.qvel
        self._qacc = self.data.qacc
        # the four cylinders (thrusters, when enabled, follow them: sim/thrusters.py)
        # (the free mount's two ankles come after the cylinders, before any thruster)
        n_valves = len(self.actuator_names)
        self._ctrl = self.data.ctrl[:n_valves]
        self._act = self.data.act[:n_valves]
        self.thrusters = ThrusterBank(params, self.model, self.data) if thrusters_enabled(params) else None
        self._warning_number = self.data.warning.number  # a view into MjData
        assert np.shares_memory(self._warning_number, self.data.warning.number)
        self._vf = np.zeros(3)
        self._af = np.zeros(3)
        self._current_floats = (0.0,) * 6
        self._readings = Readings.empty()
        r = self._readings
        # memoryviews of the readings' own arrays: element writes of plain floats, no temporaries
        lay = r.layout
        self._r_values = vals = r.storage()
        self._r_t = lay["t"].index
        self._r_up_t, self._r_up_v = lay["upstream_time"].index, lay["upstream_velocity"].index
        self._mv_accel = float_view(vals[lay["imu_accel"].index])
        self._mv_velocity = float_view(vals[lay["imu_velocity"].index])
        self._mv_position = float_view(vals[lay["joint_position"].index])
        self._mv_joint_velocity = float_view(vals[lay["joint_velocity"].index])
        self._mv_contacts = bool_view(vals[lay["contacts"].index])
        self._mv_fluid = float_view(vals[lay["fluid_velocity"].index])
        self._r_pitch, self._r_pitch_rate = lay["pitch"].index, lay["pitch_rate"].index
        self._mv_ankle = float_view(vals[lay["ankle_angle"].index])
        self._mv_ankle_rate = float_view(vals[lay["ankle_velocity"].index])
        self._mv_load = float_view(vals[lay["foot_force"].index])
        self._fill = self._fill_readings  # bound once
        self._noise_k = 0
        assert (
            int(mujoco.mjtWarning.mjWARN_BADQPOS),
            int(mujoco.mjtWarning.mjWARN_BADQVEL),
            int(mujoco.mjtWarning.mjWARN_BADQACC),
        ) == (3, 4, 5)
        self._step_count = 0
        self._refresh = self._fill_readings  # the readings' lazy fill (see step)
        if compiled is None:
            compiled = bool(params.control.compiled)
        self.compiled = bool(compiled)
        if self.compiled:
            self._setup_kernel()
        self.reset()

    # ------------------------------------------------------------------ state set-up
    def standing_state(self) -> dict[str, float]:
        """The default pose: both feet flat under the hips, trunk at ``body.com_height``, at rest."""
        lo = standing_leg_length(self.params)
        state = dict.fromkeys(self.state_keys, 0.0)
        state.update(z=self.params.body.com_height, L1=lo, L2=lo)
        return state

    def holding_command(self) -> FloatArray:
        """Valve commands (Q1, Q2, L1, L2) holding the standing pose statically (spool = this).

        Each leg cylinder carries half the net weight of trunk, boom and both barrels:
        ``u = F / (P_s A)`` at zero speed; the hips carry nothing (0).
        """
        mp = mass_properties(self.params)
        g = self.params.fluid.gravity
        lam_leg = self.params.robot.leg.buoyancy_factor
        above = (
            mp.trunk_mass_kg * self.params.body.buoyancy_factor
            + mp.boom_mass_kg * self.params.robot.boom.buoyancy_factor
            + 2.0 * mp.upper_leg_mass_kg * lam_leg
        ) * g
        u_leg = 0.5 * above / self.actuators["L1"].max_force_n
        return np.array([0.0, 0.0, u_leg, u_leg] + [0.0] * (len(self.actuator_names) - 4))

    def reset(self, q_init: Mapping[str, float] | None = None, *, hold: bool = True) -> Readings:
        """Reset to the standing pose, overridden by ``q_init`` (keys :data:`STATE_KEYS`).

        ``hold``: start the spools at :meth:`holding_command` (else at 0). The current is
        reset to t = 0, the sensor sphere to its steady state in the current at t = 0.
        """
        state = self.standing_state()
        if q_init is not None:
            for key, value in q_init.items():
                if key not in state:
                    raise ParameterError(
                        f"q_init.{key}", value, f"unknown key (known: {', '.join(self.state_keys)})"
                    )
                if not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ParameterError(f"q_init.{key}", value, "must be a finite number")
                state[key] = float(value)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self._extra_rng = np.random.default_rng([self._seed, 1])
        self._extra_k = self._extra_noise.shape[0]
        for k, name in enumerate(self.joint_names):
            d.qpos[k] = state[name]
            d.qvel[k] = state[name + "d"]
        if hold:
            self._act[:] = self.holding_command()
            self._ctrl[:] = self._act
        self.fluid.external_trunk_force[:] = 0.0
        self._set_current(0.0)
        mujoco.mj_forward(m, d)
        rel = self._vf.copy()
        rel[0] -= d.qvel[0]
        rel[2] -= d.qvel[1]
        self.sensor.reset(rel)
        self.upstream.reset()
        self._step_count = 0
        self.log.clear()
        self._noise_k = self.noise.draw()
        self._fill_readings()
        if self.log_every:
            self._log_row()
        return self._readings.copy() if self.copy_readings else self._readings

    # ------------------------------------------------------------------ stepping
    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_external_force(self, force_n: ArrayLike) -> None:
        """A force (N, world x, y, z) on the trunk's centre of mass, held until changed (tow, push)."""
        f = np.asarray(force_n, dtype=float).reshape(3)
        if not np.all(np.isfinite(f)):
            raise ParameterError("external_force", f.tolist(), "must be finite")
        self.fluid.external_trunk_force[:] = f

    def _set_current(self, t: float) -> tuple[float, float, float, float, float, float]:
        """Evaluate the current at ``t`` into ``_vf``/``_af`` (element writes); returns the floats."""
        cur = self.current.at(t)
        if cur != self._current_floats:
            self._current_floats = cur
            vf, af = self._vf, self._af
            vf[0], vf[1], vf[2], af[0], af[1], af[2] = cur
        return cur

    def step(self, valve_command: ArrayLike, substeps: int = 1) -> Readings:
        """Advance ``substeps`` steps of ``dt`` with valve commands ``(Q1, Q2, L1, L2)`` in [-1, 1] (clipped).

        ``substeps = 1`` (the default): one step; the hydrodynamic forces are evaluated from the
        state at its start, the fluid sensor advances one ``dt``.

        ``substeps = n > 1``, the multi-rate option (docs/simulation.md, "Multi-rate stepping"):
        the hydrodynamic forces (and the current) are evaluated once from the state at the start
        and held over the ``n`` steps (explicit zero-order hold, ``mujoco.mj_step(..., nstep=n)``;
        the valve command is held as well, as a controller running every ``n dt`` holds it); the
        fluid sensor's ODE advances once over ``n dt`` with the trunk's mean acceleration over the
        call and its measurement noise scaled by ``1/sqrt(n)`` (the average of ``n`` samples, so
        that its low-passed reading keeps the noise of ``n`` single steps). Readings, the
        divergence check and the log row are taken at the end of the call (a log row when the
        call crosses a multiple of ``log_every``).
        """
        if type(substeps) is not int or substeps < 1:  # (a bool is not an int here)
            _check_substeps(substeps)
        d = self.data
        ctrl = self._ctrl
        try:
            ctrl[:] = valve_command
        except (ValueError, TypeError) as err:
            raise ParameterError(
                "valve_command",
                valve_command,
                f"must be {len(self.actuator_names)} numbers ({', '.join(self.actuator_names)})",
            ) from err
        if not math.isfinite(sum(ctrl.tolist())):
            raise ParameterError(
                "valve_command",
                ctrl.tolist(),
                f"must be {len(self.actuator_names)} finite numbers in [-1, 1]",
            )
        t0 = d.time
        cur = self._current_floats if self.current.is_constant else self._set_current(t0)
        if self.compiled:
            return self._step_compiled(t0, cur, substeps)
        qpos0 = self._qpos.tolist()
        qvel0 = self._qvel.tolist()
        self.fluid.apply_state(d, qpos0, qvel0, cur[0], cur[2], cur[3], cur[5])
        act0 = self._act.tolist()
        if substeps == 1:
            mujoco.mj_step(self.model, d)
        else:
            mujoco.mj_step(self.model, d, substeps)
        before = self._step_count
        self._step_count = before + substeps
        qp = self._qpos.tolist()
        qv = self._qvel.tolist()
        x, z, xd, zd = qp[0], qp[1], qv[0], qv[1]
        wn = self._warning_number.tolist()
        bad = wn[3] + wn[4] + wn[5]  # mjWARN_BADQPOS, BADQVEL, BADQACC
        if (
            bad
            or not math.isfinite(x + z + xd + zd)
            or abs(x) > DIVERGENCE_POSITION_M
            or abs(z) > DIVERGENCE_POSITION_M
            or abs(xd) + abs(zd) > DIVERGENCE_SPEED_MPS
        ):
            raise self._diverged(t0, qpos0, qvel0, act0, cur, substeps)
        k = self.noise.draw()
        self._noise_k = k
        nz = self.noise.sensor_rows[k]
        if substeps == 1:
            qa = self._qacc.tolist()
            self.sensor.advance(xd, zd, qa[0], qa[1], cur[0:3], cur[3:6], nz, self.dt)
        else:
            h = substeps * self.dt
            self.sensor.advance(
                xd,
                zd,
                (xd - qvel0[0]) / h,
                (zd - qvel0[1]) / h,
                cur[0:3],
                cur[3:6],
                nz,
                h,
                1.0 / math.sqrt(substeps),
            )
        r = self._readings
        r.mark_stale(self._fill)
        every = self.log_every
        if every and before // every != self._step_count // every:
            self._log_row()
        return r.copy() if self.copy_readings else r

    def _diverged(
        self,
        t0: float,
        qpos0: list[float],
        qvel0: list[float],
        act0: list[float],
        cur: tuple[float, ...],
        substeps: int,
    ) -> SimulationError:
        return SimulationError(
            "simulation diverged (MuJoCo reported a bad state, NaN, or the trunk left "
            f"|x|, |z| <= {DIVERGENCE_POSITION_M} m, |v| <= {DIVERGENCE_SPEED_MPS} m/s)",
            float(t0),
            {
                "joint_names": list(self.joint_names),
                "qpos_before": qpos0,
                "qvel_before": qvel0,
                "spool_before": act0,
                "valve_command": self._ctrl.tolist(),
                "current_velocity": list(cur[0:3]),
                "substeps": substeps,
                "mujoco_warnings": self.warnings(),
            },
        )

    # ------------------------------------------------------------------ the compiled step
    def _setup_kernel(self) -> None:
        """The arrays of :func:`.step_kernel.sim_step` (constants, views of MjData and of the
        readings), and its machine code compiled or loaded now (a first step must not wait)."""
        from . import step_kernel as K

        m, d = self.model, self.data
        fl = self.fluid
        sensor = self.sensor
        p = np.zeros(K.P_SIZE)
        p[K.P_UPPER_COM], p[K.P_LOWER_COM] = fl.upper_com_m, fl.lower_com_m
        p[K.P_PITCH_LINEAR] = getattr(fl, "pitch_linear", 0.0)
        p[K.P_PITCH_QUADRATIC] = getattr(fl, "pitch_quadratic", 0.0)
        p[K.P_SENSOR_MASS], p[K.P_SENSOR_K], p[K.P_SENSOR_C] = sensor.mass_kg, sensor.k, sensor.c
        p[K.P_SENSOR_GAIN], p[K.P_SENSOR_ALPHA], p[K.P_SENSOR_DT] = sensor.drag_gain, sensor.alpha, sensor.dt
        p[K.P_SENSOR_FILTER], p[K.P_SENSOR_BLEND] = sensor.filter_time, sensor.blend_time
        p[K.P_DT], p[K.P_CONTACT_THRESHOLD] = self.dt, self._contact_threshold
        p[K.P_DIVERGENCE_POSITION], p[K.P_DIVERGENCE_SPEED] = DIVERGENCE_POSITION_M, DIVERGENCE_SPEED_MPS
        self._k_p = p

        def bid(name: str) -> int:
            return int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name))

        names = ("trunk", "boom", "leg1_upper", "leg1_lower", "leg2_upper", "leg2_lower")
        self._k_bodies = np.array([bid(n) for n in names], dtype=np.int64)
        self._k_coef_src: tuple[float, ...] | None = None
        self._k_coef = np.zeros(20)
        # the trunk's hydrodynamic force (x, z) and pitch moment: the fluid's trunk_force is a view
        self._k_trunk = np.zeros(3)
        self._k_trunk[:2] = fl.trunk_force
        fl.trunk_force = self._k_trunk[:2]
        self._k_saved = np.zeros((3, max(m.nv, m.nq, self._act.size)))
        self._k_v6 = np.zeros(6)
        self._k_scalars = np.zeros(2)
        self._k_ptrs = (int(m._address), int(d._address))
        self._k_free = self.mount == "free"
        lay = self._readings.layout
        vals = self._r_values
        self._k_readings = tuple(
            vals[lay[name].index]
            for name in (
                "imu_accel", "imu_velocity", "joint_position", "joint_velocity", "contacts",
                "fluid_velocity", "ankle_angle", "ankle_velocity", "foot_force",
            )
        )  # fmt: skip
        self._refresh = self._refresh_compiled
        self._k_calls = np.zeros(3, dtype=np.int64)
        self._k_ok = K.OK
        self._k_args = self._kernel_args()
        kern = K.sim_step
        prepare = getattr(kern, "prepare", None)
        if prepare is not None:  # None: the kernel was replaced by its Python source (tests)
            self._k_calls[0] = 1
            prepare(*self._k_args)
            kern = kern.machine()  # type: ignore[attr-defined]
        self._kernel = kern

    def _kernel_args(self) -> tuple[Any, ...]:
        """The kernel's arguments (arrays whose contents change, not the arrays themselves, except
        the extra sensors' noise block and the fluid's coefficients: then they are built anew),
        most of them in one frame (:class:`aquawalk.native.Frame`)."""
        d = self.data
        fl = self.fluid
        if fl._coef is not self._k_coef_src:  # the fluid's coefficients were assigned anew
            self._k_coef[:] = fl._coef
            self._k_coef_src = fl._coef
        self._k_extra_src = self._extra_noise
        from .step_kernel import STEP_FRAME

        items = (
            *self._k_ptrs, self._k_calls, self._k_p, self._k_coef, self._k_bodies,
            self._vf, self._af, fl.external_trunk_force,
            self._qpos, self._qvel, self._qacc, self._act, d.xfrc_applied, d.xmat,
            self._sd, self._k_trunk, self._k_saved, self._k_v6,
            self.sensor.state, self.noise.block_array, self._extra_noise,
            *self._k_readings, self._k_scalars,
        )  # fmt: skip
        self._k_frame = Frame(items, STEP_FRAME)
        return (self._k_free, self._warning_number, self._k_frame.array)

    def _step_compiled(self, t0: float, cur: tuple[float, ...], substeps: int) -> Readings:
        """:meth:`step` after its checks, as one call of :func:`.step_kernel.sim_step`."""
        noise = self.noise
        k = noise.peek()  # drawn (advanced) once the step did not diverge, as in the Python step
        ek = self._extra_k
        if ek >= self._extra_noise.shape[0]:  # the block the next readings' fill would draw
            self._extra_noise = self._extra_rng.standard_normal(self._extra_noise.shape) * self._extra_sigma
            self._extra_k = ek = 0
        if self._extra_noise is not self._k_extra_src or self.fluid._coef is not self._k_coef_src:
            self._k_args = self._kernel_args()
        calls = self._k_calls
        calls[0], calls[1], calls[2] = substeps, k, ek
        code = self._kernel(*self._k_args)
        before = self._step_count
        self._step_count = before + substeps
        if code != self._k_ok:
            saved = self._k_saved
            nq, nv = self.model.nq, self.model.nv
            raise self._diverged(
                t0,
                saved[0, :nq].tolist(),
                saved[1, :nv].tolist(),
                saved[2, : self._act.size].tolist(),
                cur,
                substeps,
            )
        noise.draw()
        self._noise_k = k
        if self._k_free:
            self.fluid.trunk_pitch_moment = float(self._k_trunk[2])  # type: ignore[attr-defined]
        r = self._readings
        r.mark_stale(self._refresh)
        every = self.log_every
        if every and before // every != self._step_count // every:
            self._log_row()
        return r.copy() if self.copy_readings else r

    def _refresh_compiled(self) -> None:
        """The readings' lazy fill after a compiled step: the arrays are written by the kernel; here
        the scalars and the draws that the Python fill makes at its first read (the upstream sensor's
        sample, the extra sensors' noise row), so that both fills draw the same numbers."""
        r = self._readings
        r.mark_stale(None)
        vals = self._r_values
        t = self.data.time
        vals[self._r_t] = t
        vals[self._r_up_t], vals[self._r_up_v] = self.upstream.latest(t)
        self._extra_k += 1
        sc = self._k_scalars.tolist()
        vals[self._r_pitch], vals[self._r_pitch_rate] = sc[0], sc[1]

    def run(self, valve_command: ArrayLike, n_steps: int, *, substeps: int = 1) -> Readings:
        """``n_steps`` physics steps with a constant valve command, in calls of ``substeps``.

        The last call is shorter when ``substeps`` does not divide ``n_steps``. Returns the last
        readings.
        """
        _check_substeps(substeps)
        if not (isinstance(n_steps, int) and n_steps >= 0):
            raise ParameterError("n_steps", n_steps, "must be an integer >= 0")
        r = self._readings if not self.copy_readings else self._readings.copy()
        full, rest = divmod(n_steps, substeps)
        for _ in range(full):
            r = self.step(valve_command, substeps)
        if rest:
            r = self.step(valve_command, rest)
        return r

    def _fill_readings(self) -> None:
        """Fill :attr:`_readings` from the last step's sensor data, velocities and noise row."""
        self._readings.mark_stale(None)
        self._r_values[self._r_t] = self.data.time
        sd = self._sd.tolist()
        nz = self.noise.block_array[self._noise_k].tolist()
        qv = self._qvel.tolist()
        a = self._mv_accel
        a[0] = sd[0] + nz[0]
        a[1] = sd[1] + nz[1]
        a[2] = sd[2] + nz[2]
        v = self._mv_velocity
        v[0] = qv[0] + nz[3]
        v[1] = qv[1] + nz[4]
        p, jv, c = self._mv_position, self._mv_joint_velocity, self._mv_contacts
        thr = self._contact_threshold
        for i in range(4):
            p[i] = sd[3 + i] + nz[5 + i]
            jv[i] = sd[7 + i] + nz[9 + i]
            c[i] = sd[15 + i] > thr
        f = self._mv_fluid
        f[0], f[1], f[2] = self.sensor.estimate_floats()
        vals = self._r_values
        vals[self._r_up_t], vals[self._r_up_v] = self.upstream.latest(vals[self._r_t])
        # the free mount's IMU pitch, ankle encoders and every foot's load cells (own noise stream)
        k = self._extra_k
        if k >= self._extra_noise.shape[0]:
            self._extra_noise = self._extra_rng.standard_normal(self._extra_noise.shape) * self._extra_sigma
            k = 0
        self._extra_k = k + 1
        ne = self._extra_noise[k].tolist()
        vals, an, ar, ff = self._r_values, self._mv_ankle, self._mv_ankle_rate, self._mv_load
        if self.mount == "free":
            vals[self._r_pitch], vals[self._r_pitch_rate] = sd[19] + ne[0], sd[21] + ne[1]
            an[0], an[1], ar[0], ar[1] = sd[23] + ne[2], sd[24] + ne[3], sd[25] + ne[4], sd[26] + ne[5]
        else:
            vals[self._r_pitch], vals[self._r_pitch_rate] = ne[0], ne[1]
            an[0], an[1], ar[0], ar[1] = ne[2], ne[3], ne[4], ne[5]
        ff[0], ff[1], ff[2], ff[3] = sd[15] + ne[6], sd[16] + ne[7], sd[17] + ne[8], sd[18] + ne[9]

    def _log_row(self) -> None:
        row = self.log.next_row()
        qp = self._qpos.tolist()
        qv = self._qvel.tolist()
        tf = self.fluid.trunk_force.tolist()
        row[:] = [
            self.data.time,
            qp[0],
            qp[1],
            qv[0],
            qv[1],
            *self._sd_tail.tolist(),
            *self._ctrl.tolist()[:4],
            *self._act.tolist()[:4],
            *self._current_floats[0:3],
            *self.sensor.estimate_floats(),
            tf[0],
            tf[1],
        ]

    # ------------------------------------------------------------------ ground truth
    def warnings(self) -> list[str]:
        """MuJoCo warnings raised so far (name and count), empty when all is well."""
        out = []
        for i in range(len(self.data.warning)):
            n = int(self.data.warning[i].number)
            if n:
                out.append(f"{mujoco.mjtWarning(i).name}: {n}")
        return out

    def foot_contact_forces(self) -> FloatArray:
        """Floor force on each foot, ``[foot, (fx, fz)]`` in N, world frame."""
        m, d = self.model, self.data
        out = np.zeros((2, 2))
        f6 = np.zeros(6)
        floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        feet = {self.foot_body(0): 0, self.foot_body(1): 1}
        for i in range(d.ncon):
            c = d.contact[i]
            if floor not in (c.geom1, c.geom2):
                continue
            other = c.geom2 if c.geom1 == floor else c.geom1
            foot = feet.get(int(m.geom_bodyid[other]))
            if foot is None:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            world = c.frame.reshape(3, 3).T @ f6[:3]  # force on geom2 from geom1
            if c.geom2 != other:
                world = -world
            out[foot, 0] += world[0]
            out[foot, 1] += world[2]
        return out

    def foot_body(self, foot: int) -> int:
        """MuJoCo id of the body that carries foot ``foot``'s (0 or 1) sole and contacts."""
        return self._foot_bodies[foot]

    def contact_cop_x(self) -> tuple[float, float]:
        """Centre of pressure on the floor from MuJoCo's contact forces: ``(x, total normal force)``.

        ``x = sum(f_n,i x_i) / sum(f_n,i)`` over the floor's contacts with either foot, ``x_i``
        the contact point (m, world); NaN when nothing touches.
        """
        m, d = self.model, self.data
        n = d.ncon
        if n == 0:
            return math.nan, 0.0
        floor = self._floor
        feet = self._foot_bodies
        bodies = self._geom_body
        f6, fn0 = self._f6, self._f6_view
        c = d.contact
        g1, g2, px = c.geom1.tolist(), c.geom2.tolist(), c.pos[:, 0].tolist()
        num = den = 0.0
        for i in range(n):
            if g1[i] == floor:
                other = g2[i]
            elif g2[i] == floor:
                other = g1[i]
            else:
                continue
            if bodies[other] not in feet:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            fn = fn0[0]
            num += fn * px[i]
            den += fn
        return (num / den if den > 0 else math.nan), den

    def sole_tilt(self) -> tuple[float, float]:
        """Tilt of each sole (rad, about -y like Q: positive lifts the toe), world frame."""
        xm = self.data.xmat
        a, b = self._foot_bodies
        # the body's x axis: (xm[0], xm[6])
        return math.atan2(float(xm[a, 6]), float(xm[a, 0])), math.atan2(float(xm[b, 6]), float(xm[b, 0]))

    def boom_pitch_moment(self) -> float:
        """Pitch moment (N m, about +y at the trunk's centre of mass) that the boom supplies.

        On the boom mount the trunk has no pitch joint: the rig holds it. The moment is the y
        torque of the trunk's interaction wrench with the world (``cfrc_int`` from
        ``mj_rnePostConstraint``, expressed about the subtree's centre of mass), moved to the trunk's
        centre of mass, where the x and z slide forces (added mass, water) act with no arm. Zero
        on the free mount (nothing holds the pitch).
        """
        if self.mount == "free":
            return 0.0
        m, d = self.model, self.data
        mujoco.mj_rnePostConstraint(m, d)
        trunk = self._trunk
        tau = d.cfrc_int[trunk, 0:3]
        force = d.cfrc_int[trunk, 3:6]
        p = d.subtree_com[self._trunk_root]
        r = p - d.xipos[trunk]  # torque about the trunk's CoM = tau_P + (P - C) x F
        return float(tau[1] + r[2] * force[0] - r[0] * force[2])

    def mechanical_energy(self) -> float:
        """Kinetic energy (added mass included) + potential energy of the net weights, J."""
        m, d = self.model, self.data
        mv = np.zeros(m.nv)
        mujoco.mj_mulM(m, d, mv, d.qvel)
        kinetic = 0.5 * float(d.qvel @ mv)
        g = -float(m.opt.gravity[2])
        net = m.body_mass * (1.0 - m.body_gravcomp)
        potential = g * float(net @ d.xipos[:, 2])
        return kinetic + potential

    def truth(self) -> Truth:
        """Ground truth at the current time (allocates; call it when logging, not in tight loops)."""
        d = self.data
        qp, qv = d.qpos, d.qvel
        hz = self.params.robot.hip_offset_z
        j = self._jid
        pitch = float(qp[j["pitch"]]) if "pitch" in j else 0.0
        feet = np.zeros((2, 2))
        for k in range(2):
            iq, il = j[f"Q{k + 1}"], j[f"L{k + 1}"]
            phi = qp[iq] - pitch  # the leg's angle in the world
            hx = qp[0] + hz * math.sin(pitch)
            feet[k, 0] = hx + qp[il] * math.sin(phi)
            feet[k, 1] = qp[1] + hz * math.cos(pitch) - qp[il] * math.cos(phi)
        idx = [j["Q1"], j["Q2"], j["L1"], j["L2"]]
        return Truth(
            t=float(d.time),
            trunk_position=qp[0:2].copy(),
            trunk_velocity=qv[0:2].copy(),
            trunk_acceleration=d.qacc[0:2].copy(),
            joint_position=qp[idx].copy(),
            joint_velocity=qv[idx].copy(),
            foot_position=feet,
            contact_force=self.foot_contact_forces(),
            current_velocity=self._vf.copy(),
            current_acceleration=self._af.copy(),
            actuator_force=self._sd_force.copy(),
            valve_spool=self._act.copy(),
            trunk_fluid_force=self.fluid.trunk_force.copy(),
            sensor_deflection=self.sensor.s,
            mechanical_energy_j=self.mechanical_energy(),
        )


def measured_cop_x(readings: Readings, heel_x: FloatArray, toe_x: FloatArray) -> tuple[float, float]:
    """Centre of pressure (m) from the load cells and where they are, and the total normal force (N).

    ``heel_x``, ``toe_x`` (2,): x of each foot's heel and toe load cell (the contact points) in the
    world; the load cells read the normal force under each. ``x = sum(f_i x_i) / sum(f_i)``;
    NaN when the feet carry less than the contact threshold in all.
    """
    f = readings.foot_force
    num = float(f[0, 0] * heel_x[0] + f[0, 1] * toe_x[0] + f[1, 0] * heel_x[1] + f[1, 1] * toe_x[1])
    den = float(f.sum())
    return (num / den if den > 0.5 else math.nan), den


__all__ = [
    "DIVERGENCE_POSITION_M",
    "DIVERGENCE_SPEED_MPS",
    "LOG_COLUMNS",
    "STATE_KEYS",
    "Readings",
    "SimLog",
    "Simulator",
    "Truth",
    "measured_cop_x",
]
