"""A bridge only its own peer can drive: foreign senders, forged sequence numbers, commands for
another robot and readings whose time jumps are rejected and counted, and the run goes on.
Over loopback; every loop of datagrams is bounded."""

from __future__ import annotations

import contextlib
import struct
import threading
import time
import zlib
from collections.abc import Callable, Iterator

import numpy as np
import pytest

from aquawalk.bridge import Codec, CommandStatus, Kind, Message, ReadingsStatus, RobotLink
from aquawalk.bridge.link import ControllerLink
from aquawalk.bridge.peer import WINDOW_BASE, WINDOW_PER_PERIOD, SequenceWindow
from aquawalk.bridge.protocol import HEADER, sequence_step
from aquawalk.bridge.transport import UdpEndpoint
from aquawalk.control.controller import ControllerConfig
from aquawalk.errors import ParameterError
from aquawalk.experiments.runner import TRUTH_COLUMNS
from aquawalk.experiments.walk import run_walk, walking_gait
from aquawalk.hil.control_node import ControllerNode
from aquawalk.hil.sim_robot import run_sim_robot
from aquawalk.interface import Readings
from aquawalk.params import Params
from aquawalk.sim import Simulator

LOCAL = ("127.0.0.1", 0)
SPOOFED = np.array([1.0, 1.0, -1.0, -1.0])  # full scale, as the attack in the issue
#: datagrams of a spoofer sent before it waits for them to be counted (well under what a
#: receive buffer holds)
BURST = 20


def foreign(link: RobotLink | ControllerLink) -> int:
    return link.rejected.counts["foreign"]


@contextlib.contextmanager
def controller(
    params: Params, duration_s: float, codec: Codec | None = None
) -> Iterator[tuple[ControllerNode, tuple[str, int]]]:
    """A controller node serving in a thread; stopped and joined on exit."""
    link = ControllerLink(LOCAL, codec)
    node = ControllerNode(params, walking_gait(params, duration_s), ControllerConfig(), link)
    stop = threading.Event()
    th = threading.Thread(target=node.serve, args=(stop.is_set,), daemon=True)
    th.start()
    try:
        yield node, link.endpoint.address
    finally:
        stop.set()
        th.join(timeout=10)
        link.close()
    assert not th.is_alive()


def _until(done: Callable[[], bool], limit_s: float = 10.0) -> bool:
    """Wait (at most ``limit_s``) until ``done()``."""
    end = time.monotonic() + limit_s
    while not done() and time.monotonic() < end:
        time.sleep(0.0002)
    return done()


def _truth(log: object) -> bytes:
    data = log.data  # type: ignore[attr-defined]
    return bytes(np.ascontiguousarray(data[:, : len(TRUTH_COLUMNS)]).tobytes())


def _standing(t: float = 0.0) -> Readings:
    r = Readings.empty()
    r.joint_position[:] = (0.0, 0.0, 0.4, 0.4)
    r.imu_accel[2] = 9.81
    r.set(t=t)
    return r


def test_sequence_numbers_wrap_around() -> None:
    assert sequence_step(0xFFFFFFFF, 0) == 1 and sequence_step(0, 0xFFFFFFFF) == -1
    assert sequence_step(5, 5) == 0 and sequence_step(5, 0x80000005) == -(2**31)
    assert sequence_step(0x7FFFFFF0, 0x80000010) == 0x20


def test_the_window_grows_with_the_time_elapsed() -> None:
    w = SequenceWindow(period_s=0.004)
    w.accept(10, now=0.0)
    assert w.verdict(10 + WINDOW_BASE, now=0.0) == (None, WINDOW_BASE)
    far = 10 + WINDOW_BASE + 1000
    assert w.verdict(far, now=0.0)[0] == "out_of_window"
    one_second = 1000 / (WINDOW_PER_PERIOD / 0.004)  # the time in which the peer sends 1000 more
    assert w.verdict(far, now=one_second) == (None, WINDOW_BASE + 1000)  # a long outage, genuine
    assert w.verdict(0xFFFFFFFF, now=1e6)[0] == "stale"  # behind, however long the silence
    assert w.verdict(10 + 0x7FFFFFF0, now=1e3)[0] == "out_of_window"  # far ahead, even after 1000 s


def test_a_spoofing_sender_moves_nothing_both_ways(params: Params) -> None:
    """500 full-scale commands from an unrelated socket to the robot and 500 readings to the
    controller, during a lockstep walk: all foreign, and the walk is the in-process one."""
    duration = 3.0
    expected = run_walk(params, duration_s=duration).run
    codec = Codec()
    sent = {"commands": 0, "readings": 0}
    with controller(params, duration) as (node, addr):
        link = RobotLink(addr)

        def spoof() -> None:
            if not _until(lambda: link.received >= 1):  # the run has started: both ends pinned
                return
            robot = link.endpoint.address
            with UdpEndpoint(bind=LOCAL) as attacker:
                for first in range(0, 500, BURST):  # a burst, then until both ends counted it
                    for k in range(first, first + BURST):
                        seq = 0x80000000 + k
                        attacker.send(codec.encode_command(SPOOFED, seq, ack=k), robot)
                        start = ReadingsStatus.START
                        attacker.send(codec.encode_readings(_standing(10.0), seq, status=start), addr)
                    sent["commands"] = sent["readings"] = first + BURST
                    counted = first + BURST
                    if not _until(lambda n=counted: min(foreign(link), foreign(node.link)) >= n):
                        return

        th = threading.Thread(target=spoof, daemon=True)
        th.start()
        try:
            run, remote = run_sim_robot(params, link, duration, mode="lockstep")
        finally:
            th.join(timeout=30)
            link.close()
    assert sent == {"commands": 500, "readings": 500}  # the walk outlasted the spoofing
    robot_rejected, controller_rejected = remote.stats()["rejected"], node.report.rejected
    assert robot_rejected["foreign"] == 500 and controller_rejected["foreign"] == 500
    assert robot_rejected["stale"] == 0 and remote.link.sequence_gaps == 0  # no genuine one lost
    assert node.report.runs == 1 and node.report.sequence_gaps == 0
    assert not run.fell and _truth(run.log) == _truth(expected.log)  # bit for bit: nothing moved
    applied = remote.applied[: remote.ticks, :4]
    assert not (applied == SPOOFED).all(axis=1).any()


def _forged(codec: Codec, data: bytes, sequence: int) -> bytes:
    """``data`` (no key) with another sequence number and its CRC made good again."""
    head = list(HEADER.unpack_from(data))
    head[3] = sequence
    body = HEADER.pack(*head) + data[HEADER.size : -4]
    return body + struct.pack("<I", zlib.crc32(body))


def _answer(ep: UdpEndpoint, codec: Codec, ack: int, wait_s: float = 2.0) -> list[Message]:
    end = time.monotonic() + wait_s
    out: list[Message] = []
    while time.monotonic() < end and not any(m.ack == ack for m in out):
        out += [codec.decode(d) for d, _ in ep.receive(end)]
    return [m for m in out if m.ack == ack]


def test_a_forged_sequence_from_the_robots_own_address_locks_nobody_out(params: Params) -> None:
    codec = Codec()
    with controller(params, 1.0) as (node, addr), UdpEndpoint(peer=addr) as robot:
        for k in range(2):
            status = ReadingsStatus.START if k == 0 else 0
            robot.send(codec.encode_readings(_standing(0.004 * k), k, status=status, timestamp_ns=3))
            assert len(_answer(robot, codec, k)) == 1
        genuine = codec.encode_readings(_standing(0.008), 2)
        robot.send(_forged(codec, genuine, 0xFFFFFFFF))  # one behind 0, with wrap-around
        for k in range(10):
            robot.send(_forged(codec, genuine, 0x80000000 + k))  # half the number space ahead
        for k in (2, 3):
            robot.send(codec.encode_readings(_standing(0.004 * k), k))
            (m,) = _answer(robot, codec, k)
            assert m.status == 0  # a command computed for these readings, not the safe state
        assert _until(lambda: node.report.ticks == 4)
    rejected = node.report.rejected
    # after sequence 1, 0x80000000 is 2**31 - 1 ahead (out of the window), 0x80000000 + k for
    # k >= 1 is 2**31 - k + 1 behind (stale, with wrap-around), as 0xFFFFFFFF is
    assert rejected["stale"] == 1 + 9 and rejected["out_of_window"] == 1
    assert node.report.sequence_gaps == 0 and node.report.watchdog_trips == 0


def test_a_forged_command_sequence_locks_the_robot_out_of_nothing() -> None:
    codec = Codec()
    u = np.array([0.1, -0.1, 0.2, 0.2])
    with UdpEndpoint(bind=LOCAL) as fake_controller:
        link = RobotLink(fake_controller.address)
        try:
            link.send_readings(_standing(), ReadingsStatus.START)
            ((_data, robot),) = fake_controller.receive(time.monotonic() + 2.0)
            got: list[tuple[Message, object, bool]] = []
            for seq in (0, 1, 0xFFFFFFFF, 0x80000000, 2):  # behind 0; 2**31 - 1 ahead of 1
                fake_controller.send(codec.encode_command(u * (seq % 7 + 1) / 8, seq, 0), robot)
                seen = link.received + link.rejected.total
                end = time.monotonic() + 2.0
                while link.received + link.rejected.total == seen and time.monotonic() < end:
                    got += link.receive(end)
            assert [m.sequence for m, _a, new in got if new] == [0, 1, 2]
        finally:
            link.close()
    assert link.rejected.counts["stale"] == 1 and link.rejected.counts["out_of_window"] == 1
    assert link.sequence_gaps == 0


def test_readings_whose_time_jumps_are_rejected_and_the_run_goes_on(params: Params) -> None:
    codec = Codec()
    times = [0.0, 0.004, 10.0, 0.008, 1e6, 0.012, 0.002, 0.016]  # forward 10 s, to 1e6 s, back
    jumps = {2, 4, 6}
    with controller(params, 1.0) as (node, addr), UdpEndpoint(peer=addr) as robot:
        for k, t in enumerate(times):
            status = ReadingsStatus.START if k == 0 else 0
            robot.send(codec.encode_readings(_standing(t), k, status=status, timestamp_ns=9))
            if k in jumps:
                assert _until(
                    lambda k=k: node.link.rejected.counts["time_jump"] == len(jumps & set(range(k + 1)))
                )
            else:
                (m,) = _answer(robot, codec, k)
                assert not m.status & CommandStatus.FAULT, (k, t)
        assert _until(lambda: node.report.ticks == len(times) - len(jumps))
    assert node.report.rejected["time_jump"] == 3 and node.report.faults == 0
    log = node.run_log()
    assert log is not None and log["t"].tolist() == [0.0, 0.004, 0.008, 0.012, 0.016]


def test_a_command_for_another_robot_mid_run_is_rejected_and_the_run_goes_on(params: Params) -> None:
    hold = Simulator(params).holding_command()
    codec = Codec()
    stop = threading.Event()
    with UdpEndpoint(bind=LOCAL) as fake_controller:

        def serve() -> None:
            seq = 0
            while not stop.is_set():
                for data, addr in fake_controller.receive(time.monotonic() + 0.02):
                    m = codec.decode(data)
                    if m.status & ReadingsStatus.END:
                        continue
                    if m.sequence == 5 and not m.status & ReadingsStatus.RESEND:  # ankles: not a boom's
                        fake_controller.send(codec.encode_command([*hold, 0.3, 0.3], seq, m.sequence), addr)
                        seq += 1
                    fake_controller.send(codec.encode_command(hold, seq, m.sequence), addr)
                    seq += 1

        th = threading.Thread(target=serve, daemon=True)
        th.start()
        link = RobotLink(fake_controller.address)
        try:
            run, remote = run_sim_robot(params, link, 0.1, mode="lockstep")
        finally:
            link.close()
            stop.set()
            th.join(timeout=5)
    assert remote.stats()["rejected"]["mismatch"] == 1
    assert run.duration_s == pytest.approx(0.1) and remote.ticks == 26
    assert np.all(remote.applied[: remote.ticks, :4] == hold)  # never the ankles' command


@pytest.mark.parametrize(
    ("controller_side", "robot_side", "field"),
    [
        ({"robot": {"mount": "boom"}}, {"robot": {"mount": "free"}}, "robot.mount"),
        ({"robot": {"mount": "free"}}, {"robot": {"mount": "boom"}}, "robot.mount"),
        ({"thrust": {"enabled": True}}, {}, "thrust.enabled"),
    ],
    ids=["boom-controller-free-robot", "free-controller-boom-robot", "thrust-controller-robot-without"],
)
def test_a_controller_of_another_robot_is_named_when_no_command_fits(
    params: Params, controller_side: dict[str, object], robot_side: dict[str, object], field: str
) -> None:
    robot = params.with_overrides(**robot_side, bridge={"connect_timeout_s": 0.5})  # type: ignore[arg-type]
    with controller(params.with_overrides(**controller_side), 0.5) as (_node, addr):  # type: ignore[arg-type]
        link = RobotLink(addr)
        try:
            with pytest.raises(ParameterError) as info:
                run_sim_robot(robot, link, 0.5, mode="lockstep")
        finally:
            link.close()
    assert info.value.name == field and "rejected as mismatch" in str(info.value)
    assert link.rejected.counts["mismatch"] > 0


def test_authenticated_datagrams() -> None:
    key, other = b"k" * 32, b"j" * 32
    keyed, plain = Codec(key=key), Codec()
    r = _standing(0.5)
    data = keyed.encode_readings(r, 3, timestamp_ns=1)
    assert len(data) == plain.size(Kind.READINGS) - 4 + 32 == 300
    assert keyed.decode(data).sequence == 3
    for bad, reason in (
        (plain.encode_readings(r, 3), "unauthenticated"),  # a CRC where a tag is expected
        (Codec(key=other).encode_readings(r, 3), "bad_tag"),  # another key
        (data[:100] + bytes([data[100] ^ 1]) + data[101:], "bad_tag"),  # one bit changed
    ):
        with pytest.raises(Exception) as info:
            keyed.decode(bad)
        assert getattr(info.value, "reason", None) == reason
    with pytest.raises(Exception) as info:
        plain.decode(data)  # an end without the key
    assert getattr(info.value, "reason", None) == "long"
    command = keyed.encode_command([0.1, 0.2, 0.3, 0.4], 1, 3)
    assert len(command) == 240 and keyed.command_values(keyed.decode(command)).tolist() == [
        0.1,
        0.2,
        0.3,
        0.4,
    ]


def test_an_authenticated_lockstep_walk_equals_the_in_process_one_and_refuses_the_keyless(
    params: Params,
) -> None:
    duration = 0.5
    expected = run_walk(params, duration_s=duration).run
    key = bytes(range(32))
    with controller(params, duration, Codec(key=key)) as (node, addr):
        link = RobotLink(addr, Codec(key=key))
        keyless = UdpEndpoint(peer=addr)
        try:  # a keyless sender, even one that knows the protocol, drives nothing
            keyless.send(Codec().encode_readings(_standing(), 0, status=ReadingsStatus.START, timestamp_ns=2))
            assert _until(lambda: node.link.rejected.counts["unauthenticated"] == 1)
            run, remote = run_sim_robot(params, link, duration, mode="lockstep")
        finally:
            keyless.close()
            link.close()
    assert _truth(run.log) == _truth(expected.log)
    assert node.report.runs == 1 and remote.stats()["commands_missing"] == 0


@pytest.mark.parametrize("how", ["end", "silence"])
def test_another_robot_may_start_a_run_once_the_pinned_one_ends_or_goes_silent(
    params: Params, how: str
) -> None:
    codec = Codec()
    start = ReadingsStatus.START
    with controller(params, 1.0) as (node, addr), UdpEndpoint(peer=addr) as a, UdpEndpoint(peer=addr) as b:
        for k in range(2):
            a.send(
                codec.encode_readings(_standing(0.004 * k), k, status=start if k == 0 else 0, timestamp_ns=1)
            )
            assert len(_answer(a, codec, k)) == 1
        b.send(codec.encode_readings(_standing(), 0, status=start, timestamp_ns=2))
        assert _answer(b, codec, 0, wait_s=0.05) == []  # robot a holds the controller
        assert node.link.rejected.counts["foreign"] == 1
        if how == "end":
            a.send(codec.encode_readings(Readings.empty(), 2, status=ReadingsStatus.END, timestamp_ns=1))
            assert _until(lambda: node.link.pin.released)
        else:  # a says nothing for the controller's watchdog time: it may be replaced
            assert _until(lambda: node.report.watchdog_trips == 1)
        b.send(codec.encode_readings(_standing(), 0, status=start | ReadingsStatus.RESEND, timestamp_ns=2))
        (m,) = [m for m in _answer(b, codec, 0) if not m.status & CommandStatus.CONTROLLER_SAFE]
        assert m.status == 0
        a.send(codec.encode_readings(_standing(0.008), 2, timestamp_ns=1))  # a, now the stranger
        assert _until(lambda: node.link.rejected.counts["foreign"] == 2)
    assert node.report.runs == 2
