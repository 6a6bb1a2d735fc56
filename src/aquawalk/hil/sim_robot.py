"""``aquawalk sim-robot``: the MuJoCo twin as a stand-in robot, its controller across a link.

:class:`RemoteController` takes the in-process controller's place in the run loop
(:func:`~aquawalk.experiments.runner.run_loop`): each period it sends the readings and returns
the command that came back. Two modes:

- ``lockstep``: wait for the command answering these readings before stepping (resending the
  readings every ``[bridge] retransmit_s``). Deterministic: the run is the in-process run, bit
  for bit, whatever the link drops, duplicates, reorders or corrupts.
- ``realtime``: step on the wall clock at the control period. The newest command received by
  the end of a period is applied over the next; when the one answering this period's readings
  is late, the last command is held (``commands_late``: answers that came after their period;
  ``commands_missing``: answers that never came).

Robot-side watchdog: with no valid command for ``[bridge] robot_watchdog_s`` the real-time robot
puts its valves in the safe state (:data:`~aquawalk.interface.SAFE_COMMAND`) and says so; a valid
command resumes. ``safe_state_delays_s`` is, for each trip, the time from the last valid command
received to the trip (measured on the robot's monotonic clock). In lockstep the simulation is
paused while it waits, so a trip is only reported; after ``[bridge] connect_timeout_s`` without a
command the controller is lost and the run goes on in the safe state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..bridge.link import RobotLink
from ..bridge.protocol import CommandStatus, ReadingsStatus
from ..errors import AquawalkError, ParameterError, WorkspaceError
from ..experiments.runner import LoopRun, run_loop
from ..interface import ACTUATOR_NAMES, Command, Readings, Telemetry, safe_command
from ..params import Params
from .control_node import command_columns

FloatArray = NDArray[np.float64]

MODES = ("lockstep", "realtime")
#: columns the robot's log adds after those of ``walk``'s log (the boom mount without thrust;
#: :func:`robot_columns` gives them for any robot)
ROBOT_COLUMNS: tuple[str, ...] = (*(f"valve_{n}" for n in ACTUATOR_NAMES), "robot_safe", "command_ack")


def robot_columns(params: Params) -> tuple[str, ...]:
    """The columns the robot's log adds after those of ``walk``'s log: the command applied
    (``valve_*`` of every actuator, ``thrust_*`` of every thruster), ``robot_safe``, ``command_ack``."""
    return (*command_columns(params), "robot_safe", "command_ack")


#: how many times the END message is sent (a datagram may be lost)
END_COPIES = 3


class BridgeError(AquawalkError):
    """The link cannot carry the run (no controller answers)."""


class RemoteController:
    """A stand-in for the controller in the run loop, speaking to the real one over ``link``."""

    def __init__(
        self,
        link: RobotLink,
        params: Params,
        mode: str = "lockstep",
        *,
        max_ticks: int = 1,
        notify: Callable[[str], None] | None = None,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}")
        self.link = link
        self.mode = mode
        self.period = params.control.period_s
        self.watchdog_s = params.bridge.robot_watchdog_s
        self.retransmit_s = params.bridge.retransmit_s
        self.connect_timeout_s = params.bridge.connect_timeout_s
        self.notify = notify or (lambda _msg: None)
        #: the controller's references are not sent over the link: NaN in the log
        self.telemetry = Telemetry.of_record(np.full(1, np.nan, dtype=Telemetry.layout.dtype))
        #: the command applied over the next period (valves, ankles, thrust)
        self.command = Command.empty()
        #: so the run loop does not take those NaN references for a diverged controller
        self.references_known = False
        #: the robot's actuators (4 valves; 6 with the free mount's ankles) and thrusters (0: none)
        self.n_actuators = 6 if params.robot.mount == "free" else 4
        self.n_thrusters = params.robot.thrusters.count if params.thrust.enabled else 0
        self.mount = params.robot.mount
        # a command for another robot is rejected by the link (``mismatch``), never applied
        link.expect_parts(ankles=self.n_actuators == 6, thrust=self.n_thrusters > 0)
        link.period_s = self.period
        #: the thrust commands applied over the next period (None without thrusters)
        self.thrust_command: FloatArray | None = np.zeros(self.n_thrusters) if self.n_thrusters else None
        self.columns = robot_columns(params)
        self.applied = np.full((max(max_ticks, 1), len(self.columns)), np.nan)
        self.ticks = 0
        self.commands_late = 0
        self.commands_on_time = 0
        self.watchdog_trips = 0
        self.safe_state_delays_s: list[float] = []
        self.safe_ticks = 0
        self.overruns = 0
        self.resends = 0
        self._safe_cmd = safe_command(self.n_actuators)
        self._held = self._safe_cmd.copy()
        self._safe_thrust = np.zeros(self.n_thrusters)
        self._held_thrust = self._safe_thrust.copy()
        self._held_ack = -1
        self._safe = False
        self._last_valid = time.monotonic()
        self._next_tick = 0.0
        self._first = True
        self._fault: str | None = None
        self._lost = False
        self.controller_safe = 0
        #: time the first readings waited for the controller to answer, s
        self.connect_wait_s = 0.0
        #: per answered readings (lockstep: every period; real time: those answered within their
        #: period), the time from first sending them to receiving their answer, s
        self.round_trip_s: list[float] = []
        self._sent_at = 0.0
        self._timed_seq = -1

    # ------------------------------------------------------------------ LoopController
    def reset(self, readings: Readings, com_x: float = 0.0) -> None:
        """A new run: the next readings go out flagged START (the controller resets on them)."""
        self.link.restart()
        self._timed_seq = -1
        self._first = True
        self._held = self._safe_cmd.copy()
        self._held_thrust = self._safe_thrust.copy()
        self._held_ack = -1
        self._last_valid = time.monotonic()

    def step(self, r: Readings) -> Command:
        status = ReadingsStatus.START if self._first else ReadingsStatus(0)
        if self._safe or self._lost:
            status |= ReadingsStatus.ROBOT_SAFE
        seq = self.link.send_readings(r, status)
        self._sent_at = time.perf_counter()
        if self._first:
            self._last_valid = time.monotonic()
        if self.mode == "lockstep" or self._first:
            t_first = time.monotonic()
            u = self._wait_for(seq, r, status)
            if self._first:
                self.connect_wait_s = time.monotonic() - t_first
            self._next_tick = time.monotonic() + self.period
        else:
            u = self._wait_period(seq)
        self._first = False
        if self._fault is not None:
            raise WorkspaceError("controller", (math.nan, math.nan), self._fault)
        k = self.ticks
        if k >= self.applied.shape[0]:
            grown = np.full((2 * self.applied.shape[0], self.applied.shape[1]), np.nan)
            grown[:k] = self.applied[:k]
            self.applied = grown
        row = self.applied[k]
        na, nt = self.n_actuators, self.n_thrusters
        row[0:na] = u
        if self.thrust_command is not None:
            row[na : na + nt] = self.thrust_command
        safe = self._safe and (self.mode == "realtime" or self._lost)
        row[na + nt] = 1.0 if safe else 0.0
        row[na + nt + 1] = self._held_ack
        self.ticks += 1
        if safe:
            self.safe_ticks += 1
        c = self.command.record[0]
        c["valve_command"] = u[:4]
        c["ankle_command"][: na - 4] = u[4:na]
        if self.thrust_command is not None:
            c["thrust_command"][:nt] = self.thrust_command
        return self.command

    # ------------------------------------------------------------------ waiting
    def _mismatch_error(self) -> ParameterError:
        """The controller answers only with commands for another robot (ankles or thrusters the
        robot lacks, or not commanding those it has): the two ends have different parameters."""
        status = self.link.mismatched_status or 0
        n = self.link.rejected.counts["mismatch"]
        limit = self.connect_timeout_s
        wait = f"{n} command(s) rejected as mismatch within bridge.connect_timeout_s = {limit:g} s"
        ankles = bool(status & CommandStatus.ANKLES)
        if ankles != (self.n_actuators == 6):
            has = "has ankle commands" if ankles else "has no ankle commands"
            return ParameterError(
                "robot.mount",
                self.mount,
                f"must be the controller's: its command {has} ({wait}; start both with the same --mount)",
            )
        has = "has thrust commands" if status & CommandStatus.THRUST else "has no thrust commands"
        return ParameterError(
            "thrust.enabled",
            self.n_thrusters > 0,
            f"must be the controller's: its command {has} ({wait}; start both with the same [thrust])",
        )

    def _values(self, msg: Any) -> None:
        """Hold the commands of ``msg``."""
        self._held = self.link.codec.command_values(msg)
        t = self.link.codec.thrust_values(msg)
        if t is not None:
            self._held_thrust = t[: self.n_thrusters]

    def _take(self, got: list[Any], seq: int, late_from: int) -> bool:
        """Apply the newest valid commands of ``got``; True if one answers ``seq``."""
        answered = False
        for msg, _addr, new in got:
            if not new:
                continue
            if msg.ack > seq:  # answers readings not sent yet: not ours
                self.link.rejected.add("stale")
                continue
            self._last_valid = time.monotonic()
            if self._safe:
                self._safe = False
                self.notify(f"robot watchdog: commands again at readings {seq}; valves resumed")
            if msg.status & CommandStatus.CONTROLLER_SAFE:
                # the controller's watchdog: not an answer to readings (lockstep keeps waiting for
                # one); in real time the valves go to the safe state it sends
                self.controller_safe += 1
                if self.mode == "realtime" and msg.ack >= self._held_ack:
                    self._values(msg)
                continue
            if msg.status & CommandStatus.FAULT:
                self._fault = "the controller reported a fault (status FAULT) and commanded the safe state"
            if msg.ack > self._held_ack:
                if msg.ack < late_from:
                    self.commands_late += 1
                self._values(msg)
                self._held_ack = msg.ack
            if msg.ack == seq:
                answered = True
                if self._timed_seq != seq:  # the first answer (a repeat may follow)
                    self._timed_seq = seq
                    self.round_trip_s.append(time.perf_counter() - self._sent_at)
        return answered

    def _check_watchdog(self) -> None:
        now = time.monotonic()
        if not self._safe and now - self._last_valid >= self.watchdog_s:
            self._safe = True
            self.watchdog_trips += 1
            delay = now - self._last_valid
            self.safe_state_delays_s.append(delay)
            what = (
                "valves in the safe state"
                if self.mode == "realtime"
                else "simulation paused, waiting for the controller (lockstep)"
            )
            self.notify(
                f"robot watchdog: no valid command for {delay:.3f} s "
                f"(bridge.robot_watchdog_s = {self.watchdog_s:g}); {what}"
            )

    def _command(self) -> FloatArray:
        """The valve commands to apply (the thrust commands to :attr:`thrust_command`)."""
        if self.thrust_command is not None:
            self.thrust_command[:] = self._safe_thrust if self._safe else self._held_thrust
        return self._safe_cmd.copy() if self._safe else self._held.copy()

    def _answered(self) -> FloatArray:
        """Lockstep: the commands answering the readings."""
        if self.thrust_command is not None:
            self.thrust_command[:] = self._held_thrust
        return self._held.copy()

    def _safe_state(self) -> FloatArray:
        if self.thrust_command is not None:
            self.thrust_command[:] = self._safe_thrust
        return self._safe_cmd.copy()

    def _wait_for(self, seq: int, r: Readings, status: ReadingsStatus) -> FloatArray:
        """Lockstep: wait for the answer to ``seq``, resending the readings every
        ``retransmit_s``. The simulation is paused meanwhile: after ``robot_watchdog_s`` without
        a valid command the trip is counted and reported, and the robot keeps waiting; after
        ``connect_timeout_s`` the controller is lost and the run goes on in the safe state
        (each period still waiting one period for a controller that comes back)."""
        now = time.monotonic()
        if self._lost:
            give_up = now + self.period
        elif self._first:  # the controller may still be starting
            give_up = now + self.connect_timeout_s
        else:
            give_up = self._last_valid + self.connect_timeout_s
        resend_at = now + self.retransmit_s
        while True:
            wake = min(resend_at, give_up)
            if not self._safe and not self._first:
                wake = min(wake, self._last_valid + self.watchdog_s)
            got = self.link.receive(wake)
            if self._take(got, seq, seq):
                self.commands_on_time += 1
                self._lost = False
                return self._answered()
            now = time.monotonic()
            if not self._first:
                self._check_watchdog()
            if now >= give_up:
                if self._first:
                    if self.link.rejected.counts["mismatch"]:
                        raise self._mismatch_error()
                    limit = self.connect_timeout_s
                    rejected = {k: v for k, v in self.link.rejected.to_dict().items() if v}
                    seen = f" (datagrams rejected: {rejected})" if rejected else ""
                    raise BridgeError(
                        f"no controller answered within bridge.connect_timeout_s = {limit:g} s{seen}"
                    )
                if not self._lost:
                    self._lost = True
                    self.notify(
                        f"no valid command for {now - self._last_valid:.3f} s "
                        f"(bridge.connect_timeout_s = {self.connect_timeout_s:g}): controller lost, "
                        "the run goes on in the safe state"
                    )
                return self._safe_state()
            if now >= resend_at:
                self.link.send_readings(r, status, resend=True)
                self.resends += 1
                resend_at = now + self.retransmit_s

    def _wait_period(self, seq: int) -> FloatArray:
        """Real time: collect commands until this period ends; the newest applies."""
        deadline = self._next_tick
        answered = False
        while True:
            got = self.link.receive(deadline)
            if self._take(got, seq, seq) and not answered:
                answered = True
                self.commands_on_time += 1
            if time.monotonic() >= deadline:
                break
        self._check_watchdog()
        now = time.monotonic()
        self._next_tick = deadline + self.period
        if now > self._next_tick:  # the robot's own loop fell behind: restart the clock
            self.overruns += 1
            self._next_tick = now + self.period
        return self._command()

    def finish(self) -> None:
        """Tell the controller the run is over."""
        r = Readings.empty()
        seq = self.link.send_readings(r, ReadingsStatus.END)
        for _ in range(END_COPIES - 1):
            self.link.send_readings(r, ReadingsStatus.END, resend=True)
        del seq

    # ------------------------------------------------------------------ results
    def stats(self) -> dict[str, Any]:
        missing = self.ticks - self.commands_on_time - self.commands_late
        return {
            "mode": self.mode,
            "commands_late": self.commands_late,
            "commands_missing": max(missing, 0),
            "watchdog_trips": self.watchdog_trips,
            "safe_state_delays_s": list(self.safe_state_delays_s),
            "safe_state_s": self.safe_ticks * self.period,
            "rejected": self.link.rejected.to_dict(),
            "sequence_gaps": self.link.sequence_gaps,
            "resends": self.resends,
            "controller_safe_commands": self.controller_safe,
            "connect_wait_s": self.connect_wait_s,
            "overruns": self.overruns,
            "round_trip_us_p50": _percentile_us(self.round_trip_s[1:], 50),
            "round_trip_us_p99": _percentile_us(self.round_trip_s[1:], 99),
            "round_trip_us_max": 1e6 * max(self.round_trip_s[1:]) if len(self.round_trip_s) > 1 else None,
        }


def _percentile_us(values: list[float], q: float) -> float | None:
    return 1e6 * float(np.percentile(values, q)) if values else None


def run_sim_robot(
    params: Params,
    link: RobotLink,
    duration_s: float,
    *,
    mode: str = "lockstep",
    seed: int = 0,
    notify: Callable[[str], None] | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[LoopRun, RemoteController]:
    """Run the twin (``params``) for ``duration_s`` s with its controller across ``link``."""
    n_ticks = math.floor(duration_s / params.control.period_s + 1e-9) + 1
    remote = RemoteController(link, params, mode, max_ticks=n_ticks, notify=notify)
    try:
        run = run_loop(params, remote, duration_s, seed=seed, progress=progress)
    finally:
        remote.finish()
    return run, remote


__all__ = ["MODES", "ROBOT_COLUMNS", "BridgeError", "RemoteController", "robot_columns", "run_sim_robot"]
