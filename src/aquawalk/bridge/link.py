"""The client library: the two ends of a bridge link, speaking :mod:`~aquawalk.bridge.protocol`.

- :class:`ControllerLink` (the controller's end): receives readings, sends commands back to
  the robot that sent them.
- :class:`RobotLink` (the robot's end): sends readings to the controller, receives commands.

Both check every datagram (:class:`~aquawalk.bridge.protocol.Codec`), count rejections by
reason, and track the peer's sequence numbers: a sequence seen before is a ``duplicate``, an
older one ``stale`` (both counted as rejected and not delivered as new), a jump forward is
counted in :attr:`Link.sequence_gaps` (datagrams lost in between). A ROS 2 node or a notebook
can use them directly::

    link = RobotLink(("127.0.0.1", 9870))
    link.send_readings(readings, status=ReadingsStatus.START)
    for msg in link.receive(time.monotonic() + 0.004):
        valves = link.codec.command_values(msg)     # 4 valves (6 with the ankles)
        thrust = link.codec.thrust_values(msg)      # None without thrusters
"""

from __future__ import annotations

import time
from collections.abc import Iterable

from ..interface import Readings
from .protocol import Codec, CommandStatus, Kind, Message, ReadingsStatus, RejectCounts, Rejected
from .transport import Address, UdpEndpoint


class Link:
    """One end of a link: checks and counts what it receives of kind ``expect``."""

    def __init__(self, endpoint: UdpEndpoint, expect: Kind, codec: Codec | None = None) -> None:
        self.endpoint = endpoint
        self.expect = expect
        self.codec = codec if codec is not None else Codec()
        self.rejected = RejectCounts()
        self.sequence_gaps = 0
        self.received = 0
        self._last_seq: int | None = None
        self._start_stamp = -1
        self.sent = 0

    def restart(self) -> None:
        """Forget the peer's sequence (a new run numbers its messages from 0 again)."""
        self._last_seq = None

    def close(self) -> None:
        self.endpoint.close()

    def _accept(self, msg: Message) -> bool:
        """Sequence check; True if ``msg`` is new (a duplicate/stale one is counted, not new)."""
        last = self._last_seq
        if last is not None:
            if msg.sequence == last:
                self.rejected.add("duplicate")
                return False
            if msg.sequence < last:
                self.rejected.add("stale")
                return False
            self.sequence_gaps += msg.sequence - last - 1
        self._last_seq = msg.sequence
        return True

    def receive(self, deadline: float) -> list[tuple[Message, Address, bool]]:
        """Checked messages received until one arrives or ``deadline`` (monotonic s) passes:
        ``(message, sender, new)``; ``new`` is False for a duplicate (same sequence as the last)."""
        out: list[tuple[Message, Address, bool]] = []
        for data, addr in self.endpoint.receive(deadline):
            try:
                msg = self.codec.decode(data)
            except Rejected as rej:
                self.rejected.add(rej.reason)
                continue
            if msg.kind != self.expect:
                self.rejected.add("bad_kind")
                continue
            if (
                self.expect == Kind.READINGS
                and msg.status & ReadingsStatus.START
                and msg.timestamp_ns != self._start_stamp
            ):  # a new run (a copy or a resend of a start has its stamp): its numbers begin again
                self._start_stamp = msg.timestamp_ns
                self.restart()
            last = self._last_seq
            new = self._accept(msg)
            if new or (last is not None and msg.sequence == last):
                self.received += 1
                out.append((msg, addr, new))
        return out


class ControllerLink(Link):
    """The controller's end: bound to ``listen``, answering whoever sent the readings."""

    def __init__(
        self, listen: Address, codec: Codec | None = None, endpoint: UdpEndpoint | None = None
    ) -> None:
        super().__init__(endpoint if endpoint is not None else UdpEndpoint(bind=listen), Kind.READINGS, codec)
        self._cmd_seq = 0
        self.robot: Address | None = None

    def restart(self) -> None:
        super().restart()
        self._cmd_seq = 0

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


class RobotLink(Link):
    """The robot's end: sends readings to the controller at ``peer``, receives its commands."""

    def __init__(
        self, peer: Address, codec: Codec | None = None, endpoint: UdpEndpoint | None = None
    ) -> None:
        super().__init__(endpoint if endpoint is not None else UdpEndpoint(peer=peer), Kind.COMMAND, codec)
        self.sequence = -1
        self._stamp = 0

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

    def restart(self) -> None:
        super().restart()
        self.sequence = -1


__all__ = ["CommandStatus", "ControllerLink", "Link", "ReadingsStatus", "RobotLink"]
