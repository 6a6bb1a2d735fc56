"""The simulator: the MuJoCo twin stepped with commands, returning sensor readings.

A controller sees only :class:`~aquawalk.interface.Readings` (what the prototype's sensors give,
with noise); :meth:`Simulator.truth` and :attr:`Simulator.log` are for logging and evaluation.
The water is inside MuJoCo's own step (:mod:`aquawalk.water`: buoyancy, added mass, drag,
Morison, the current, every physics step); a step here is ``mujoco.mj_step`` over the call, then
the sensors (:func:`aquawalk.sim.sensing.sense`). Order of the four cylinders everywhere:
``Q1, Q2, L1, L2`` (:data:`aquawalk.interface.ACTUATOR_NAMES`), then the free mount's ankles.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import interrupts, water
from ..compiled import ready
from ..errors import ParameterError, SimulationError
from ..interface import Command, Readings
from ..params import Params
from ..records import new_record
from ..robot import actuator_constants, check_robot, mass_properties, standing_leg_length
from . import sensing
from .current import CurrentField
from .log import LOG_COLUMNS, SimLog
from .model import JOINT_NAMES, actuator_names, compile_model, joint_dof_index, joint_names, joint_qpos_index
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


def sensor_address(model: mujoco.MjModel, name: str) -> int:
    """The ``sensordata`` address of sensor ``name`` (-1 if the model has none)."""
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    return -1 if k < 0 else int(model.sensor_adr[k])


class Simulator:
    """The robot in water: ``reset()``, then ``step(command)`` -> :class:`Readings`.

    ``params``: the true robot and water. ``seed``: sensor noise. ``dt``: MuJoCo time step, s.
    ``n_steps``: log capacity (grown in chunks if exceeded). ``log_every``: log one step in that
    many (0: no log). ``copy_readings``: return a fresh :class:`Readings` each step (default);
    with ``False`` the same object is overwritten in place by every step (faster).
    ``locked``: joints held by constraints (for checks), see :func:`compile_model`.
    ``compiled``: run the water and the sensors compiled (the default follows ``[control]
    compiled``) or as their Python source (the same laws).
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
        self.compiled = bool(params.control.compiled if compiled is None else compiled)
        self.model = compile_model(params, locked=locked)
        self.model.opt.timestep = self.dt
        self.data = mujoco.MjData(self.model)
        water.attach(self.model, self.data, self.compiled)
        wm = water.model_water(self.model)
        assert wm is not None, "the twin's model carries its water"
        self.water = wm
        self._seed = seed
        self.rng = np.random.default_rng(seed)
        self.current = CurrentField(params.current, self.compiled)
        #: ``robot.mount``; the model's joints (qpos order) and actuators (ctrl order)
        self.mount = params.robot.mount
        self.joint_names = joint_names(params)
        self.actuator_names = actuator_names(params)
        self.state_keys = self.joint_names + tuple(f"{n}d" for n in self.joint_names)
        m = self.model
        self._jid = {n: joint_qpos_index(m, n) for n in self.joint_names}
        self._dof = {n: joint_dof_index(m, n) for n in self.joint_names}
        self._foot_bodies = tuple(
            int(m.site_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"leg{i}_heel")]) for i in (1, 2)
        )
        self._water_trunk = self.water.names.index("trunk")
        self.sensor = FluidVelocitySensor(params, self.dt)
        # its own generator (seeded from the run's seed, stream 2), so the other sensors' noise is unchanged
        self.upstream = UpstreamFlowSensor(params, self.current, np.random.default_rng([seed, 2]))
        self.noise = NoiseBank.for_sensors(params, self.rng)
        # the pitch IMU, ankle encoders and load cells draw from their own stream (seed, 1)
        self.extra_noise = NoiseBank.for_extra_sensors(params, np.random.default_rng([seed, 1]))
        self.copy_readings = copy_readings
        self.log_every = log_every
        self.log = SimLog(n_steps // max(log_every, 1) + 2 if log_every else 1)
        self.actuators = actuator_constants(params)
        n_valves = len(self.actuator_names)
        self._n_act = n_valves
        self.thrusters = ThrusterBank(params, m, self.data) if thrusters_enabled(params) else None
        self._readings = Readings.empty()
        self._command = Command.empty()
        self._consts = self._constants()
        self._call = new_record(sensing.SIM_CALL)
        self._saved_qpos = np.zeros(m.nq)
        self._saved_qvel = np.zeros(m.nv)
        self._saved_act = np.zeros(m.na)
        d = self.data
        self._bundle = sensing.SENSE_BUNDLE.make(
            {
                "consts": self._consts, "call": self._call, "sensor_constants": self.sensor.constants,
                "sensor_state": self.sensor.state, "constant": self.water.constant,
                "pulses": self.water.pulses,
                "noise": self.noise.block_array, "extra": self.extra_noise.block_array, "qpos": d.qpos,
                "qvel": d.qvel, "qacc": d.qacc, "sensordata": d.sensordata, "warning": d.warning.number,
                "readings": self._readings.record, "command": self._command.record, "ctrl": d.ctrl,
                "act": d.act,
                "saved_qpos": self._saved_qpos, "saved_qvel": self._saved_qvel, "saved_act": self._saved_act,
            },
            self.compiled,
        )  # fmt: skip
        b, c = self._bundle, self.compiled  # compiled (or loaded) now: the first step does not wait
        self._apply = ready(sensing.apply_command, b, 0.0, compiled=c)
        self._save = ready(sensing.save_state, b, 0.0, compiled=c)
        self._sense = ready(sensing.sense, b, 0, 0, 0, 0.0, compiled=c)
        self._step_count = 0
        self.reset()

    def _constants(self) -> NDArray[np.void]:
        m = self.model

        def adr(*names: str) -> list[int]:
            return [sensor_address(m, n) for n in names]

        free = self.mount == "free"
        return new_record(
            sensing.SIM_CONSTANTS,
            {
                "dt": self.dt,
                "contact_threshold": self.params.robot.sensor.contact_threshold,
                "divergence_position": DIVERGENCE_POSITION_M,
                "divergence_speed": DIVERGENCE_SPEED_MPS,
                "free": int(free),
                "dof_x": self._dof["x"],
                "dof_z": self._dof["z"],
                "adr_accel": sensor_address(m, "imu_accel"),
                "adr_joint_pos": adr("Q1_pos", "Q2_pos", "L1_pos", "L2_pos"),
                "adr_joint_vel": adr("Q1_vel", "Q2_vel", "L1_vel", "L2_vel"),
                "adr_touch": adr("leg1_heel_touch", "leg1_toe_touch", "leg2_heel_touch", "leg2_toe_touch"),
                "adr_pitch": sensor_address(m, "pitch_pos"),
                "adr_gyro": sensor_address(m, "imu_gyro"),
                "adr_ankle_pos": adr("ankle1_pos", "ankle2_pos"),
                "adr_ankle_vel": adr("ankle1_vel", "ankle2_vel"),
                "n_act": self._n_act,
                "n_thrusters": 0 if self.thrusters is None else self.thrusters.n,
                "thruster_ctrl": np.resize(
                    np.array([] if self.thrusters is None else self.thrusters.ids, dtype=np.int64), 16
                )
                if self.thrusters is not None
                else np.zeros(16, dtype=np.int64),
            },
        )

    # ------------------------------------------------------------------ state set-up
    def standing_state(self) -> dict[str, float]:
        """The default pose: both feet flat under the hips, trunk at ``body.com_height``, at rest."""
        lo = standing_leg_length(self.params)
        state = dict.fromkeys(self.state_keys, 0.0)
        state.update(z=self.params.body.com_height, L1=lo, L2=lo)
        return state

    def holding_command(self) -> FloatArray:
        """Valve commands (Q1, Q2, L1, L2; the ankles' 0 after them) holding the standing pose
        statically (spool = this).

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
        for key, value in (q_init or {}).items():
            if key not in state:
                raise ParameterError(
                    f"q_init.{key}", value, f"unknown key (known: {', '.join(self.state_keys)})"
                )
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"q_init.{key}", value, "must be a finite number")
            state[key] = float(value)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        for name in self.joint_names:
            d.qpos[self._jid[name]] = state[name]
            d.qvel[self._dof[name]] = state[name + "d"]
        if hold:
            d.act[: self._n_act] = self.holding_command()
            d.ctrl[: self._n_act] = d.act[: self._n_act]
        mujoco.mj_forward(m, d)
        water.raise_pending()
        vf = self.current.at(0.0)
        rel = np.array([vf[0] - d.qvel[self._dof["x"]], vf[1], vf[2] - d.qvel[self._dof["z"]]])
        self.sensor.reset(rel)
        self.upstream.reset()
        self._step_count = 0
        self.log.clear()
        self._save(self._bundle, d.time)
        self._sense(self._bundle, 0, self.noise.draw(), self.extra_noise.draw(), d.time)
        r = self._readings.record[0]
        r["upstream_time"], r["upstream_velocity"] = self.upstream.latest(d.time)
        if self.log_every:
            self._log_row()
        return self._readings.copy() if self.copy_readings else self._readings

    # ------------------------------------------------------------------ stepping
    @property
    def readings_record(self) -> NDArray[np.void]:
        """The record the readings are made in (the same array every step)."""
        return self._readings.record

    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_external_force(self, force_n: ArrayLike) -> None:
        """A force (N, world x, y, z) on the trunk's centre of mass, held until changed (tow, push):
        MuJoCo's ``xfrc_applied`` of the trunk."""
        f = np.asarray(force_n, dtype=float).reshape(3)
        if not np.all(np.isfinite(f)):
            raise ParameterError("external_force", f.tolist(), "must be finite")
        trunk = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        self.data.xfrc_applied[trunk, :3] = f

    def _set_valves(self, command: ArrayLike) -> None:
        """Valve commands given as numbers (the actuators in ctrl order) into ``ctrl``."""
        d, n = self.data, self._n_act
        try:
            d.ctrl[:n] = command
        except (ValueError, TypeError) as err:
            raise ParameterError(
                "valve_command", command, f"must be {n} numbers ({', '.join(self.actuator_names)})"
            ) from err
        values = d.ctrl[:n].tolist()
        if not math.isfinite(sum(values)):
            raise ParameterError("valve_command", values, f"must be {n} finite numbers in [-1, 1]")
        self._save(self._bundle, d.time)

    def step(self, command: Command | ArrayLike, substeps: int = 1) -> Readings:
        """Advance ``substeps`` steps of ``dt`` with ``command``: a :class:`Command` (valves,
        ankles, thrust) or the actuators' valve commands in ctrl order (in [-1, 1], clipped).

        The water is computed by MuJoCo at every physics step. ``substeps = n > 1`` (a controller
        running every ``n dt``): the command is held over the ``n`` steps
        (``mujoco.mj_step(..., nstep=n)``); the fluid sensor's ODE advances once over ``n dt`` with
        the trunk's mean acceleration over the call and its measurement noise scaled by
        ``1/sqrt(n)`` (the average of ``n`` samples), with the current at the call's start.
        Readings, the divergence check and the log row are taken at the end of the call (a log
        row when the call crosses a multiple of ``log_every``). A signal's exception that comes
        during the call is raised at its end (:mod:`aquawalk.interrupts`).
        """
        with interrupts.step():
            return self._step(command, substeps)

    def _step(self, command: Command | ArrayLike, substeps: int) -> Readings:
        if type(substeps) is not int or substeps < 1:  # (a bool is not an int here)
            _check_substeps(substeps)
        d = self.data
        t0 = d.time
        if isinstance(command, Command):
            self._command.copy_from(command)
            if self._apply(self._bundle, t0) != sensing.OK:
                n = self._n_act
                raise ParameterError(
                    "valve_command", command.actuators(n).tolist(), f"must be {n} finite numbers in [-1, 1]"
                )
        else:
            self._set_valves(command)
        mujoco.mj_step(self.model, d, substeps)
        water.raise_pending()
        t = d.time
        if self._sense(self._bundle, substeps, self.noise.peek(), self.extra_noise.peek(), t) != sensing.OK:
            raise self._diverged(t0, substeps)
        self.noise.draw()
        self.extra_noise.draw()
        r = self._readings.record[0]
        r["upstream_time"], r["upstream_velocity"] = self.upstream.latest(t)
        before = self._step_count
        self._step_count = before + substeps
        every = self.log_every
        if every and before // every != self._step_count // every:
            self._log_row()
        return self._readings.copy() if self.copy_readings else self._readings

    def _diverged(self, t0: float, substeps: int) -> SimulationError:
        return SimulationError(
            "simulation diverged (MuJoCo reported a bad state, NaN, or the trunk left "
            f"|x|, |z| <= {DIVERGENCE_POSITION_M} m, |v| <= {DIVERGENCE_SPEED_MPS} m/s)",
            float(t0),
            {
                "joint_names": list(self.joint_names),
                "qpos_before": self._saved_qpos.tolist(),
                "qvel_before": self._saved_qvel.tolist(),
                "spool_before": self._saved_act[: self._n_act].tolist(),
                "valve_command": self.data.ctrl[: self._n_act].tolist(),
                "current_velocity": list(self.current.at(t0)[0:3]),
                "substeps": substeps,
                "mujoco_warnings": self.warnings(),
            },
        )

    def run(self, valve_command: Command | ArrayLike, n_steps: int, *, substeps: int = 1) -> Readings:
        """``n_steps`` physics steps with a constant command, in calls of ``substeps``.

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

    def trunk_fluid_wrench(self) -> FloatArray:
        """The water's last wrench on the trunk (force N, torque N m, world axes, at its CoM)."""
        w = water.body_wrenches(self.data, self.water.bodies.size)
        return np.array(w[self._water_trunk])

    def _log_row(self) -> None:
        row = self.log.next_row()
        d, r = self.data, self._readings
        sd = d.sensordata
        m = self.model
        names = ("Q1", "Q2", "L1", "L2")
        tw = self.trunk_fluid_wrench()
        cur = self.current.at(d.time)
        row[:] = [
            d.time,
            d.qpos[self._jid["x"]],
            d.qpos[self._jid["z"]],
            d.qvel[self._dof["x"]],
            d.qvel[self._dof["z"]],
            *(sd[sensor_address(m, f"{n}_pos")] for n in names),
            *(sd[sensor_address(m, f"{n}_vel")] for n in names),
            *(sd[sensor_address(m, f"{n}_force")] for n in names),
            *(sd[sensor_address(m, f"leg{i}_{p}_touch")] for i in (1, 2) for p in ("heel", "toe")),
            *d.ctrl[:4].tolist(),
            *d.act[:4].tolist(),
            *cur[0:3],
            *r.fluid_velocity.tolist(),
            tw[0],
            tw[2],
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

    def _sensor(self, name: str, size: int) -> FloatArray:
        a = sensor_address(self.model, name)
        return np.array(self.data.sensordata[a : a + size])

    def foot_contact_forces(self) -> FloatArray:
        """Floor force on each foot, ``[foot, (fx, fz)]`` in N, world frame (the feet's contact
        sensors: their net force)."""
        out = np.zeros((2, 2))
        for i in range(2):
            found, fx, _fy, fz = self._sensor(f"foot{i + 1}_contact", 4)
            if found > 0:
                out[i] = fx, fz
        return out

    def foot_body(self, foot: int) -> int:
        """MuJoCo id of the body that carries foot ``foot``'s (0 or 1) sole and contacts."""
        return self._foot_bodies[foot]

    def contact_cop_x(self) -> tuple[float, float]:
        """Centre of pressure on the floor from MuJoCo's contact sensor (``floor_contact``, the
        force-weighted centroid of the floor's contacts): ``(x, total normal force)``; NaN when
        nothing touches."""
        found, _fx, _fy, fz, px, _py, _pz = self._sensor("floor_contact", 7)
        return (float(px) if found > 0 else math.nan), (float(fz) if found > 0 else 0.0)

    def sole_tilt(self) -> tuple[float, float]:
        """Tilt of each sole (rad, about -y like Q: positive lifts the toe), world frame."""
        a1, a2 = self._sensor("foot1_axis", 3), self._sensor("foot2_axis", 3)
        return math.atan2(float(a1[2]), float(a1[0])), math.atan2(float(a2[2]), float(a2[0]))

    def boom_pitch_moment(self) -> float:
        """Pitch moment (N m, about +y at the trunk's centre of mass) that the boom supplies: the
        torque sensor ``boom_moment`` at the trunk's centre of mass (the trunk's interaction
        torque with the rig). Zero on the free mount (nothing holds the pitch)."""
        if self.mount == "free":
            return 0.0
        return float(self._sensor("boom_moment", 3)[1])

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
        j, v = self._jid, self._dof
        idx = [j[n] for n in ("Q1", "Q2", "L1", "L2")]
        vdx = [v[n] for n in ("Q1", "Q2", "L1", "L2")]
        feet = np.array([self._sensor(f"foot{i}_ankle", 3)[[0, 2]] for i in (1, 2)])
        cur = self.current.at(d.time)
        tw = self.trunk_fluid_wrench()
        return Truth(
            t=float(d.time),
            trunk_position=np.array([d.qpos[j["x"]], d.qpos[j["z"]]]),
            trunk_velocity=np.array([d.qvel[v["x"]], d.qvel[v["z"]]]),
            trunk_acceleration=np.array([d.qacc[v["x"]], d.qacc[v["z"]]]),
            joint_position=d.qpos[idx].copy(),
            joint_velocity=d.qvel[vdx].copy(),
            foot_position=feet,
            contact_force=self.foot_contact_forces(),
            current_velocity=np.array(cur[0:3]),
            current_acceleration=np.array(cur[3:6]),
            actuator_force=np.array([self._sensor(f"{n}_force", 1)[0] for n in ("Q1", "Q2", "L1", "L2")]),
            valve_spool=d.act[:4].copy(),
            trunk_fluid_force=tw[[0, 2]],
            sensor_deflection=self.sensor.s,
            mechanical_energy_j=self.mechanical_energy(),
        )


__all__ = [
    "DIVERGENCE_POSITION_M",
    "DIVERGENCE_SPEED_MPS",
    "LOG_COLUMNS",
    "STATE_KEYS",
    "Readings",
    "SimLog",
    "Simulator",
    "Truth",
    "sensor_address",
]
