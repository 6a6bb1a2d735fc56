"""UDP endpoints, and the fault injection of a link (drops, delay, jitter, duplicates, reordering,
corruption) with a seeded random generator.

An endpoint sends datagrams and waits for received ones until a deadline on the monotonic
clock (``time.monotonic()``, s). :class:`FaultyEndpoint` applies its :class:`Faults` to every
datagram it sends and to every datagram it receives (both directions of the link), so that
one side alone can make a link misbehave.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import select
import socket
import time
from typing import Any

import numpy as np

from ..errors import ParameterError
from .protocol import MAX_DATAGRAM

Address = tuple[str, int]


def parse_address(text: str, flag: str) -> Address:
    """``HOST:PORT`` -> ``(host, port)``; a :class:`ParameterError` naming ``flag`` if malformed."""
    host, sep, port_text = text.rpartition(":")
    try:
        port = int(port_text)
    except ValueError:
        port = -1
    if not sep or not host or not 0 <= port <= 65535:
        raise ParameterError(flag, text, "must be HOST:PORT with a port in [0, 65535]")
    return host.strip("[]"), port


def resolve(address: Address, flag: str, text: str) -> Address:
    """The numeric address of ``address`` (its host name looked up, for UDP), as a receiver sees
    its peer's; a :class:`ParameterError` naming ``flag`` (given as ``text``) if it has none."""
    host, port = address
    try:
        info = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)
    except OSError as err:  # socket.gaierror: an unknown host
        raise ParameterError(flag, text, f"cannot find this host ({err.strerror or err})") from err
    numeric = info[0][4]
    return str(numeric[0]), int(numeric[1])


class UdpEndpoint:
    """A UDP socket: ``bind`` (the controller listens) or ``peer`` (the robot's controller: its
    numeric address, the host name looked up, as received datagrams name their sender)."""

    def __init__(self, *, bind: Address | None = None, peer: Address | None = None) -> None:
        host = (bind or peer or ("127.0.0.1", 0))[0]
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            if bind is not None:
                self.sock.bind(bind)
            self.peer: Address | None = None
            if peer is not None:
                info = socket.getaddrinfo(peer[0], peer[1], family=family, type=socket.SOCK_DGRAM)
                self.peer = (str(info[0][4][0]), int(info[0][4][1]))
            self.sock.setblocking(False)
        except OSError:
            self.sock.close()
            raise

    @property
    def address(self) -> Address:
        addr: Any = self.sock.getsockname()
        return str(addr[0]), int(addr[1])

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> UdpEndpoint:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def send(self, data: bytes, to: Address | None = None) -> None:
        """Send one datagram to ``to`` (default: the peer). A full buffer or an unreachable peer
        loses the datagram, as a network would."""
        dest = to or self.peer
        if dest is None:
            return
        try:
            self.sock.sendto(data, dest)
        except (BlockingIOError, ConnectionRefusedError, OSError):
            pass

    def _read_all(self) -> list[tuple[bytes, Address]]:
        out: list[tuple[bytes, Address]] = []
        while True:
            try:
                data, addr = self.sock.recvfrom(MAX_DATAGRAM + 1)
            except (BlockingIOError, InterruptedError):
                return out
            except ConnectionRefusedError:  # an ICMP error of an earlier send
                continue
            out.append((data, (str(addr[0]), int(addr[1]))))

    def receive(self, deadline: float) -> list[tuple[bytes, Address]]:
        """Datagrams received, waiting until one arrives or the monotonic ``deadline`` passes."""
        got = self._read_all()
        while not got:
            wait = deadline - time.monotonic()
            if wait <= 0:
                return got
            ready, _, _ = select.select([self.sock], [], [], wait)
            if ready:
                got = self._read_all()
        return got

    def poll(self) -> None:
        """Send what is due (nothing to do without faults)."""


@dataclasses.dataclass(frozen=True)
class Faults:
    """Fault injection of a link; probabilities in [0, 1], times in ms, applied per datagram.

    ``delay_ms``/``jitter_ms``: each datagram is delayed by ``delay + jitter * U(-1, 1)`` ms
    (not below 0). ``reorder``: the datagram is held back by ``reorder_hold_ms`` more, so that
    the next one overtakes it. ``corrupt``: one random bit of it is flipped. ``duplicate``: it
    is sent twice. ``drop``: it is lost (drawn first: a dropped datagram has no other fault).
    """

    drop: float = 0.0
    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    corrupt: float = 0.0
    reorder_hold_ms: float = 4.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder", "corrupt"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ParameterError(f"--{name}", v, "must be a probability in [0, 1]")
        for name in ("delay_ms", "jitter_ms", "reorder_hold_ms"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= 10_000.0):
                raise ParameterError(f"--{name.replace('_', '-')}", v, "must be in [0, 10000] ms")
        if self.jitter_ms > self.delay_ms:
            raise ParameterError("--jitter-ms", self.jitter_ms, f"must be <= --delay-ms ({self.delay_ms:g})")

    @property
    def active(self) -> bool:
        return any((self.drop, self.delay_ms, self.jitter_ms, self.duplicate, self.reorder, self.corrupt))


@dataclasses.dataclass
class FaultCounts:
    """What the fault injection did, per direction."""

    dropped: int = 0
    delayed: int = 0
    duplicated: int = 0
    reordered: int = 0
    corrupted: int = 0

    def to_dict(self) -> dict[str, int]:
        return dataclasses.asdict(self)


class FaultyEndpoint(UdpEndpoint):
    """A :class:`UdpEndpoint` whose datagrams, sent and received, go through :class:`Faults`."""

    def __init__(self, faults: Faults, *, bind: Address | None = None, peer: Address | None = None) -> None:
        super().__init__(bind=bind, peer=peer)
        self.faults = faults
        self.rng = np.random.default_rng(faults.seed)
        self.sent = FaultCounts()
        self.received = FaultCounts()
        self._n = 0
        # (release time, order, datagram, address or None for an outgoing one)
        self._out: list[tuple[float, int, bytes, Address | None]] = []
        self._in: list[tuple[float, int, bytes, Address]] = []

    def _apply(self, data: bytes, counts: FaultCounts) -> list[tuple[float, bytes]]:
        """The copies of ``data`` that get through, with their extra delay (s)."""
        f, rng = self.faults, self.rng
        if f.drop and rng.random() < f.drop:
            counts.dropped += 1
            return []
        copies = 2 if f.duplicate and rng.random() < f.duplicate else 1
        if copies == 2:
            counts.duplicated += 1
        out = []
        for _ in range(copies):
            d = data
            if f.corrupt and rng.random() < f.corrupt:
                k = int(rng.integers(8 * len(d)))
                b = bytearray(d)
                b[k // 8] ^= 1 << (k % 8)
                d = bytes(b)
                counts.corrupted += 1
            delay = f.delay_ms + (f.jitter_ms * (2.0 * rng.random() - 1.0) if f.jitter_ms else 0.0)
            if f.reorder and rng.random() < f.reorder:
                delay += f.reorder_hold_ms
                counts.reordered += 1
            if delay > 0:
                counts.delayed += 1
            out.append((max(delay, 0.0) * 1e-3, d))
        return out

    def send(self, data: bytes, to: Address | None = None) -> None:
        now = time.monotonic()
        for delay, d in self._apply(data, self.sent):
            if delay <= 0 and not self._out:
                super().send(d, to)
            else:
                self._n += 1
                heapq.heappush(self._out, (now + delay, self._n, d, to))
        self.poll()

    def drain(self, timeout_s: float = 1.0) -> None:
        """Wait (at most ``timeout_s``) until every delayed outgoing datagram is sent."""
        end = time.monotonic() + timeout_s
        while self._out and time.monotonic() < end:
            time.sleep(max(0.0, min(self._out[0][0], end) - time.monotonic()))
            self.poll()

    def close(self) -> None:
        self.drain()
        super().close()

    def poll(self) -> None:
        """Send the delayed datagrams that are due."""
        now = time.monotonic()
        while self._out and self._out[0][0] <= now:
            _, _, d, to = heapq.heappop(self._out)
            super().send(d, to)

    def _take_in(self) -> None:
        now = time.monotonic()
        for data, addr in self._read_all():
            for delay, d in self._apply(data, self.received):
                self._n += 1
                heapq.heappush(self._in, (now + delay, self._n, d, addr))

    def receive(self, deadline: float) -> list[tuple[bytes, Address]]:
        while True:
            self.poll()
            self._take_in()
            now = time.monotonic()
            got = []
            while self._in and self._in[0][0] <= now:
                _, _, d, addr = heapq.heappop(self._in)
                got.append((d, addr))
            if got or now >= deadline:
                return got
            wake = deadline
            if self._in:
                wake = min(wake, self._in[0][0])
            if self._out:
                wake = min(wake, self._out[0][0])
            wait = wake - now
            if wait > 0:
                select.select([self.sock], [], [], wait)


__all__ = ["Address", "FaultCounts", "Faults", "FaultyEndpoint", "UdpEndpoint", "parse_address", "resolve"]
