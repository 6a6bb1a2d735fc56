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

The run stops at the first failure. The log is preallocated, one row per controller period; a
tick copies the plant's raw buffers and the columns are derived a block of ticks at a time
(:mod:`aquawalk.experiments.truth`), bit for bit the values of the per-row path.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..compiled import as_python, jit_disabled
from ..control.controller import REFERENCE_COLUMNS, ControllerConfig, WalkingController
from ..errors import ParameterError, SimulationError, WorkspaceError
from ..files import write_with
from ..interface import Readings
from ..native import Frame
from ..params import Params
from ..planning.gait import Gait
from ..robot import ACTUATOR_NAMES, actuator_constants, check_walking
from ..sim.simulator import Simulator
from . import truth
from . import truth_kernel as TK
from .smoothing import smoothed
from .truth import MAY_BE_UNDEFINED as MAY_BE_UNDEFINED
from .truth import TRUTH_COLUMNS as TRUTH_COLUMNS
from .truth import TrunkUzmp, TruthRecorder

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


class LoopController(Protocol):
    """What the run loop needs of a controller: :class:`WalkingController`, or a stand-in for one
    (the network bridge's remote controller). ``reference`` fills the log's
    :data:`REFERENCE_COLUMNS` (NaN where unknown)."""

    period: float
    reference: FloatArray
    #: thruster commands for the plant's thrusters, or None (no thrust this period)
    thrust_command: FloatArray | None
    #: False when ``reference`` is not known (NaN: a remote controller does not send it), so the
    #: loop does not take those NaN for a diverged run
    references_known: bool

    def reset(self, readings: Readings, com_x: float = 0.0) -> None: ...

    def step(self, r: Readings) -> FloatArray: ...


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

    A tick copies the plant's raw buffers (:class:`~.truth.TruthRecorder`); the log's columns are
    derived a block of ticks at a time. The outcome checks run every tick on plain floats.
    """
    if not (math.isfinite(duration_s) and 0.0 < duration_s <= MAX_RUN_S):
        raise ParameterError("duration_s", duration_s, f"must be in (0, {MAX_RUN_S:g}] s")
    sim = Simulator(true_params, seed=seed, n_steps=1, log_every=0, copy_readings=False)
    check_walking(true_params)
    decim = max(1, round(ctrl.period / sim.dt))
    n_ticks = math.floor(duration_s / (decim * sim.dt) + 1e-9) + 1
    log = np.full((n_ticks, len(LOG_COLUMNS)), np.nan)
    energy = np.zeros((n_ticks, len(ENERGY_COLUMNS)))
    thrusters = sim.thrusters
    d = sim.data
    r = sim.reset()
    ctrl.reset(r, com_x=float(d.qpos[0]))
    act = actuator_constants(true_params)
    fmax = np.array([act[n].max_force_n for n in ACTUATOR_NAMES])
    rec = TruthRecorder(sim, true_params, len(REFERENCE_COLUMNS), truth.BLOCK_ROWS)
    block = rec.block_rows
    stance = (REFERENCE_COLUMNS.index("foot_1_stance"), REFERENCE_COLUMNS.index("foot_2_stance"))
    watch = _TickWatch(sim, rec, true_params, 0.999 * fmax, ctrl.references_known, stance)
    fell, reason, message = False, None, None
    progress_every = max(1, round(1.0 / (decim * sim.dt)))
    t0 = time.perf_counter()
    steps = 0
    n_rows = 0
    first = 0  # the block's first tick
    slow_rows: dict[int, FloatArray] = {}  # rows filled by the per-row path (a non-finite value)
    u = sim.holding_command()
    interrupted = False
    finite = np.array([c not in MAY_BE_UNDEFINED for c in LOG_COLUMNS])
    if not ctrl.references_known:  # a remote controller: its references are NaN
        finite[len(TRUTH_COLUMNS) :] = False
    # a numerical error anywhere in the loop is a documented fall ("diverged"), never a warning
    old_err = np.seterr(over="raise", divide="raise", invalid="raise")
    try:
        for tick in range(n_ticks):
            try:
                u = ctrl.step(r).copy()
            except WorkspaceError as err:
                fell, reason, message = True, "workspace", str(err)
            if thrusters is not None and ctrl.thrust_command is not None:
                thrusters.set_command(ctrl.thrust_command)
            if thrusters is not None:
                _thrust_row(energy[tick], sim)
            j = tick - first
            ref = ctrl.reference
            # the tick's raw buffers into the block, and the outcome checks on the plant's state
            code = watch.capture(j, r, ref, fell)
            n_rows = tick + 1
            if code == TK.NOT_FINITE:  # the per-row path names the non-finite columns
                row = log[tick]
                rec.fill_row(row, r)
                row[len(TRUTH_COLUMNS) :] = ref
                slow_rows[tick] = row.copy()
                if not fell and not np.isfinite(row[finite]).all():
                    bad = [
                        c
                        for c, x, check in zip(LOG_COLUMNS, row, finite, strict=True)
                        if check and not math.isfinite(x)
                    ]
                    fell, reason = True, "diverged"
                    message = f"non-finite {', '.join(bad[:3])} at t = {row[0]:.4f} s"
                code = watch.check(ref, fell)
            if code != TK.OK:
                fell, reason, message = True, *watch.explain(code)
            if fell or tick == n_ticks - 1:
                break
            if j == block - 1:
                watch.check_contacts()
                rec.derive(log[first : tick + 1], energy[first : tick + 1], block)
                first = tick + 1
            if progress is not None and tick % progress_every == 0:
                progress(watch.time())
            try:
                # one controller period: the hydrodynamic forces and the fluid sensor are held over it
                # (multi-rate stepping, docs/simulation.md); contacts and actuators run every 1 ms
                r = sim.step(u, decim)
                steps += decim
            except SimulationError as err:
                fell, reason, message = True, "simulation", str(err)
                break
    except KeyboardInterrupt:  # keep what was simulated: the caller writes it
        interrupted = True
    except (FloatingPointError, RuntimeWarning) as err:
        last = max(n_rows - 1, 0)  # the last row's time (NaN before the first)
        t_last = rec.time(last - first) if last >= first and n_rows else log[last, 0]
        fell, reason, message = (True, "diverged", f"numerical failure at t = {t_last:.4f} s ({err})")
    finally:
        np.seterr(**old_err)
    rec.derive(log[first:n_rows], energy[first:n_rows], n_rows - first)
    for tick, row in slow_rows.items():
        log[tick] = row
    wall = time.perf_counter() - t0
    data = log[:n_rows]
    if n_rows == 0:  # interrupted before the first period
        return LoopRun(
            fell=False,
            fall_reason=None,
            fall_message=None,
            duration_s=0.0,
            wall_time_s=wall,
            physics_steps=0,
            max_foot_slip_m=0.0,
            log=RunLog(LOG_COLUMNS, data),
            interrupted=interrupted,
            energy=energy[:0],
            mount=true_params.robot.mount,
        )
    if n_rows < 3:  # (else _smooth_uzmp computes the column from the smoothed acceleration)
        x, xd, xdd, vx, uz = (TRUTH_COLUMNS.index(c) for c in ("x", "xd", "xdd", "current_x", "uzmp_true"))
        for k in range(n_rows):
            if k not in slow_rows:
                data[k, uz] = rec.uzmp(data[k, x], data[k, xd], data[k, xdd], data[k, vx])
    _smooth_uzmp(data, rec.uzmp, true_params.control.period_s)
    return LoopRun(
        fell=fell,
        fall_reason=reason,
        fall_message=message,
        duration_s=float(log[n_rows - 1, 0]),
        wall_time_s=wall,
        physics_steps=steps,
        max_foot_slip_m=watch.max_slip(),
        log=RunLog(LOG_COLUMNS, data),
        interrupted=interrupted,
        energy=energy[:n_rows],
        mount=true_params.robot.mount,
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


def _smooth_uzmp(data: FloatArray, uzmp: TrunkUzmp, period_s: float) -> None:
    if data.shape[0] < 3:
        return
    i = TRUTH_COLUMNS.index
    t, xd = data[:, i("t")], data[:, i("xd")]
    acc = smoothed(np.gradient(xd, t), max(1, round(UZMP_ACCEL_WINDOW_S / period_s)))
    data[:, i("xdd")] = acc
    data[:, i("uzmp_true")] = uzmp.uip.uzmp(data[:, i("x")], xd, acc, data[:, i("current_x")])


class _TickWatch:
    """The run loop's per-tick work on the plant, one compiled call
    (:func:`.truth_kernel.capture_tick`): the tick's raw buffers into the recorder's block and
    the outcome checks that keep a state from tick to tick (the feet's slip from where they were
    anchored, the time without a loaded foot, each actuator's time at its force limit, on the
    free mount the time each sole has been rolled); the failures' messages (see the module
    docstring). With ``[control] compiled = false`` the kernels run as plain Python."""

    def __init__(
        self, sim: Simulator, rec: TruthRecorder, params: Params, force_limit_n: FloatArray,
        references_known: bool, stance: tuple[int, int],
    ) -> None:  # fmt: skip
        out = params.outcome
        self.params = params
        self.threshold = params.robot.sensor.contact_threshold
        self._d = sim.data
        self._f6 = np.zeros(6)
        p = np.zeros(TK.P_SIZE)
        p[TK.P_Z_MIN] = params.body.com_height - out.sink_m
        p[TK.P_THRESHOLD], p[TK.P_SLIP], p[TK.P_SLIP_FOOT_DOWN] = self.threshold, out.slip_m, SLIP_FOOT_DOWN_M
        p[TK.P_NO_CONTACT], p[TK.P_SATURATION] = NO_CONTACT_S, out.saturation_s
        p[TK.P_PITCH_LIMIT], p[TK.P_ROLL] = out.pitch_limit_rad, out.foot_roll_rad
        p[TK.P_ROLL_S] = out.foot_roll_s
        p[TK.P_HIP_Z] = params.robot.hip_offset_z
        p[TK.P_FORCE_LIMIT : TK.P_FORCE_LIMIT + 4] = force_limit_n
        self.p = p
        self.state = np.full(TK.S_SIZE, math.nan)
        self.state[TK.S_MAX_SLIP] = 0.0
        self.vals = np.zeros(TK.V_SIZE)
        self.out = np.zeros(2)
        self.calls = np.zeros(TK.CALL_SIZE, dtype=np.int64)
        self.lay = rec.layout(references_known, stance, self._f6.ctypes.data)
        self._rec = rec
        items = (self.calls, self.lay, self.p, rec.raw, *rec.sources(), self._f6, self.vals, self.state,
                 self.out)  # fmt: skip
        self._frame = Frame(items, TK.CAPTURE_FRAME)
        compiled = params.control.compiled and not jit_disabled()
        capture: Any = TK.capture_tick
        check: Any = TK.check_tick
        self._capture = capture if compiled else as_python(capture)
        self._check = check if compiled else as_python(check)
        if compiled:  # compile (or load) now, for the types of a tick's arguments
            readings = (np.zeros((2, 2)), np.zeros(3), np.zeros(rec.n_reference))
            capture.prepare(0.0, *readings, self._frame.array)
            check.prepare(self.calls, self.lay, self.p, readings[2], self.vals, self.state, self.out)
            self._capture, self._check = capture.machine(), check.machine()

    def capture(self, j: int, r: Readings, reference: FloatArray, fell: bool) -> int:
        """Tick ``j`` of the block: copy, check (``fell``: the tick failed already); the code."""
        d = self._d
        n = d.ncon
        if n and not self.lay[TK.L_CONTACT]:
            self.lay[TK.L_CONTACT : TK.L_CONTACT + 4] = self._rec.contact_layout()
        calls = self.calls
        calls[0], calls[1], calls[2] = j, n, fell
        return int(self._capture(d.time, r.foot_force, r.fluid_velocity, reference, self._frame.array))

    def check_contacts(self) -> None:
        """Check that MuJoCo's contacts are still where the kernel reads them."""
        if (
            self._d.ncon
            and self.lay[TK.L_CONTACT]
            and self._rec.contact_layout()[0] != self.lay[TK.L_CONTACT]
        ):
            raise RuntimeError("MuJoCo's contact array moved: the run loop reads it in place")

    def check(self, reference: FloatArray, fell: bool) -> int:
        """The checks alone on the captured values (after a tick that was not finite)."""
        self.calls[2] = fell
        return int(self._check(self.calls, self.lay, self.p, reference, self.vals, self.state, self.out))

    def time(self) -> float:
        """The last captured tick's time, s."""
        return float(self.vals[TK.V_T])

    def max_slip(self) -> float:
        """The largest slip of a foot from its anchor so far, m."""
        return float(self.state[TK.S_MAX_SLIP])

    def explain(self, code: int) -> tuple[str, str]:
        """``(fall_reason, fall_message)`` of a kernel's failure code."""
        a, b = self.out.tolist()
        out = self.params.outcome
        if code == TK.SANK:
            return "sank", f"trunk at z = {a:.3f} m, below {self.p[TK.P_Z_MIN]:.3f} m"
        if code == TK.SLIP:
            return "slip", f"foot {int(a) + 1} slid {b:.3f} m"
        if code == TK.NO_CONTACT:
            return (
                "no_contact",
                f"no foot has carried more than robot.sensor.contact_threshold = {self.threshold:g} N "
                f"for {NO_CONTACT_S:g} s",
            )
        if code == TK.TIPPED_PITCH:
            return "tipped", f"trunk pitch {a:.3f} rad, past {out.pitch_limit_rad:g} rad"
        if code == TK.TIPPED_LEAN:
            return "tipped", f"robot lean {a:.3f} rad over its soles, past {out.pitch_limit_rad:g} rad"
        if code == TK.FOOT_ROLLED:
            return "foot_rolled", f"sole {int(a) + 1} tilted {b:.3f} rad under load for {out.foot_roll_s:g} s"
        return "force", f"actuator {ACTUATOR_NAMES[int(a)]} at its force limit for {out.saturation_s} s"
