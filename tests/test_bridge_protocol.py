"""The bridge's wire format: round trips, every kind of malformed datagram, the document's tables."""

from __future__ import annotations

import math
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from aquawalk.bridge.doc import generated_part, render_tables
from aquawalk.bridge.protocol import (
    COMMAND_MESSAGE,
    HEADER,
    LAYOUT_DIGESTS,
    MAGIC,
    PROTOCOL_VERSION,
    READINGS_MESSAGE,
    Codec,
    CommandStatus,
    Kind,
    Rejected,
    layout_digest,
)
from aquawalk.errors import ParameterError
from aquawalk.interface import COMMAND_LAYOUT, READINGS_LAYOUT, THRUST_LIMIT_N, THRUST_SLOTS, Readings
from aquawalk.params import Params
from aquawalk.params.thrust import MAX_THRUSTERS

DOC = Path(__file__).resolve().parents[1] / "docs" / "protocol.md"


def _readings(t: float = 1.25) -> Readings:
    """Readings with plausible values in the prototype's fields (the others at their zeros)."""
    rng = np.random.default_rng(3)
    values = {f.name: f.empty() for f in READINGS_LAYOUT}
    values.update(
        t=t,
        imu_accel=rng.normal(size=3) + np.array([0.0, 0.0, 9.81]),
        imu_velocity=rng.normal(scale=0.01, size=2),
        joint_position=np.array([0.1, -0.12, 0.43, 0.45]),
        joint_velocity=rng.normal(scale=0.1, size=4),
        contacts=np.array([[True, False], [False, True]]),
        fluid_velocity=rng.normal(scale=0.05, size=3),
    )
    return Readings(**values)


def _with_crc(body: bytes) -> bytes:
    return body[:-4] + struct.pack("<I", zlib.crc32(body[:-4]))


def test_readings_round_trip_is_exact() -> None:
    codec = Codec()
    r = _readings()
    data = codec.encode_readings(r, 7, status=1, timestamp_ns=123)
    n_floats = sum(f.size for f in READINGS_LAYOUT if f.dtype == "f8")
    n_bytes = sum(f.size for f in READINGS_LAYOUT if f.dtype == "u1")
    assert n_floats >= 17 and n_bytes >= 4  # the prototype's sensors at least
    assert len(data) == READINGS_MESSAGE.size == 32 + 8 * n_floats + n_bytes + 4
    msg = codec.decode(data)
    assert (msg.kind, msg.sequence, msg.status, msg.timestamp_ns) == (Kind.READINGS, 7, 1, 123)
    back = codec.fill_readings(msg, Readings.empty())
    for f in READINGS_LAYOUT:
        a, b = np.asarray(getattr(r, f.name)), np.asarray(getattr(back, f.name))
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), f.name  # bit for bit


def test_command_round_trip_and_sizes() -> None:
    codec = Codec()
    u = np.array([0.5, -1.0, 1.0, 1e-300])
    msg = codec.decode(codec.encode_command(u, 3, ack=9, status=2))
    assert (msg.kind, msg.sequence, msg.ack, msg.status) == (Kind.COMMAND, 3, 9, 2)
    assert codec.command_values(msg).tobytes() == u.tobytes()
    assert codec.thrust_values(msg) is None  # no THRUST bit: no thrusters commanded
    # the valves, the ankles' 2 and THRUST_SLOTS thrust commands
    assert COMMAND_MESSAGE.size == 32 + 8 * (4 + 2 + THRUST_SLOTS) + 4 == 212


def test_ankle_and_thrust_commands_round_trip_with_their_status_bits() -> None:
    codec = Codec()
    u = np.array([0.5, -1.0, 1.0, 1e-300, -0.25, 0.75])
    thrust = np.array([12.5, -29.0, 1e-9])
    msg = codec.decode(codec.encode_command(u, 4, ack=4, thrust=thrust, status=CommandStatus.REPEAT))
    assert msg.status == CommandStatus.REPEAT | CommandStatus.ANKLES | CommandStatus.THRUST
    assert codec.command_values(msg).tobytes() == u.tobytes()
    t = codec.thrust_values(msg)
    assert t is not None and t.shape == (THRUST_SLOTS,)
    assert t[:3].tobytes() == thrust.tobytes() and not t[3:].any()
    # four valves only: no ANKLES bit, and the ankle slots carry zeros
    msg4 = codec.decode(codec.encode_command(u[:4], 5, ack=5))
    assert msg4.status == 0 and codec.command_values(msg4).shape == (4,)
    for bad in (u[:5], np.zeros(7)):
        with pytest.raises(ValueError):
            codec.encode_command(bad, 6, ack=6)
    with pytest.raises(ValueError):
        codec.encode_command(u, 6, ack=6, thrust=np.zeros(THRUST_SLOTS + 1))


def test_thrust_slots_and_range_hold_every_thruster_the_parameters_allow() -> None:
    assert THRUST_SLOTS == MAX_THRUSTERS
    field = COMMAND_LAYOUT["thrust_command"]
    assert set(field.low) == {-THRUST_LIMIT_N} and set(field.high) == {THRUST_LIMIT_N}
    # the thrusters' limits (which clamp the controller's commands) stop at THRUST_LIMIT_N
    for key in ("max_forward_n", "max_reverse_n"):
        Params().with_overrides(robot={"thrusters": {key: (THRUST_LIMIT_N, THRUST_LIMIT_N)}})
        with pytest.raises(ParameterError):
            Params().with_overrides(robot={"thrusters": {key: (1.001 * THRUST_LIMIT_N,) * 2}})


def test_every_float_sits_on_an_8_byte_boundary() -> None:
    for m in (READINGS_MESSAGE, COMMAND_MESSAGE):
        assert all(off % 8 == 0 for f, _k, off, _w in m.offsets() if f.dtype == "f8")


def _bad(kind: str) -> tuple[bytes, str]:
    codec = Codec()
    good = codec.encode_readings(_readings(), 1)
    values = _readings().as_dict()
    if kind == "short":
        return good[:-1], "short"
    if kind == "header_only":
        return good[:20], "short"
    if kind == "long":
        return good + b"\0", "long"
    if kind == "bad_magic":
        return _with_crc(b"AQWX" + good[4:]), "bad_magic"
    if kind == "bad_version":
        head = HEADER.pack(MAGIC, PROTOCOL_VERSION + 1, 1, 1, 0, 0, 0, 0)
        return _with_crc(head + good[HEADER.size :]), "bad_version"
    if kind == "bad_kind":
        head = HEADER.pack(MAGIC, PROTOCOL_VERSION, 9, 1, 0, 0, 0, 0)
        return _with_crc(head + good[HEADER.size :]), "bad_kind"
    if kind == "bad_checksum":
        b = bytearray(good)
        b[100] ^= 0x10
        return bytes(b), "bad_checksum"
    if kind in ("nan", "inf", "-inf"):
        values["imu_accel"] = np.array(
            [0.0, {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}[kind], 9.8]
        )
        return codec.encode(Kind.READINGS, 1, values), kind.lstrip("-")
    if kind == "out_of_range":
        values["joint_position"] = np.array([0.0, 4.0, 0.4, 0.4])  # Q2 beyond pi
        return codec.encode(Kind.READINGS, 1, values), "out_of_range"
    if kind == "bad_flag":
        raw = bytearray(good)
        raw[READINGS_MESSAGE.size - 5] = 2  # the last contact byte
        return _with_crc(bytes(raw)), "out_of_range"
    raise AssertionError(kind)


KINDS = (
    "short",
    "header_only",
    "long",
    "bad_magic",
    "bad_version",
    "bad_kind",
    "bad_checksum",
    "nan",
    "inf",
    "-inf",
    "out_of_range",
    "bad_flag",
)


@pytest.mark.parametrize("kind", KINDS)
def test_malformed_datagrams_are_rejected_with_their_reason(kind: str) -> None:
    data, reason = _bad(kind)
    with pytest.raises(Rejected) as info:
        Codec().decode(data)
    assert info.value.reason == reason


def test_out_of_range_names_the_element() -> None:
    data, _ = _bad("out_of_range")
    with pytest.raises(Rejected, match="Q2"):
        Codec().decode(data)


def test_the_protocol_version_follows_the_layouts() -> None:
    got = layout_digest()
    assert LAYOUT_DIGESTS.get(PROTOCOL_VERSION) == got, (
        f"the layout tables changed: set PROTOCOL_VERSION = {max(LAYOUT_DIGESTS) + 1}, add "
        f"{{{max(LAYOUT_DIGESTS) + 1}: {got!r}}} to LAYOUT_DIGESTS (aquawalk/bridge/protocol.py), "
        "then run python -m aquawalk.bridge.doc docs/protocol.md"
    )
    assert len(set(LAYOUT_DIGESTS.values())) == len(LAYOUT_DIGESTS)  # a new version, a new layout


def test_crc_is_zlibs_iso_hdlc() -> None:
    assert zlib.crc32(b"123456789") == 0xCBF43926  # the check value the document gives


def test_the_tag_is_hmac_sha256_with_the_documents_check_value() -> None:
    from aquawalk.bridge import auth

    check = "181026c91c79ab53a522713bb5b2e5751d769fe3ad6f346ab418b304aa7b0708"
    assert auth.tag(b"0123456789abcdef", b"123456789").hex() == check
    assert f"`{check}`" in DOC.read_text(encoding="utf-8")
    codec = Codec(key=b"0123456789abcdef")
    data = codec.encode_readings(_readings(), 5)
    assert data[-32:] == auth.tag(b"0123456789abcdef", data[:-32])  # over every byte before it


def test_the_document_matches_the_code() -> None:
    text = DOC.read_text(encoding="utf-8")
    part = generated_part(text)
    assert part, "docs/protocol.md has lost its generated tables"
    assert part == render_tables(), "regenerate: python -m aquawalk.bridge.doc docs/protocol.md"


def test_the_document_lists_every_element_of_the_layouts() -> None:
    text = render_tables()
    for m in (READINGS_MESSAGE, COMMAND_MESSAGE):
        for f, k, offset, _w in m.offsets():
            assert f"| {offset} | " in text and f"`{f.elements[k]}`" in text
        assert f"**{m.size} bytes**" in text
