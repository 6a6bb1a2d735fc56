"""``aquawalk control``: the walking controller as a process answering readings with commands.

:class:`ControllerNode` listens on a :class:`~aquawalk.bridge.link.ControllerLink`. Each new
valid readings message is given to the :class:`~aquawalk.control.controller.WalkingController`
and answered with its valve command (ack = the readings' sequence). A readings message flagged
START begins a run (a fresh controller, reset on those readings, as ``walk`` does in process);
END closes it. A repeat of the readings just answered (a resend, or a duplicated datagram) is
answered with the same command again, flagged REPEAT, without stepping the controller.

Watchdog: during a run, with no valid readings for ``[bridge] watchdog_s`` the node commands the
safe state (:data:`~aquawalk.interface.SAFE_COMMAND`, status CONTROLLER_SAFE) once per control
period to the last robot heard, and says so; the next valid readings resume control.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..bridge.link import ControllerLink
from ..bridge.protocol import CommandStatus, ReadingsStatus
from ..control.controller import ControllerConfig, WalkingController
from ..errors import WorkspaceError
from ..experiments.runner import LOG_COLUMNS, TRUTH_COLUMNS, RunLog
from ..interface import ACTUATOR_NAMES, ANKLE_NAMES, Readings, safe_command
from ..params import Params
from ..planning.gait import Gait

FloatArray = NDArray[np.float64]

#: columns the controller's log adds after those of ``walk``'s log (the boom mount, no thrust;
#: :func:`node_columns` gives them for any robot)
NODE_COLUMNS: tuple[str, ...] = (
    *(f"valve_{n}" for n in ACTUATOR_NAMES),
    "command_status",
    "readings_sequence",
    "compute_us",
)
CONTROL_LOG_COLUMNS: tuple[str, ...] = LOG_COLUMNS + NODE_COLUMNS


def command_columns(params: Params) -> tuple[str, ...]:
    """Log columns of a command sent or applied: ``valve_*`` of every actuator (the ankles' on the
    free mount), then ``thrust_*`` (N) of every thruster with ``[thrust] enabled``."""
    names = ACTUATOR_NAMES + (ANKLE_NAMES if params.robot.mount == "free" else ())
    thrust = params.robot.thrusters.count if params.thrust.enabled else 0
    return (*(f"valve_{n}" for n in names), *(f"thrust_{i + 1}" for i in range(thrust)))


def node_columns(params: Params) -> tuple[str, ...]:
    """The columns the controller's log adds after those of ``walk``'s log, for ``params``."""
    return (*command_columns(params), "command_status", "readings_sequence", "compute_us")


#: how often (s) an idle node looks at its stop flag
IDLE_POLL_S = 0.05


def percentile_us(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


@dataclasses.dataclass
class ControlReport:
    """What the node did (``aquawalk control --json`` prints :meth:`to_json_dict`)."""

    ticks: int = 0
    late_ticks: int = 0
    compute_us: list[float] = dataclasses.field(default_factory=list)
    turnaround_us: list[float] = dataclasses.field(default_factory=list)
    rejected: dict[str, int] = dataclasses.field(default_factory=dict)
    sequence_gaps: int = 0
    watchdog_trips: int = 0
    runs: int = 0
    repeats: int = 0
    safe_commands: int = 0
    faults: int = 0
    period_s: float = math.nan

    def to_json_dict(self) -> dict[str, Any]:
        c = self.compute_us
        return {
            "ticks": self.ticks,
            "late_ticks": self.late_ticks,
            "compute_us_p50": percentile_us(c, 50),
            "compute_us_p99": percentile_us(c, 99),
            "compute_us_max": max(c) if c else None,
            "rejected": dict(self.rejected),
            "sequence_gaps": self.sequence_gaps,
            "watchdog_trips": self.watchdog_trips,
            "runs": self.runs,
            "repeats": self.repeats,
            "safe_commands": self.safe_commands,
            "faults": self.faults,
            "turnaround_us_p50": percentile_us(self.turnaround_us, 50),
            "turnaround_us_p99": percentile_us(self.turnaround_us, 99),
            "period_s": self.period_s,
        }


class _GrowingLog:
    """Rows of ``columns``, preallocated and grown in chunks."""

    def __init__(self, columns: tuple[str, ...], capacity: int = 16_384) -> None:
        self.columns = columns
        self.data = np.full((capacity, len(columns)), np.nan)
        self.n = 0
        self.col = {c: k for k, c in enumerate(columns)}

    def next_row(self) -> FloatArray:
        if self.n >= self.data.shape[0]:
            grown = np.full((2 * self.data.shape[0], self.data.shape[1]), np.nan)
            grown[: self.n] = self.data[: self.n]
            self.data = grown
        row: FloatArray = self.data[self.n]
        self.n += 1
        return row

    def run_log(self) -> RunLog:
        return RunLog(self.columns, self.data[: self.n].copy())


class ControllerNode:
    """The controller behind a link (see the module docstring).

    ``notify`` receives the node's one-line messages (watchdog trips, runs); ``max_ticks``
    stops it after that many commands computed; ``log``: keep a row per command.
    """

    def __init__(
        self,
        params: Params,
        gait: Gait,
        config: ControllerConfig,
        link: ControllerLink,
        *,
        max_ticks: int | None = None,
        log: bool = True,
        notify: Callable[[str], None] | None = None,
    ) -> None:
        self.params = params
        self.gait = gait
        self.config = config
        self.link = link
        self.max_ticks = max_ticks
        self.notify = notify or (lambda _msg: None)
        self.period = params.control.period_s
        self.watchdog_s = params.bridge.watchdog_s
        self.report = ControlReport(period_s=self.period)
        #: actuators commanded (4 valves; 6 with the free mount's ankles) and thrusters (0: none)
        self.n_actuators = 6 if params.robot.mount == "free" else 4
        self.n_thrusters = params.robot.thrusters.count if params.thrust.enabled else 0
        self.log = _GrowingLog(LOG_COLUMNS + node_columns(params)) if log else None
        self._spare: WalkingController | None = self._make()
        self.ctrl: WalkingController | None = None
        self.readings = Readings.empty()

    def _make(self) -> WalkingController:
        return WalkingController(self.params, self.gait, self.config)

    def _fresh(self) -> WalkingController:
        ctrl = self._spare if self._spare is not None else self._make()
        self._spare = None
        return ctrl

    def serve(self, stop: Callable[[], bool] = lambda: False) -> ControlReport:
        """Answer readings until ``stop()`` is true or ``max_ticks`` commands were computed."""
        link, rep = self.link, self.report
        active = tripped = False
        last_valid = time.monotonic()
        next_safe = 0.0
        last_ack = 0
        # (readings sequence, command, thrust command, status)
        cached: tuple[int, FloatArray, FloatArray | None, int] | None = None
        safe = safe_command(self.n_actuators)
        #: the thrusters' safe state: off (None without thrusters)
        safe_thrust = np.zeros(self.n_thrusters) if self.n_thrusters else None
        try:
            while not stop() and not (self.max_ticks is not None and rep.ticks >= self.max_ticks):
                now = time.monotonic()
                if not active:
                    deadline = now + IDLE_POLL_S
                elif tripped:
                    deadline = min(next_safe, now + IDLE_POLL_S)
                else:
                    deadline = min(last_valid + self.watchdog_s, now + IDLE_POLL_S)
                for msg, addr, new in link.receive(deadline):
                    t_recv = time.perf_counter_ns()
                    if not new:
                        if (
                            cached is not None
                            and cached[0] == msg.sequence
                            and not (msg.status & ReadingsStatus.END)
                        ):
                            again = cached[3] | int(CommandStatus.REPEAT)
                            link.send_command(cached[1], msg.sequence, again, addr, thrust=cached[2])
                            rep.repeats += 1
                        continue
                    if msg.status & ReadingsStatus.END:
                        if active:
                            self.notify(f"run ended at readings {msg.sequence}")
                        active = tripped = False
                        cached = None
                        if self._spare is None:
                            self._spare = self._make()
                        continue
                    r = link.codec.fill_readings(msg, self.readings)
                    if msg.status & ReadingsStatus.START or self.ctrl is None:
                        if not msg.status & ReadingsStatus.START:
                            self.notify(f"joined a run at t = {r.t:.3f} s (no START seen)")
                        self.ctrl = self._fresh()
                        self.ctrl.reset(r, com_x=0.0)
                        rep.runs += 1
                        self.notify(f"run {rep.runs} started at t = {r.t:.3f} s")
                    if tripped:
                        gap = time.monotonic() - last_valid
                        self.notify(f"watchdog: valid readings again after {gap:.3f} s; control resumed")
                        tripped = False
                    active = True
                    last_valid = time.monotonic()
                    last_ack = msg.sequence
                    cached = self._answer(r, msg.sequence, addr, t_recv, safe, safe_thrust)
                    if self.max_ticks is not None and rep.ticks >= self.max_ticks:
                        break
                now = time.monotonic()
                if active and not tripped and now - last_valid >= self.watchdog_s:
                    tripped = True
                    rep.watchdog_trips += 1
                    self.notify(
                        f"watchdog: no valid readings for {now - last_valid:.3f} s "
                        f"(bridge.watchdog_s = {self.watchdog_s:g}); commanding the safe state"
                    )
                    next_safe = now
                if tripped and now >= next_safe:
                    link.send_command(safe, last_ack, int(CommandStatus.CONTROLLER_SAFE), thrust=safe_thrust)
                    rep.safe_commands += 1
                    next_safe = now + self.period
        finally:
            rep.rejected = link.rejected.to_dict()
            rep.sequence_gaps = link.sequence_gaps
        return rep

    def _answer(
        self,
        r: Readings,
        sequence: int,
        addr: Any,
        t_recv: int,
        safe: FloatArray,
        safe_thrust: FloatArray | None,
    ) -> tuple[int, FloatArray, FloatArray | None, int]:
        """Compute the command for the readings ``r`` (number ``sequence``, received at
        ``t_recv`` ns) and send it to ``addr``; the safe state on a workspace fault. Returns what
        is kept to answer a repeat of the same readings."""
        link, rep = self.link, self.report
        assert self.ctrl is not None
        c0 = time.perf_counter_ns()
        status = 0
        try:
            command = self.ctrl.step(r)
            u = command.actuators(len(safe))
            thrust = command.thrust_command[: safe_thrust.size].copy() if safe_thrust is not None else None
        except WorkspaceError as err:
            u, thrust, status = safe, safe_thrust, int(CommandStatus.FAULT)
            rep.faults += 1
            self.notify(f"fault at t = {r.t:.3f} s: {err}; commanding the safe state")
        c1 = time.perf_counter_ns()
        # within the protocol's range (the plant clips to it as well): the free mount's
        # ankle limit may ask a little beyond a spool's end
        u = np.clip(u, -1.0, 1.0)
        link.send_command(u, sequence, status, addr, thrust=thrust)
        t_sent = time.perf_counter_ns()
        us = (c1 - c0) / 1000.0
        rep.compute_us.append(us)
        rep.turnaround_us.append((t_sent - t_recv) / 1000.0)
        rep.ticks += 1
        if us * 1e-6 > self.period:
            rep.late_ticks += 1
        kept = None if thrust is None else thrust.copy()
        cached = (sequence, np.array(u, dtype=float), kept, status)
        if self.log is not None:
            self._log_row(r, u, thrust, status, sequence, us)
        return cached

    def _log_row(
        self, r: Readings, u: FloatArray, thrust: FloatArray | None, status: int, seq: int, us: float
    ) -> None:
        assert self.log is not None and self.ctrl is not None
        row = self.log.next_row()
        c = self.log.col
        row[c["t"]] = r.t
        jp, fv = r.joint_position, r.fluid_velocity
        for k, n in enumerate(ACTUATOR_NAMES):
            row[c[n]] = jp[k]
        k0 = c["valve_Q1"]
        row[k0 : k0 + len(u)] = u
        if thrust is not None:
            k1 = c["thrust_1"]
            row[k1 : k1 + len(thrust)] = thrust
        row[c["sensed_fluid_x"]], row[c["sensed_fluid_y"]], row[c["sensed_fluid_z"]] = fv[0], fv[1], fv[2]
        n_truth = len(TRUTH_COLUMNS)
        row[n_truth : len(LOG_COLUMNS)] = self.ctrl.reference
        row[c["command_status"]] = status
        row[c["readings_sequence"]] = seq
        row[c["compute_us"]] = us

    def run_log(self) -> RunLog | None:
        return None if self.log is None else self.log.run_log()


__all__ = [
    "CONTROL_LOG_COLUMNS",
    "NODE_COLUMNS",
    "ControlReport",
    "ControllerNode",
    "command_columns",
    "node_columns",
]
