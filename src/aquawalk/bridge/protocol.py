"""The wire format of the bridge: UDP datagrams of fixed little-endian layouts (docs/protocol.md).

Every datagram is a 32-byte header, a payload and a CRC-32 trailer::

    offset size type     name
    0      4    u8[4]    magic         b"AQWK"
    4      2    u16      version       PROTOCOL_VERSION
    6      2    u16      kind          1 readings (robot -> controller), 2 command (controller -> robot)
    8      4    u32      sequence      the sender's message number, from 0 at the start of a run
    12     4    u32      ack           command: the sequence of the readings it answers; readings: 0
    16     4    u32      status        bit flags (ReadingsStatus, CommandStatus)
    20     4    u32      reserved      sent as 0, ignored
    24     8    u64      timestamp_ns  the sender's monotonic clock when it first sent the message, ns
    32     ...           payload       the message's float64 elements, then its byte elements
    end-4  4    u32      crc32         CRC-32 (zlib, ISO-HDLC) of every byte before it
                                       (with a key: 32 bytes, the HMAC-SHA256 tag, :mod:`.auth`)

The payload of each kind is generated from the seam's layout tables
(:data:`aquawalk.interface.LAYOUTS`): the fields in table order, each flattened in C order;
first every ``f8`` element, then every ``u1`` element, so that each float sits on an 8-byte
boundary. A :class:`Codec` checks, in this order: size at least a header and trailer (``short``),
magic (``bad_magic``), version (``bad_version``), kind (``bad_kind``), the kind's exact size
(``short``/``long``; with a key, a datagram of the size without a tag is ``unauthenticated``),
the CRC (``bad_checksum``) or the tag (``bad_tag``), then every value: NaN (``nan``), an
infinity (``inf``), outside its range (``out_of_range``). The ends of a link
(:mod:`~aquawalk.bridge.link`) check the sender (``foreign``, first), the parts a command holds
(``mismatch``), the sequence (``duplicate``, ``stale``, ``out_of_window``) and the readings'
time (``time_jump``). A rejected datagram is counted by reason and never reaches the controller
or the plant.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import struct
import zlib
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..interface import COMMAND_LAYOUT, READINGS_LAYOUT, THRUST_SLOTS, Layout, Readings
from . import auth

FloatArray = NDArray[np.float64]

MAGIC = b"AQWK"
#: the version of the layouts; bump it whenever a layout table changes (a test checks
#: :data:`LAYOUT_DIGESTS`): 1, the prototype's sensors; 2, with the upstream flow sensor;
#: 3, with the free mount's trunk pitch IMU, ankle encoders and heel/toe load cells; 4, the
#: command with the free mount's ankle commands and the thrust commands
PROTOCOL_VERSION = 4

HEADER = struct.Struct("<4sHHIIIIQ")
TRAILER = struct.Struct("<I")
HEADER_SIZE = HEADER.size
TRAILER_SIZE = TRAILER.size
#: the largest datagram a receiver needs to read (larger ones are ``long``)
MAX_DATAGRAM = 2048


def layout_digest() -> str:
    """A digest of every row of the readings' and the command's layout tables (names, shapes,
    types, units, ranges, element names): it changes whenever the wire format does."""
    rows = [
        (t.name, f.name, f.shape, f.dtype, f.units, f.low, f.high, f.elements)
        for t in (READINGS_LAYOUT, COMMAND_LAYOUT)
        for f in t
    ]
    return hashlib.sha256(repr(rows).encode()).hexdigest()[:16]


#: :func:`layout_digest` of each protocol version's layouts
LAYOUT_DIGESTS: dict[int, str] = {
    1: "f1d3adb6d38a7407",
    2: "4c6a8bb6f1cb160b",
    3: "7b675a69b609f946",
    4: "33fde4154c0fa06b",
}


class Kind(enum.IntEnum):
    READINGS = 1
    COMMAND = 2


class ReadingsStatus(enum.IntFlag):
    """Status bits of a readings message (robot -> controller)."""

    #: the first readings of a run: the controller starts its run from them
    START = 0x1
    #: the last message of a run: no command is expected
    END = 0x2
    #: the robot's own watchdog holds its valves in the safe state
    ROBOT_SAFE = 0x4
    #: a repeat of readings already sent (same sequence), for a command that did not come
    RESEND = 0x8


class CommandStatus(enum.IntFlag):
    """Status bits of a command message (controller -> robot)."""

    #: the controller's watchdog tripped: this command is the safe state
    CONTROLLER_SAFE = 0x1
    #: the controller could not compute a command (a leg target outside its workspace): this
    #: command is the safe state, and the run should stop
    FAULT = 0x2
    #: the answer to readings already answered (the same command again)
    REPEAT = 0x4
    #: ``ankle_command`` holds the ankles' commands (a controller of a free-mount robot)
    ANKLES = 0x8
    #: ``thrust_command`` holds thrust commands (a controller with ``[thrust] enabled``)
    THRUST = 0x10


#: every reason a datagram is rejected, in the order they are checked: the sender (an end of a
#: link), the datagram (:meth:`Codec.decode`), then what the end knows of its peer (the parts a
#: command holds, the sequence, the readings' time)
REJECT_REASONS: tuple[str, ...] = (
    "foreign",
    "short",
    "long",
    "bad_magic",
    "bad_version",
    "bad_kind",
    "unauthenticated",
    "bad_checksum",
    "bad_tag",
    "nan",
    "inf",
    "out_of_range",
    "mismatch",
    "duplicate",
    "stale",
    "out_of_window",
    "time_jump",
)


class Rejected(Exception):
    """A datagram that fails a check; ``reason`` is one of :data:`REJECT_REASONS`."""

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        super().__init__(f"{reason}: {detail}" if detail else reason)


class RejectCounts:
    """Rejected datagrams by reason (every reason present, 0 when none)."""

    def __init__(self) -> None:
        self.counts = dict.fromkeys(REJECT_REASONS, 0)

    def add(self, reason: str) -> None:
        self.counts[reason] += 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def to_dict(self) -> dict[str, int]:
        return dict(self.counts)


@dataclasses.dataclass(frozen=True)
class MessageLayout:
    """The wire layout of one message kind, generated from a layout table."""

    kind: Kind
    table: Layout

    @property
    def float_fields(self) -> tuple[Any, ...]:
        return tuple(f for f in self.table if f.dtype == "f8")

    @property
    def byte_fields(self) -> tuple[Any, ...]:
        return tuple(f for f in self.table if f.dtype == "u1")

    @property
    def n_floats(self) -> int:
        return sum(f.size for f in self.float_fields)

    @property
    def n_bytes(self) -> int:
        return sum(f.size for f in self.byte_fields)

    @property
    def size(self) -> int:
        """Bytes of a whole datagram."""
        return HEADER_SIZE + 8 * self.n_floats + self.n_bytes + TRAILER_SIZE

    def offsets(self) -> list[tuple[Any, int, int, int]]:
        """``(field, element k, byte offset, bytes)`` of every payload element, in wire order."""
        out = []
        pos = HEADER_SIZE
        for f in (*self.float_fields, *self.byte_fields):
            width = 8 if f.dtype == "f8" else 1
            for k in range(f.size):
                out.append((f, k, pos, width))
                pos += width
        return out

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """Low and high of every float element, in wire order."""
        lo = [v for f in self.float_fields for v in f.low]
        hi = [v for f in self.float_fields for v in f.high]
        return np.array(lo), np.array(hi)


READINGS_MESSAGE = MessageLayout(Kind.READINGS, READINGS_LAYOUT)
COMMAND_MESSAGE = MessageLayout(Kind.COMMAND, COMMAND_LAYOUT)
MESSAGES: dict[Kind, MessageLayout] = {Kind.READINGS: READINGS_MESSAGE, Kind.COMMAND: COMMAND_MESSAGE}


@dataclasses.dataclass
class Message:
    """A checked datagram: its header and its payload (floats and bytes in wire order)."""

    kind: Kind
    sequence: int
    ack: int
    status: int
    timestamp_ns: int
    floats: FloatArray
    flags: NDArray[np.uint8]


class Codec:
    """Encodes and checks the datagrams of every kind (the layouts are computed once).

    ``key``: the shared key (:func:`aquawalk.bridge.auth.read_key`); then every datagram ends in
    its HMAC-SHA256 tag in place of the CRC-32, and one without the key's tag is rejected.
    """

    def __init__(
        self, messages: Mapping[Kind, MessageLayout] = MESSAGES, *, key: bytes | None = None
    ) -> None:
        if key is not None and len(key) < auth.MIN_KEY_BYTES:
            raise ValueError(f"a key has at least {auth.MIN_KEY_BYTES} bytes")
        self.key = key
        #: bytes after the payload: the CRC-32, or the tag
        self.trailer_size = TRAILER_SIZE if key is None else auth.TAG_SIZE
        self.messages = dict(messages)
        self._bounds = {k: m.bounds() for k, m in self.messages.items()}
        #: per kind: (floats, bytes, size without a key, size with this codec's trailer)
        self._shape = {
            k: (m.n_floats, m.n_bytes, m.size, m.size - TRAILER_SIZE + self.trailer_size)
            for k, m in self.messages.items()
        }
        # slices of each field in the float and byte blocks
        self._slices: dict[Kind, list[tuple[Any, bool, slice]]] = {}
        for kind, m in self.messages.items():
            rows: list[tuple[Any, bool, slice]] = []
            pos = 0
            for f in m.float_fields:
                rows.append((f, True, slice(pos, pos + f.size)))
                pos += f.size
            pos = 0
            for f in m.byte_fields:
                rows.append((f, False, slice(pos, pos + f.size)))
                pos += f.size
            self._slices[kind] = rows

    # ------------------------------------------------------------------ encoding
    def encode(
        self,
        kind: Kind,
        sequence: int,
        values: Mapping[str, Any],
        *,
        ack: int = 0,
        status: int = 0,
        timestamp_ns: int = 0,
    ) -> bytes:
        """A datagram of ``kind`` carrying ``values`` (field name -> value). Values are not
        checked here: a receiver checks them (so that tests can send bad ones)."""
        m = self.messages[kind]
        floats = np.empty(m.n_floats)
        flags = np.zeros(m.n_bytes, dtype=np.uint8)
        for f, is_float, sl in self._slices[kind]:
            v = values[f.name]
            if is_float:
                floats[sl] = np.ravel(v)
            else:
                flags[sl] = np.ravel(np.asarray(v, dtype=np.uint8))
        head = HEADER.pack(MAGIC, PROTOCOL_VERSION, int(kind), sequence, ack, status, 0, timestamp_ns)
        body = head + floats.astype("<f8").tobytes() + flags.tobytes()
        if self.key is not None:
            return body + auth.tag(self.key, body)
        return body + TRAILER.pack(zlib.crc32(body))

    def size(self, kind: Kind) -> int:
        """Bytes of a datagram of ``kind`` (with this codec's trailer)."""
        return self._shape[kind][3]

    def encode_readings(self, r: Readings, sequence: int, *, status: int = 0, timestamp_ns: int = 0) -> bytes:
        return self.encode(Kind.READINGS, sequence, r.as_dict(), status=status, timestamp_ns=timestamp_ns)

    def encode_command(
        self,
        command: Iterable[float],
        sequence: int,
        ack: int,
        *,
        thrust: Iterable[float] | None = None,
        status: int = 0,
        timestamp_ns: int = 0,
    ) -> bytes:
        """A command message: ``command`` is the 4 valve commands, or 6 with the ankles' (then
        the status has ANKLES); ``thrust`` the thrust commands, N, one per thruster (then the
        status has THRUST; the other slots are 0)."""
        u = np.asarray(list(command), dtype=float)
        if u.shape not in ((4,), (6,)):
            raise ValueError(f"a command has 4 valve commands, or 6 with the ankles (got {u.shape})")
        ankles = np.zeros(2)
        if u.size == 6:
            ankles = u[4:6]
            status |= CommandStatus.ANKLES
        slots = np.zeros(THRUST_SLOTS)
        if thrust is not None:
            t = np.asarray(list(thrust), dtype=float)
            if not 1 <= t.size <= THRUST_SLOTS:
                raise ValueError(f"1 to {THRUST_SLOTS} thrust commands (got {t.size})")
            slots[: t.size] = t
            status |= CommandStatus.THRUST
        values = {"valve_command": u[:4], "ankle_command": ankles, "thrust_command": slots}
        return self.encode(
            Kind.COMMAND, sequence, values, ack=ack, status=int(status), timestamp_ns=timestamp_ns
        )

    # ------------------------------------------------------------------ decoding
    def decode(self, data: bytes) -> Message:
        """Check a datagram and return it; :class:`Rejected` (with the reason) if it fails."""
        n = len(data)
        if n < HEADER_SIZE + self.trailer_size:
            raise Rejected("short", f"{n} bytes, less than a header and a trailer")
        magic, version, kind_no, seq, ack, status, _reserved, stamp = HEADER.unpack_from(data)
        if magic != MAGIC:
            raise Rejected("bad_magic", repr(magic))
        if version != PROTOCOL_VERSION:
            raise Rejected("bad_version", f"{version}, expected {PROTOCOL_VERSION}")
        try:
            kind = Kind(kind_no)
            n_floats, n_bytes, plain_size, size = self._shape[kind]
        except (ValueError, KeyError):
            raise Rejected("bad_kind", str(kind_no)) from None
        if n != size:
            if self.key is not None and n == plain_size:
                raise Rejected(
                    "unauthenticated", f"{n} bytes: a {kind.name} without a tag (this end has a key)"
                )
            raise Rejected("short" if n < size else "long", f"{n} bytes, a {kind.name} has {size}")
        body, trailer = memoryview(data)[: n - self.trailer_size], memoryview(data)[n - self.trailer_size :]
        if self.key is not None:
            if not auth.verify(self.key, body, trailer):
                raise Rejected("bad_tag")
        elif TRAILER.unpack(trailer)[0] != zlib.crc32(body):
            raise Rejected("bad_checksum")
        floats = np.frombuffer(data, dtype="<f8", count=n_floats, offset=HEADER_SIZE).astype(np.float64)
        flags = np.frombuffer(data, dtype=np.uint8, count=n_bytes, offset=HEADER_SIZE + 8 * n_floats)
        finite = np.isfinite(floats)
        if not finite.all():
            raise Rejected("nan" if np.isnan(floats).any() else "inf", self._where(kind, ~finite))
        lo, hi = self._bounds[kind]
        bad = (floats < lo) | (floats > hi)
        if bad.any():
            raise Rejected("out_of_range", self._where(kind, bad))
        if flags.size and int(flags.max()) > 1:
            raise Rejected("out_of_range", "a flag byte is neither 0 nor 1")
        return Message(kind, seq, ack, status, stamp, floats, flags.copy())

    def _where(self, kind: Kind, bad: NDArray[np.bool_]) -> str:
        k = int(np.flatnonzero(bad)[0])
        for f, is_float, sl in self._slices[kind]:
            if is_float and sl.start <= k < sl.stop:
                return str(f.elements[k - sl.start])
        return "?"

    def fill_readings(self, msg: Message, into: Readings) -> Readings:
        """Write a readings message's values into ``into`` (its record, in place) and return it."""
        rec = into.record[0]
        for f, is_float, sl in self._slices[Kind.READINGS]:
            block = msg.floats if is_float else msg.flags
            if not f.shape:
                rec[f.name] = float(block[sl.start])
            else:
                rec[f.name] = np.asarray(block[sl]).reshape(f.shape)
        return into

    def readings_time(self, msg: Message) -> float:
        """The time ``t`` of a readings message, s."""
        for f, is_float, sl in self._slices[Kind.READINGS]:
            if f.name == "t" and is_float:
                return float(msg.floats[sl.start])
        raise KeyError("t")

    def _command_field(self, msg: Message, name: str) -> FloatArray:
        for f, _is_float, sl in self._slices[Kind.COMMAND]:
            if f.name == name:
                out: FloatArray = msg.floats[sl].copy()
                return out
        raise KeyError(name)

    def command_values(self, msg: Message) -> FloatArray:
        """The actuator commands of a command message: the valves ``Q1, Q2, L1, L2``, shape (4,),
        followed by the ankles' (shape (6,)) when its status has ANKLES."""
        valves = self._command_field(msg, "valve_command")
        if msg.status & CommandStatus.ANKLES:
            return np.concatenate([valves, self._command_field(msg, "ankle_command")])
        return valves

    def thrust_values(self, msg: Message) -> FloatArray | None:
        """The thrust commands of a command message (N, all :data:`THRUST_SLOTS` slots, in the
        order of ``[robot.thrusters]``), or None when its status has no THRUST."""
        if not msg.status & CommandStatus.THRUST:
            return None
        return self._command_field(msg, "thrust_command")


#: sequence numbers are u32 and wrap around
SEQUENCE_MODULUS = 1 << 32


def sequence_step(last: int, sequence: int) -> int:
    """How far ``sequence`` is ahead of ``last``, with wrap-around (serial-number arithmetic,
    RFC 1982): in [-2**31, 2**31), negative when it is behind."""
    d = (sequence - last) % SEQUENCE_MODULUS
    return d - SEQUENCE_MODULUS if d >= SEQUENCE_MODULUS // 2 else d


__all__ = [
    "COMMAND_MESSAGE",
    "HEADER",
    "HEADER_SIZE",
    "MAGIC",
    "MAX_DATAGRAM",
    "MESSAGES",
    "PROTOCOL_VERSION",
    "READINGS_MESSAGE",
    "REJECT_REASONS",
    "TRAILER_SIZE",
    "Codec",
    "CommandStatus",
    "Kind",
    "Message",
    "MessageLayout",
    "ReadingsStatus",
    "RejectCounts",
    "Rejected",
    "sequence_step",
]
