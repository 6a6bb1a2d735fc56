"""The client library: the two ends of a bridge link, speaking :mod:`~aquawalk.bridge.protocol`.

- :class:`ControllerLink` (the controller's end): receives readings, sends commands back to
  the robot that sent them.
- :class:`RobotLink` (the robot's end): sends readings to the controller, receives commands.

Both check every datagram (:class:`~aquawalk.bridge.protocol.Codec`, with the shared key if
given), and what they know of the peer (:mod:`~aquawalk.bridge.peer`): a datagram from another
address than the run's peer is ``foreign``; a sequence seen before is a ``duplicate``, an older
one ``stale``, one further ahead than the peer can have gone ``out_of_window`` (all counted as
rejected, none delivered as new); a jump forward is counted in :attr:`Link.sequence_gaps`
(datagrams lost in between). The robot's end rejects a command for another robot
(``mismatch``: ankle or thrust commands it lacks, or lacking those it has, once
:meth:`RobotLink.expect_parts` is called); the controller's end readings whose time jumps
(``time_jump``). A ROS 2 node or a notebook can use them directly::

    link = RobotLink(("127.0.0.1", 9870))
    link.send_readings(readings, status=ReadingsStatus.START)
    for msg, sender, new in link.receive(time.monotonic() + 0.004):
        valves = link.codec.command_values(msg)     # 4 valves (6 with the ankles)
        thrust = link.codec.thrust_values(msg)      # None without thrusters
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

from ..interface import Readings
from .peer import Pin, ReadingsClock, SequenceWindow
from .protocol import Codec, CommandStatus, Kind, Message, ReadingsStatus, RejectCounts, Rejected
from .transport import Address, UdpEndpoint

#: the control period the links assume unless told (``[control] period_s``'s default), s
DEFAULT_PERIOD_S = 0.004
#: status bits as plain integers (cheaper to test than the flags, per datagram)
_START, _END = int(ReadingsStatus.START), int(ReadingsStatus.END)


class Link:
    """One end of a link: checks and counts what it receives of kind ``expect``.

    ``period_s``: the control period (the sequence window grows with the time elapsed, in
    periods); ``release_s``: silence of the pinned peer after which another may take its place
    (None: only :meth:`restart` frees it); ``clock``: the monotonic clock, s.
    """

    def __init__(
        self,
        endpoint: UdpEndpoint,
        expect: Kind,
        codec: Codec | None = None,
        *,
        period_s: float = DEFAULT_PERIOD_S,
        release_s: float | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.endpoint = endpoint
        self.expect = expect
        self.codec = codec if codec is not None else Codec()
        self.clock = clock
        self.rejected = RejectCounts()
        self.sequence_gaps = 0
        self.received = 0
        self.pin = Pin(release_s)
        self.window = SequenceWindow(period_s)
        self._start_stamp = -1
        self.sent = 0

    @property
    def period_s(self) -> float:
        """The control period, s (the robot's ``[control] period_s``)."""
        return self.window.period_s

    @period_s.setter
    def period_s(self, value: float) -> None:
        self.window.period_s = value

    def forget_peer(self) -> None:
        """Forget what the peer sent (another peer, or a new run of it)."""
        self.window.clear()

    def restart(self) -> None:
        """A new run: forget the peer's sequence (a new run numbers its messages from 0 again)."""
        self.forget_peer()

    def close(self) -> None:
        self.endpoint.close()

    def _refuse(self, msg: Message, step: int, now: float) -> str | None:
        """The reason a message new by its sequence is refused, or None (an end's own checks)."""
        return None

    def _accepted(self, msg: Message, now: float) -> None:
        """A new message was accepted (an end's own bookkeeping)."""

    def receive(self, deadline: float) -> list[tuple[Message, Address, bool]]:
        """Checked messages received until one arrives or ``deadline`` (monotonic s) passes:
        ``(message, sender, new)``; ``new`` is False for a duplicate (same sequence as the last)."""
        out: list[tuple[Message, Address, bool]] = []
        for data, addr in self.endpoint.receive(deadline):
            got = self._check(data, addr, self.clock())
            if got is not None:
                self.received += 1
                out.append((got[0], addr, got[1]))
        return out

    def _check(self, data: bytes, addr: Address, now: float) -> tuple[Message, bool] | None:
        """``(message, new)`` of a datagram that passes every check, else None (counted)."""
        if self.pin.foreign(addr, now):
            self.rejected.add("foreign")
            return None
        try:
            msg = self.codec.decode(data)
        except Rejected as rej:
            self.rejected.add(rej.reason)
            return None
        if msg.kind != self.expect:
            self.rejected.add("bad_kind")
            return None
        if self.pin.is_new(addr):  # another peer than the last: its numbers are its own
            self.forget_peer()
        if (
            self.expect == Kind.READINGS and msg.status & _START and msg.timestamp_ns != self._start_stamp
        ):  # a new run (a copy or a resend of a start has its stamp): its numbers begin again
            self._start_stamp = msg.timestamp_ns
            self.restart()
        reason, step = self.window.verdict(msg.sequence, now)
        if reason is None:
            reason = self._refuse(msg, step, now)
        if reason == "duplicate":
            self.rejected.add(reason)
            self.pin.heard(now)
            return msg, False
        if reason is not None:
            self.rejected.add(reason)
            return None
        self.sequence_gaps += max(step - 1, 0)
        self.window.accept(msg.sequence, now)
        self.pin.hold(addr, now)
        self._accepted(msg, now)
        return msg, True


class ControllerLink(Link):
    """The controller's end: bound to ``listen``, answering the robot of the run.

    It pins the robot whose readings it accepts first, and takes another's only once that one has
    ended its run (``END``) or been silent for ``release_s`` (``[bridge] watchdog_s``: the
    controller's watchdog has tripped). Readings whose time jumps are ``time_jump``.
    """

    def __init__(
        self,
        listen: Address,
        codec: Codec | None = None,
        endpoint: UdpEndpoint | None = None,
        *,
        period_s: float = DEFAULT_PERIOD_S,
        release_s: float = 0.1,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        super().__init__(
            endpoint if endpoint is not None else UdpEndpoint(bind=listen),
            Kind.READINGS,
            codec,
            period_s=period_s,
            release_s=release_s,
            clock=clock,
        )
        self._cmd_seq = 0
        self.robot: Address | None = None
        self.time = ReadingsClock()

    def forget_peer(self) -> None:
        super().forget_peer()
        self.time.clear()

    def restart(self) -> None:
        super().restart()
        self._cmd_seq = 0

    def _refuse(self, msg: Message, step: int, now: float) -> str | None:
        if msg.status & _END:
            return None  # its payload is zeros, its time too
        t = self.codec.readings_time(msg)
        return "time_jump" if self.time.jumps(t, step, now, self.period_s) else None

    def _accepted(self, msg: Message, now: float) -> None:
        if msg.status & _END:
            self.pin.release()
        else:
            self.time.accept(self.codec.readings_time(msg), now)

    def receive(self, deadline: float) -> list[tuple[Message, Address, bool]]:
        got = super().receive(deadline)
        if got:
            self.robot = got[-1][1]
        return got

    def send_command(
        self,
        command: Iterable[float],
        ack: int,
        status: int = 0,
        to: Address | None = None,
        *,
        thrust: Iterable[float] | None = None,
    ) -> None:
        """Send a command answering readings ``ack`` to ``to`` (default: the last robot heard):
        ``command`` the 4 valves (6 with the free mount's ankles), ``thrust`` the thrust commands
        (N per thruster; None: no thrusters)."""
        data = self.codec.encode_command(
            command, self._cmd_seq, ack, thrust=thrust, status=int(status), timestamp_ns=time.monotonic_ns()
        )
        self._cmd_seq += 1
        self.sent += 1
        self.endpoint.send(data, to or self.robot)


#: the status bits that say which parts a command holds
PARTS = CommandStatus.ANKLES | CommandStatus.THRUST
_PARTS = int(PARTS)


class RobotLink(Link):
    """The robot's end: sends readings to the controller at ``peer``, receives its commands.

    It accepts commands from the controller's address only (the endpoint's ``peer``, numeric: the
    address it sends its readings to, pinned again at each run's start, :meth:`restart`).
    """

    def __init__(
        self,
        peer: Address,
        codec: Codec | None = None,
        endpoint: UdpEndpoint | None = None,
        *,
        period_s: float = DEFAULT_PERIOD_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        super().__init__(
            endpoint if endpoint is not None else UdpEndpoint(peer=peer),
            Kind.COMMAND,
            codec,
            period_s=period_s,
            clock=clock,
        )
        self.sequence = -1
        self._stamp = 0
        self._parts: int | None = None
        self._pin_controller()
        #: the status of the last command rejected as ``mismatch`` (None: none so far)
        self.mismatched_status: int | None = None

    def expect_parts(self, *, ankles: bool, thrust: bool) -> None:
        """The robot's actuators: from now on a command must hold ankle commands (status ANKLES)
        exactly when ``ankles``, and thrust commands (THRUST) exactly when ``thrust``."""
        self._parts = (CommandStatus.ANKLES if ankles else 0) | (CommandStatus.THRUST if thrust else 0)

    def _refuse(self, msg: Message, step: int, now: float) -> str | None:
        if self._parts is not None and msg.status & _PARTS != self._parts:
            self.mismatched_status = msg.status
            return "mismatch"
        return None

    def send_readings(self, r: Readings, status: int = 0, *, resend: bool = False) -> int:
        """Send ``r`` with the next sequence number (``resend``: the same number again, flagged
        RESEND); returns the sequence sent."""
        if not resend:
            self.sequence += 1
            self._stamp = time.monotonic_ns()
        else:
            status |= ReadingsStatus.RESEND
        data = self.codec.encode_readings(r, self.sequence, status=int(status), timestamp_ns=self._stamp)
        self.sent += 1
        self.endpoint.send(data)
        return self.sequence

    def _pin_controller(self) -> None:
        if self.endpoint.peer is not None:
            self.pin.hold(self.endpoint.peer, self.clock())

    def restart(self) -> None:
        super().restart()
        self.pin.clear()
        self._pin_controller()
        self.sequence = -1


__all__ = [
    "DEFAULT_PERIOD_S",
    "PARTS",
    "CommandStatus",
    "ControllerLink",
    "Link",
    "ReadingsStatus",
    "RobotLink",
]
