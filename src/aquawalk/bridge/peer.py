"""What an end of a link accepts from its peer beyond a well-formed datagram: the peer's
address, its sequence numbers, the readings' time (docs/protocol.md, "Behaviour").

- :class:`Pin`: the address of the peer of a run. Datagrams from any other address are
  ``foreign``. The robot pins the controller it sends its readings to, at each run's start;
  the controller pins the robot whose readings start a run, until that robot ends it (``END``)
  or has been silent for a time (then another may start one).
- :class:`SequenceWindow`: a message is new when its sequence is ahead of the last accepted,
  with wrap-around (:func:`~aquawalk.bridge.protocol.sequence_step`), and by no more than the
  peer can have sent since: :data:`WINDOW_BASE` plus :data:`WINDOW_PER_PERIOD` per control
  period elapsed since the last message accepted. The same sequence is a ``duplicate``, one
  behind ``stale``, one further ahead ``out_of_window``: no single datagram moves the
  sequence a receiver expects, nor locks its genuine peer out.
- :class:`ReadingsClock`: a new readings message's time ``t`` may not go back, nor forward by
  more than the periods its sequence advanced plus the time elapsed here plus
  :data:`TIME_SLACK_S` (``time_jump``).

Every check takes the time ``now`` from the caller (the monotonic clock of the link).
"""

from __future__ import annotations

from .protocol import sequence_step
from .transport import Address

#: messages a peer may be ahead of the last one accepted from it, whatever the time elapsed
WINDOW_BASE = 1024
#: messages a peer may send per control period (the controller's commands: an answer, a repeat
#: of it, a safe command; the robot's readings: one)
WINDOW_PER_PERIOD = 4
#: how much more a readings' time may advance than its sequence and the time elapsed allow, s
TIME_SLACK_S = 1.0


class Pin:
    """The peer's address; ``release_s``: silence after which another peer may take its place
    (None: never, until :meth:`clear`)."""

    def __init__(self, release_s: float | None = None) -> None:
        self.release_s = release_s
        self.address: Address | None = None
        self.released = True
        self._heard = 0.0

    def foreign(self, addr: Address, now: float) -> bool:
        """True if ``addr`` is not the pinned peer, while the pin holds."""
        if self.address is None or addr == self.address or self.released:
            return False
        if self.release_s is not None and now - self._heard >= self.release_s:
            self.released = True
            return False
        return True

    def is_new(self, addr: Address) -> bool:
        """True if ``addr`` is not the peer pinned last (its messages start afresh)."""
        return addr != self.address

    def hold(self, addr: Address, now: float) -> None:
        """A new valid message from ``addr``: it is the peer (again), heard now."""
        self.address, self.released, self._heard = addr, False, now

    def heard(self, now: float) -> None:
        """The peer sent a copy of a message (its pin, if it holds, is as fresh as that)."""
        if not self.released:
            self._heard = now

    def release(self) -> None:
        """The peer ended its run: the next run may come from anywhere."""
        self.released = True

    def clear(self) -> None:
        self.address, self.released = None, True


class SequenceWindow:
    """The peer's last sequence accepted and when (see the module docstring)."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.last: int | None = None
        self._at = 0.0

    def verdict(self, sequence: int, now: float) -> tuple[str | None, int]:
        """``(reason, step)``: reason None for a new message (``step`` ahead of the last, 0 for
        the first), else ``duplicate``, ``stale`` or ``out_of_window``."""
        if self.last is None:
            return None, 0
        step = sequence_step(self.last, sequence)
        if step == 0:
            return "duplicate", 0
        if step < 0:
            return "stale", step
        allowed = WINDOW_BASE + WINDOW_PER_PERIOD * max(now - self._at, 0.0) / self.period_s
        return ("out_of_window" if step > allowed else None), step

    def accept(self, sequence: int, now: float) -> None:
        self.last, self._at = sequence, now

    def clear(self) -> None:
        self.last = None


class ReadingsClock:
    """The time ``t`` of the last readings accepted (see the module docstring)."""

    def __init__(self) -> None:
        self.last: float | None = None
        self._at = 0.0

    def jumps(self, t: float, step: int, now: float, period_s: float) -> bool:
        """True if readings of time ``t``, ``step`` sequences after the last, jump in time."""
        if self.last is None:
            return False
        allowed = step * period_s + max(now - self._at, 0.0) + TIME_SLACK_S
        return not 0.0 <= t - self.last <= allowed

    def accept(self, t: float, now: float) -> None:
        self.last, self._at = t, now

    def clear(self) -> None:
        self.last = None


__all__ = ["TIME_SLACK_S", "WINDOW_BASE", "WINDOW_PER_PERIOD", "Pin", "ReadingsClock", "SequenceWindow"]
