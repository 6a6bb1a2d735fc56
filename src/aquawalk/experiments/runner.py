"""Closed-loop runs: the controller on the MuJoCo twin, with outcome detection and a log.

The controller sees only the simulator's :class:`~aquawalk.interface.Readings`; this
module, which judges the run, reads the plant's state directly (it is the experimenter's view).

What failing means on this robot (the boom holds the trunk's pitch, so it cannot tip over):
``fell`` is true, with ``fall_reason``, when

- ``"sank"``: the trunk's centre of mass is more than ``[outcome] sink_m`` below
  ``body.com_height``;
- ``"slip"``: a stance foot slid more than ``[outcome] slip_m`` from where it touched down
  (the limit of Eq 24 and the paper's Section 4);
- ``"workspace"``: a leg was asked to reach outside its length or angle range;
- ``"force"``: an actuator stayed at its force limit (``P_s A``) for ``[outcome] saturation_s``;
- ``"simulation"``: the simulation diverged and had to stop (MuJoCo reported a bad state);
- ``"diverged"``: a value of the closed loop (state, reference, command) became NaN or infinite,
  or a floating-point overflow, division by zero or invalid operation happened in it;
- ``"no_contact"``: no foot carried more than ``robot.sensor.contact_threshold`` for
  :data:`NO_CONTACT_S` (1 s): the robot left the floor, or the threshold is above every load.
- on the free mount only (the boom holds the pitch): ``"tipped"``, the trunk's pitch or the
  robot's lean (the hip's angle from the vertical over the middle of the loaded soles) past
  ``[outcome] pitch_limit_rad``; ``"foot_rolled"``, a loaded sole tilted more than
  ``[outcome] foot_roll_rad`` for ``[outcome] foot_roll_s`` without a break.

The run stops at the first failure. The log is preallocated, one row per controller period,
each written by one compiled call with the outcome checks (:mod:`aquawalk.experiments.capture`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import water
from ..compiled import jit_disabled, ready
from ..control.controller import ControllerConfig, WalkingController
from ..errors import ParameterError, SimulationError, SolverError, WorkspaceError
from ..files import write_with
from ..interface import REFERENCE_COLUMNS, LoopController
from ..params import Params
from ..planning.gait import Gait
from ..records import new_record
from ..robot import ACTUATOR_NAMES, actuator_constants, check_walking
from ..sim.model import joint_dof_index, joint_qpos_index
from ..sim.simulator import Simulator, sensor_address
from . import capture as K
from .capture import MAY_BE_UNDEFINED as MAY_BE_UNDEFINED
from .capture import TRUTH_COLUMNS as TRUTH_COLUMNS
from .smoothing import smoothed

FloatArray = NDArray[np.float64]

#: the twin's joints (positions of qpos are looked up by these names)
JOINTS: tuple[str, ...] = ("x", "z", "Q1", "L1", "Q2", "L2")

#: a planned stance foot whose ankle point is this close to the floor keeps its slip anchor while unloaded, m
SLIP_FOOT_DOWN_M = 0.002

#: longest closed-loop run, s (its log is preallocated: a row every controller period)
MAX_RUN_S = 24 * 3600.0

#: a run in which no foot carries more than the contact threshold for this long has left the
#: floor (or its threshold is above every load): fall_reason "no_contact", s
NO_CONTACT_S = 1.0
#: rows of the log written to a file at a time (a log is never copied whole to be written)
LOG_BLOCK_ROWS = 1 << 14
#: rows formatted at a time by :meth:`RunLog.to_csv` (their Python floats and lines: about 3 MiB)
CSV_BLOCK_ROWS = 1 << 10

#: columns of the run log, in order (SI units; ``*_ref`` from the controller)
LOG_COLUMNS: tuple[str, ...] = TRUTH_COLUMNS + REFERENCE_COLUMNS
#: columns of :attr:`RunResult.energy`
ENERGY_COLUMNS: tuple[str, ...] = ("thrust_x", "thrust_z", "thrust_power_w", "hydraulic_power_w")


@dataclasses.dataclass
class RunLog:
    """Named columns of a closed-loop run, one row per controller period."""

    columns: tuple[str, ...]
    data: FloatArray

    def __getitem__(self, name: str) -> FloatArray:
        return self.data[:, self.columns.index(name)]

    def to_frame(self) -> Any:
        import pandas as pd

        return pd.DataFrame(self.data, columns=list(self.columns))

    def blocks(self, rows: int | None = None) -> Iterator[Any]:
        """The log as DataFrames of at most ``rows`` rows each (default :data:`LOG_BLOCK_ROWS`),
        in order: the whole log is never copied at once."""
        import pandas as pd

        rows = LOG_BLOCK_ROWS if rows is None else rows
        for i in range(0, max(self.data.shape[0], 1), rows):
            yield pd.DataFrame(self.data[i : i + rows], columns=list(self.columns))

    def to_csv(self, path: str | Path) -> Path:
        """Write the log as CSV (``%.7g``, a NaN as an empty field, as pandas' ``to_csv`` writes it)
        atomically, a block of :data:`CSV_BLOCK_ROWS` rows at a time.

        Each row is one ``%`` formatting of its floats (about five times faster than
        ``DataFrame.to_csv``, which formats cell by cell; the bytes are the same, tested).
        """
        fmt = ",".join(["%.7g"] * len(self.columns))

        def write(fh: Any) -> None:
            fh.write(",".join(self.columns) + "\n")
            for i in range(0, self.data.shape[0], CSV_BLOCK_ROWS):
                block = self.data[i : i + CSV_BLOCK_ROWS]
                has_nan: list[bool] = np.isnan(block).any(axis=1).tolist()  # type: ignore[assignment]
                lines = []
                for row, nan in zip(block.tolist(), has_nan, strict=True):
                    line = fmt % tuple(row)
                    if nan:  # "%.7g" writes "nan"; pandas an empty field (no other value reads "nan")
                        line = ",".join("" if f == "nan" else f for f in line.split(","))
                    lines.append(line)
                if lines:
                    fh.write("\n".join(lines) + "\n")

        return write_with(path, write)

    def to_parquet(self, path: str | Path) -> Path:
        """Write the log as Parquet atomically, one row group per block of :data:`LOG_BLOCK_ROWS` rows."""

        def write(fh: Any) -> None:
            import pyarrow as pa
            import pyarrow.parquet as pq

            writer: Any = None
            try:
                for frame in self.blocks():
                    table = pa.Table.from_pandas(frame, preserve_index=False)
                    if writer is None:
                        writer = pq.ParquetWriter(fh, table.schema)
                    writer.write_table(table)
            finally:
                if writer is not None:
                    writer.close()

        return write_with(path, write, binary=True)


@dataclasses.dataclass(frozen=True)
class LoopRun:
    """Outcome of a closed-loop run (SI units) and its log, whatever drove the controller."""

    fell: bool
    fall_reason: str | None
    fall_message: str | None
    duration_s: float
    wall_time_s: float
    physics_steps: int
    max_foot_slip_m: float
    log: RunLog
    #: the run was stopped by Ctrl-C; the log holds what was simulated until then
    interrupted: bool = False
    #: per controller period: thrust x, z (N), thrusters' electrical power and the cylinders'
    #: mechanical power (W); see :data:`ENERGY_COLUMNS` and :mod:`aquawalk.experiments.energy`
    energy: FloatArray | None = None
    #: ``robot.mount`` of the twin
    mount: str = "boom"
    #: the loop's CPU time (this process's, the set-up before the first period left out), s
    cpu_time_s: float = 0.0
    #: wall-clock time of the run's first period, s since 1970 UTC (0: not known)
    started_unix_s: float = 0.0

    @property
    def real_time_factor(self) -> float:
        return self.duration_s / self.wall_time_s if self.wall_time_s > 0 else math.inf


@dataclasses.dataclass(frozen=True)
class RunResult(LoopRun):
    """A :class:`LoopRun` of the in-process :class:`WalkingController`, with the controller."""

    controller: WalkingController = dataclasses.field(kw_only=True)


def run_closed_loop(
    true_params: Params,
    believed_params: Params,
    gait: Gait,
    duration_s: float,
    config: ControllerConfig | None = None,
    *,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Run the controller (built on ``believed_params``) on the twin (``true_params``).

    ``progress``, if given, is called with the simulated time (s) about every simulated second."""
    if not (math.isfinite(duration_s) and 0.0 < duration_s <= MAX_RUN_S):
        raise ParameterError("duration_s", duration_s, f"must be in (0, {MAX_RUN_S:g}] s")
    ctrl = WalkingController(believed_params, gait, config)
    run = run_loop(true_params, ctrl, duration_s, seed=seed, progress=progress)
    return RunResult(**{f.name: getattr(run, f.name) for f in dataclasses.fields(LoopRun)}, controller=ctrl)


def run_loop(
    true_params: Params,
    ctrl: LoopController,
    duration_s: float,
    *,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> LoopRun:
    """Run ``ctrl`` on the twin (``true_params``) for ``duration_s`` s: :func:`run_closed_loop`'s loop.

    Each tick: the controller's command, the twin's step over one controller period (the water at
    every physics step), the log row and the outcome checks (:class:`_TickWatch`).
    """
    if not (math.isfinite(duration_s) and 0.0 < duration_s <= MAX_RUN_S):
        raise ParameterError("duration_s", duration_s, f"must be in (0, {MAX_RUN_S:g}] s")
    sim = Simulator(true_params, seed=seed, n_steps=1, log_every=0, copy_readings=False)
    check_walking(true_params)
    decim = max(1, round(ctrl.period / sim.dt))
    n_ticks = math.floor(duration_s / (decim * sim.dt) + 1e-9) + 1
    log = np.full(n_ticks, np.nan, dtype=K.log_row_type(len(REFERENCE_COLUMNS)))
    energy = np.zeros((n_ticks, len(ENERGY_COLUMNS)))
    thrusters = sim.thrusters
    r = sim.reset()
    ctrl.reset(r, com_x=float(sim.data.qpos[0]))
    watch = _TickWatch(sim, ctrl, true_params, log, energy)
    fell, reason, message = False, None, None
    progress_every = max(1, round(1.0 / (decim * sim.dt)))
    t0, c0, started = time.perf_counter(), time.process_time(), time.time()
    steps = 0
    n_rows = 0
    command: Any = sim.holding_command()
    interrupted = False
    # a numerical error anywhere in the loop is a documented fall ("diverged"), never a warning
    old_err = np.seterr(over="raise", divide="raise", invalid="raise")
    try:
        for tick in range(n_ticks):
            try:
                command = ctrl.step(r)
            except WorkspaceError as err:
                fell, reason, message = True, "workspace", str(err)
            except SolverError as err:  # a planner with no solution: the run ends, its log kept
                fell, reason, message = True, "solver", str(err)
            if thrusters is not None:
                _thrust_row(energy[tick], sim)
            code = watch.capture(tick, fell)
            n_rows = tick + 1
            if code == K.NOT_FINITE:
                if not fell:
                    fell, reason, message = True, "diverged", watch.not_finite(tick)
                code = K.OK
            if code != K.OK:
                fell, reason, message = True, *watch.explain(code)
            if fell or tick == n_ticks - 1:
                break
            if progress is not None and tick % progress_every == 0:
                progress(float(log[tick]["t"]))
            try:
                # one controller period: the command held over it, the water at every physics step
                r = sim.step(command, decim)
                steps += decim
            except SimulationError as err:
                fell, reason, message = True, "simulation", str(err)
                break
    except KeyboardInterrupt:  # keep what was simulated: the caller writes it
        interrupted = True
    except (FloatingPointError, RuntimeWarning) as err:
        t_last = float(log[n_rows - 1]["t"]) if n_rows else math.nan
        fell, reason, message = (True, "diverged", f"numerical failure at t = {t_last:.4f} s ({err})")
    finally:
        np.seterr(**old_err)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    data = log.view(np.float64).reshape(n_ticks, len(LOG_COLUMNS))[:n_rows]
    mount = true_params.robot.mount
    if n_rows == 0:  # interrupted before the first period
        return LoopRun(
            fell=False, fall_reason=None, fall_message=None, duration_s=0.0, wall_time_s=wall,
            physics_steps=0, max_foot_slip_m=0.0, log=RunLog(LOG_COLUMNS, data), interrupted=interrupted,
            energy=energy[:0], mount=mount, cpu_time_s=cpu, started_unix_s=started,
        )  # fmt: skip
    _true_uzmp(data, TrunkUzmp(true_params), true_params.control.period_s)
    return LoopRun(
        fell=fell,
        fall_reason=reason,
        fall_message=message,
        duration_s=float(data[n_rows - 1, 0]),
        wall_time_s=wall,
        physics_steps=steps,
        max_foot_slip_m=watch.max_slip(),
        log=RunLog(LOG_COLUMNS, data),
        interrupted=interrupted,
        energy=energy[:n_rows],
        mount=mount,
        cpu_time_s=cpu,
        started_unix_s=started,
    )


def _thrust_row(row: FloatArray, sim: Simulator) -> None:
    """Thrust (N, trunk frame x and z) and the thrusters' electrical power (W) now."""
    th = sim.thrusters
    if th is not None:
        row[0], row[1] = th.force_trunk_frame()
        row[2] = th.power_w()


#: the true Uzmp is evaluated with the trunk acceleration averaged over this window (s): the
#: instantaneous MuJoCo acceleration carries the contact solver's chatter (std 0.07 m/s^2)
UZMP_ACCEL_WINDOW_S = 0.05


class TrunkUzmp:
    """Eq 8 of the true trunk (physical sign) for the experimenter's view of the Uzmp."""

    def __init__(self, params: Params) -> None:
        from ..hydro import UnderwaterPendulum

        self.uip = UnderwaterPendulum.from_params(params)

    def __call__(self, x: FloatArray, xd: FloatArray, xdd: FloatArray, v_fluid: FloatArray) -> FloatArray:
        return np.asarray(self.uip.uzmp(x, xd, xdd, v_fluid))


def _true_uzmp(data: FloatArray, uzmp: TrunkUzmp, period_s: float) -> None:
    """The log's ``uzmp_true`` (Eq 8 of the true trunk) with the trunk's acceleration smoothed
    over :data:`UZMP_ACCEL_WINDOW_S` (``xdd`` replaced by it; with fewer than 3 rows MuJoCo's)."""
    i = TRUTH_COLUMNS.index
    if data.shape[0] >= 3:
        t, xd = data[:, i("t")], data[:, i("xd")]
        data[:, i("xdd")] = smoothed(np.gradient(xd, t), max(1, round(UZMP_ACCEL_WINDOW_S / period_s)))
    data[:, i("uzmp_true")] = uzmp(
        data[:, i("x")], data[:, i("xd")], data[:, i("xdd")], data[:, i("current_x")]
    )


class _TickWatch:
    """The run loop's per-tick work on the plant, one compiled call (:func:`.capture.capture`):
    the log row and the outcome checks that keep a state from tick to tick (the feet's slip from
    where they were anchored, the time without a loaded foot, each actuator's time at its force
    limit, on the free mount the time each sole has been rolled); the failures' messages (see the
    module docstring). With ``[control] compiled = false`` the kernel runs as plain Python."""

    def __init__(
        self, sim: Simulator, ctrl: LoopController, params: Params, log: NDArray[np.void], energy: FloatArray
    ) -> None:
        out = params.outcome
        self.params = params
        self.threshold = params.robot.sensor.contact_threshold
        self.log = log
        m, d = sim.model, sim.data
        act = actuator_constants(params)
        self.z_min = params.body.com_height - out.sink_m

        def adr(*names: str) -> list[int]:
            return [sensor_address(m, n) for n in names]

        jq = {n: joint_qpos_index(m, n) for n in sim.joint_names}
        jv = {n: joint_dof_index(m, n) for n in sim.joint_names}
        stance = (REFERENCE_COLUMNS.index("foot_1_stance"), REFERENCE_COLUMNS.index("foot_2_stance"))
        consts = new_record(
            K.CAPTURE_CONSTANTS,
            {
                "free": int(params.robot.mount == "free"), "references_known": int(ctrl.references_known),
                "dof_x": jq["x"], "dof_z": jq["z"], "dof_pitch": jv.get("pitch", -1),
                "joints": [jq[n] for n in ACTUATOR_NAMES],
                "ankles": [jq.get("ankle1", -1), jq.get("ankle2", -1)],
                "touch": adr("leg1_heel_touch", "leg1_toe_touch", "leg2_heel_touch", "leg2_toe_touch"),
                "force": adr(*(f"{n}_force" for n in ACTUATOR_NAMES)),
                "ankle_pos": adr("foot1_ankle", "foot2_ankle"), "sole_axis": adr("foot1_axis", "foot2_axis"),
                "points": adr("leg1_heel_pos", "leg1_toe_pos", "leg2_heel_pos", "leg2_toe_pos"),
                "floor_contact": sensor_address(m, "floor_contact"),
                "boom_moment": sensor_address(m, "boom_moment"),
                "stance": stance, "z_min": self.z_min, "threshold": self.threshold, "slip": out.slip_m,
                "slip_foot_down": SLIP_FOOT_DOWN_M, "no_contact": NO_CONTACT_S,
                "saturation": out.saturation_s,
                "pitch_limit": out.pitch_limit_rad, "roll": out.foot_roll_rad, "roll_s": out.foot_roll_s,
                "force_limit": [0.999 * act[n].max_force_n for n in ACTUATOR_NAMES],
            },
        )  # fmt: skip
        self.state = new_record(K.CHECK_STATE)
        st = self.state[0]
        st["anchor"] = math.nan
        st["unloaded_since"] = math.nan
        st["saturated_since"] = math.nan
        st["rolled_since"] = math.nan
        self._references_known = ctrl.references_known
        compiled = params.control.compiled and not jit_disabled()
        self._bundle = K.CAPTURE_BUNDLE.make(
            {
                "consts": consts, "state": self.state, "log": log, "energy": energy, "qpos": d.qpos,
                "qvel": d.qvel, "qacc": d.qacc, "sensordata": d.sensordata,
                "actuator_force": d.actuator_force,
                "actuator_velocity": d.actuator_velocity, "readings": sim.readings_record,
                "telemetry": ctrl.telemetry.record.view(np.float64), "constant": sim.water.constant,
                "pulses": sim.water.pulses,
                "wrenches": water.body_wrenches(sim.data, sim.water.bodies.size),
            },
            compiled,
        )  # fmt: skip
        self._capture = ready(K.capture, self._bundle, 0, False, compiled=compiled)

    def capture(self, k: int, fell: bool) -> int:
        """Row ``k`` of the log and the checks (``fell``: the tick failed already); the code."""
        return int(self._capture(self._bundle, k, fell))

    def not_finite(self, k: int) -> str:
        """The message of row ``k``, which holds a value that is not finite where it must be."""
        row = self.log.view(np.float64).reshape(self.log.size, len(LOG_COLUMNS))[k]
        known = bool(self._bundle_known())
        bad = [
            c
            for j, c in enumerate(LOG_COLUMNS)
            if (j < len(TRUTH_COLUMNS) or known) and c not in MAY_BE_UNDEFINED and c != "uzmp_true"
            and not math.isfinite(row[j])
        ]  # fmt: skip
        return f"non-finite {', '.join(bad[:3])} at t = {row[0]:.4f} s"

    def _bundle_known(self) -> bool:
        return bool(self._references_known)

    def max_slip(self) -> float:
        """The largest slip of a foot from its anchor so far, m."""
        return float(self.state[0]["max_slip"])

    def explain(self, code: int) -> tuple[str, str]:
        """``(fall_reason, fall_message)`` of a failure code."""
        a, b = self.state[0]["out"].tolist()
        out = self.params.outcome
        if code == K.SANK:
            return "sank", f"trunk at z = {a:.3f} m, below {self.z_min:.3f} m"
        if code == K.SLIP:
            return "slip", f"foot {int(a) + 1} slid {b:.3f} m"
        if code == K.NO_CONTACT:
            return (
                "no_contact",
                f"no foot has carried more than robot.sensor.contact_threshold = {self.threshold:g} N "
                f"for {NO_CONTACT_S:g} s",
            )
        if code == K.TIPPED_PITCH:
            return "tipped", f"trunk pitch {a:.3f} rad, past {out.pitch_limit_rad:g} rad"
        if code == K.TIPPED_LEAN:
            return "tipped", f"robot lean {a:.3f} rad over its soles, past {out.pitch_limit_rad:g} rad"
        if code == K.FOOT_ROLLED:
            return "foot_rolled", f"sole {int(a) + 1} tilted {b:.3f} rad under load for {out.foot_roll_s:g} s"
        return "force", f"actuator {ACTUATOR_NAMES[int(a)]} at its force limit for {out.saturation_s} s"
