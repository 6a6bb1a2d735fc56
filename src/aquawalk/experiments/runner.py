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

from ..control.controller import REFERENCE_COLUMNS, ControllerConfig, WalkingController
from ..errors import ParameterError, SimulationError, WorkspaceError
from ..files import write_with
from ..interface import Readings
from ..params import Params
from ..planning.gait import Gait
from ..robot import ACTUATOR_NAMES, actuator_constants, check_walking
from ..sim.simulator import Simulator
from . import truth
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
    out = true_params.outcome
    z_min = true_params.body.com_height - out.sink_m
    act = actuator_constants(true_params)
    fmax = np.array([act[n].max_force_n for n in ACTUATOR_NAMES])
    thr = true_params.robot.sensor.contact_threshold
    rec = TruthRecorder(sim, true_params, len(REFERENCE_COLUMNS), truth.BLOCK_ROWS)
    block = rec.block_rows
    checked = rec.checked_width(ctrl.references_known)
    watch = _OutcomeWatch(true_params, 0.999 * fmax)
    stance = tuple(REFERENCE_COLUMNS.index(f"foot_{i}_stance") for i in (1, 2))
    fell, reason, message = False, None, None
    free = true_params.robot.mount == "free"
    rolled = _BalanceWatch(thr)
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
            t, z, f1x, f1z, f2x, f2z, load1, load2, fq1, fq2, fl1, fl2, pitch, lean, tilt1, tilt2 = (
                rec.capture(j, r, ref)
            )
            n_rows = tick + 1
            if not rec.finite(j, checked):  # the per-row path names the non-finite columns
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
            # outcome checks on the plant's state
            if not fell and z < z_min:
                fell, reason = True, "sank"
                message = f"trunk at z = {z:.3f} m, below {z_min:.3f} m"
            s1, s2 = ref[stance[0]] > 0.5, ref[stance[1]] > 0.5
            slip = watch.slip(t, (f1x, f2x), (f1z, f2z), (load1, load2), (s1, s2))
            if slip is not None and not fell:
                fell, reason, message = True, *slip
            if not fell:
                lost = watch.contact(t, load1 > thr or load2 > thr)
                if lost is not None:
                    fell, reason, message = True, *lost
            if free and not fell:
                fell, reason, message = rolled.check(t, pitch, lean, (load1, load2), (tilt1, tilt2), out)
            saturated = watch.saturation(t, (fq1, fq2, fl1, fl2))
            if not fell and saturated is not None:
                fell, reason, message = True, *saturated
            if fell or tick == n_ticks - 1:
                break
            if j == block - 1:
                rec.derive(log[first : tick + 1], energy[first : tick + 1], block)
                first = tick + 1
            if progress is not None and tick % progress_every == 0:
                progress(float(t))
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
        max_foot_slip_m=watch.max_slip,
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


class _OutcomeWatch:
    """The outcome checks that keep a state from tick to tick, on plain floats: the feet's slip from
    where they were anchored (``"slip"``), the time without a loaded foot (``"no_contact"``), the
    time each actuator has been at its force limit (``"force"``); see the module docstring."""

    def __init__(self, params: Params, force_limit_n: FloatArray) -> None:
        out = params.outcome
        self.slip_m, self.saturation_s = out.slip_m, out.saturation_s
        self.threshold = params.robot.sensor.contact_threshold
        self.limit: list[float] = force_limit_n.tolist()
        self.anchor = [math.nan, math.nan]
        self.max_slip = 0.0
        self.unloaded_since = math.nan
        self.sat_since = [math.nan] * 4

    def slip(
        self,
        t: float,
        foot_x: tuple[float, float],
        foot_z: tuple[float, float],
        load: tuple[float, float],
        stance: tuple[bool, bool],
    ) -> tuple[str, str] | None:
        """Update the anchors and the largest slip; ``("slip", message)`` for a foot slid too far."""
        found = None
        anchor = self.anchor
        for i in range(2):
            # a stance foot keeps its anchor while it is briefly unloaded: a foot dragged over
            # the floor with the load passing from one foot to the other is still sliding
            # (down: its sole within SLIP_FOOT_DOWN_M of the floor; a foot lifted is re-anchored)
            down = foot_z[i] < SLIP_FOOT_DOWN_M
            if load[i] > self.threshold or (stance[i] and down and not math.isnan(anchor[i])):
                if math.isnan(anchor[i]):
                    anchor[i] = foot_x[i]
                slip = abs(foot_x[i] - anchor[i])
                self.max_slip = max(self.max_slip, slip)
                if slip > self.slip_m and found is None:
                    found = ("slip", f"foot {i + 1} slid {slip:.3f} m")
            else:
                anchor[i] = math.nan
        return found

    def contact(self, t: float, loaded: bool) -> tuple[str, str] | None:
        """``("no_contact", message)`` once no foot has been loaded for :data:`NO_CONTACT_S`."""
        if loaded:
            self.unloaded_since = math.nan
        elif math.isnan(self.unloaded_since):
            self.unloaded_since = t
        if t - self.unloaded_since >= NO_CONTACT_S:
            return (
                "no_contact",
                f"no foot has carried more than robot.sensor.contact_threshold = {self.threshold:g} N "
                f"for {NO_CONTACT_S:g} s",
            )
        return None

    def saturation(self, t: float, force: tuple[float, float, float, float]) -> tuple[str, str] | None:
        """Update the times at the force limit; ``("force", message)`` for one there too long."""
        since = self.sat_since
        hit = False
        for k in range(4):
            if abs(force[k]) >= self.limit[k]:
                if math.isnan(since[k]):
                    since[k] = t
                hit = hit or t - since[k] >= self.saturation_s
            else:
                since[k] = math.nan
        if not hit:
            return None
        j = min((s, k) for k, s in enumerate(since) if not math.isnan(s))[1]
        return "force", f"actuator {ACTUATOR_NAMES[j]} at its force limit for {self.saturation_s} s"


class _BalanceWatch:
    """The free mount's falls by physics: ``"tipped"`` and ``"foot_rolled"`` (see the module docstring)."""

    def __init__(self, threshold_n: float) -> None:
        self.threshold = threshold_n
        self.since = [math.nan, math.nan]

    def check(
        self,
        t: float,
        pitch: float,
        lean: float,
        load: tuple[float, float],
        tilt: tuple[float, float],
        out: Any,
    ) -> tuple[bool, str | None, str | None]:
        """``(fell, reason, message)`` now: the trunk's ``pitch``, the robot's ``lean`` over its
        soles, each foot's ``load`` (N) and sole ``tilt`` (rad) at time ``t`` (s)."""
        if abs(pitch) > out.pitch_limit_rad:
            return True, "tipped", f"trunk pitch {pitch:.3f} rad, past {out.pitch_limit_rad:g} rad"
        if abs(lean) > out.pitch_limit_rad:
            return (
                True,
                "tipped",
                f"robot lean {lean:.3f} rad over its soles, past {out.pitch_limit_rad:g} rad",
            )
        for k in range(2):
            if load[k] > self.threshold and abs(tilt[k]) > out.foot_roll_rad:
                if math.isnan(self.since[k]):
                    self.since[k] = t
                if t - self.since[k] >= out.foot_roll_s:
                    return (
                        True,
                        "foot_rolled",
                        f"sole {k + 1} tilted {tilt[k]:.3f} rad under load for {out.foot_roll_s:g} s",
                    )
            else:
                self.since[k] = math.nan
        return False, None, None
