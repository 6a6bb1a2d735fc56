"""The bridge over loopback (127.0.0.1): lockstep equals in process, rejection counts, watchdogs,
fault injection. The controller node runs in a thread of the test process; every run is short."""

from __future__ import annotations

import contextlib
import math
import struct
import threading
import time
import zlib
from collections.abc import Iterator

import numpy as np
import pytest

from aquawalk.bridge import (
    Codec,
    CommandStatus,
    Faults,
    FaultyEndpoint,
    Kind,
    Message,
    ReadingsStatus,
    RobotLink,
)
from aquawalk.bridge.link import ControllerLink
from aquawalk.bridge.transport import UdpEndpoint
from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.runner import TRUTH_COLUMNS
from aquawalk.experiments.walk import run_walk, walking_gait
from aquawalk.hil.control_node import ControllerNode
from aquawalk.hil.sim_robot import run_sim_robot
from aquawalk.interface import SAFE_COMMAND, Readings
from aquawalk.params import Params
from aquawalk.sim import Simulator

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

LOCAL = ("127.0.0.1", 0)


@contextlib.contextmanager
def controller(
    params: Params, duration_s: float, max_ticks: int | None = None
) -> Iterator[tuple[ControllerNode, tuple[str, int]]]:
    """A controller node serving in a thread; stopped and joined on exit."""
    link = ControllerLink(LOCAL)
    node = ControllerNode(
        params, walking_gait(params, duration_s), ControllerConfig(), link, max_ticks=max_ticks
    )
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


def _truth(log: object) -> np.ndarray:
    data = log.data  # type: ignore[attr-defined]
    return np.asarray(data[:, : len(TRUTH_COLUMNS)])


FAULTY = Faults(drop=0.2, duplicate=0.1, reorder=0.1, corrupt=0.1, reorder_hold_ms=4.0, seed=5)


@pytest.mark.parametrize(
    ("mount", "thrust", "faults"),
    [("boom", False, None), ("boom", False, FAULTY), ("free", False, None), ("free", True, FAULTY)],
    ids=["boom-clean", "boom-faulty-link", "free-clean", "free-thrust-faulty-link"],
)
def test_lockstep_equals_the_in_process_walk(
    params: Params, mount: str, thrust: bool, faults: Faults | None
) -> None:
    duration = 0.6
    params = params.with_overrides(robot={"mount": mount}, thrust={"enabled": thrust})
    expected = run_walk(params, duration_s=duration).run
    fast = params.with_overrides(bridge={"retransmit_s": 0.005})  # resend quickly: a short test
    with controller(params, duration) as (node, addr):
        endpoint = FaultyEndpoint(faults, peer=addr) if faults else UdpEndpoint(peer=addr)
        link = RobotLink(addr, endpoint=endpoint)
        try:
            run, remote = run_sim_robot(fast, link, duration, mode="lockstep")
        finally:
            link.close()
    assert not run.fell and not expected.fell
    got, want = _truth(run.log), _truth(expected.log)
    assert got.shape == want.shape
    assert got.tobytes() == want.tobytes()  # bit for bit, NaN included
    # the controller's references are those of the in-process controller too
    n = len(TRUTH_COLUMNS)
    log = node.run_log()
    assert log is not None
    ref = log.data[: want.shape[0], n : n + expected.log.data.shape[1] - n]
    assert ref.tobytes() == expected.log.data[:, n:].tobytes()
    assert run.energy is not None and expected.energy is not None
    assert run.energy.tobytes() == expected.energy.tobytes()  # thrust and power too
    # the robot applied every command the controller sent: the valves (the ankles' on the free
    # mount) and, with thrust, the thrust commands
    cols = [c for c in remote.columns if c.startswith(("valve_", "thrust_"))]
    assert len(cols) == (6 if mount == "free" else 4) + (2 if thrust else 0)
    sent = log.data[: want.shape[0], [log.columns.index(c) for c in cols]]
    applied = remote.applied[: want.shape[0], [remote.columns.index(c) for c in cols]]
    assert sent.tobytes() == applied.tobytes()
    stats = remote.stats()
    assert stats["commands_missing"] == 0  # every period was answered (after resends)
    assert len(remote.round_trip_s) == remote.ticks  # one round trip timed per period
    assert 0 < stats["round_trip_us_p50"] <= stats["round_trip_us_p99"] <= stats["round_trip_us_max"]
    if not faults:  # nothing was malformed (resends, if the machine is slow, are duplicates)
        counts = {**node.report.rejected, **{k: 0 for k in ("duplicate", "stale")}}
        assert sum(counts.values()) == 0 and sum(stats["rejected"].values()) == 0
    if faults:
        assert stats["resends"] > 0  # drops were made good by resending
        assert endpoint.sent.dropped + endpoint.received.dropped > 0  # type: ignore[attr-defined]
        rejected = node.report.rejected
        assert rejected["bad_checksum"] + stats["rejected"]["bad_checksum"] > 0
        assert rejected["duplicate"] + stats["rejected"]["duplicate"] > 0


def _standing() -> Readings:
    """Readings of a plausible standing pose (the legs under the hips, at rest)."""
    r = Readings.empty()
    r.joint_position[:] = (0.0, 0.0, 0.4, 0.4)
    r.imu_accel[2] = 9.81
    return r


def _raw_robot(addr: tuple[str, int]) -> UdpEndpoint:
    return UdpEndpoint(peer=addr)


def _answers(ep: UdpEndpoint, codec: Codec, wait_s: float) -> list:  # type: ignore[type-arg]
    end = time.monotonic() + wait_s
    out = []
    while time.monotonic() < end:
        for data, _ in ep.receive(end):
            out.append(codec.decode(data))
    return out


def _answer(ep: UdpEndpoint, codec: Codec, ack: int, wait_s: float) -> list[Message]:
    """Commands received until the one answering readings ``ack`` (at most ``wait_s``)."""
    end = time.monotonic() + wait_s
    out: list[Message] = []
    while time.monotonic() < end and not any(m.ack == ack for m in out):
        out += [codec.decode(data) for data, _ in ep.receive(end)]
    return out


def test_every_malformed_kind_is_rejected_counted_and_never_answered(params: Params) -> None:
    from test_bridge_protocol import KINDS, _bad

    codec = Codec()
    with controller(params, 1.0) as (node, addr):
        ep = _raw_robot(addr)
        try:
            expected: dict[str, int] = {}
            for kind in KINDS:
                data, reason = _bad(kind)
                ep.send(data)
                expected[reason] = expected.get(reason, 0) + 1
            assert _answers(ep, codec, 0.3) == []  # nothing reached the controller
            # a command sent to the controller is the wrong kind for it
            ep.send(codec.encode_command(SAFE_COMMAND, 0, 0))
            expected["bad_kind"] += 1
            r = _standing()
            ep.send(codec.encode_readings(r, 0, status=ReadingsStatus.START, timestamp_ns=1))
            got = _answers(ep, codec, 0.5)
            answers = [m for m in got if not m.status & CommandStatus.CONTROLLER_SAFE]
            assert [(m.kind, m.ack) for m in answers] == [(Kind.COMMAND, 0)]
            # the rest: the controller's watchdog, the readings having stopped
            deadline = time.monotonic() + 5
            while node.link.rejected.total < sum(expected.values()) and time.monotonic() < deadline:
                time.sleep(0.01)
            counts = node.link.rejected.to_dict()
        finally:
            ep.close()
    for reason, n in expected.items():
        assert counts[reason] == n, reason
    assert sum(counts.values()) == sum(expected.values())
    assert node.report.ticks == 1


@pytest.mark.parametrize(("mount", "thrust"), [("boom", False), ("free", True)], ids=["boom", "free-thrust"])
def test_controller_watchdog_trips_then_resumes(params: Params, mount: str, thrust: bool) -> None:
    wd = 0.2  # well above a step's compute time on a loaded machine (the first steps are the slowest)
    p = params.with_overrides(bridge={"watchdog_s": wd}, robot={"mount": mount}, thrust={"enabled": thrust})
    parts = (CommandStatus.ANKLES if mount == "free" else 0) | (CommandStatus.THRUST if thrust else 0)
    codec = Codec()
    r = _standing()
    with controller(p, 1.0) as (node, addr):
        ep = _raw_robot(addr)
        try:
            for k in range(3):
                r.record[0]["t"] = k * 0.004
                status = ReadingsStatus.START if k == 0 else 0
                last_sent = time.monotonic()
                ep.send(codec.encode_readings(r, k, status=status, timestamp_ns=5))
                assert [m.ack for m in _answer(ep, codec, k, 1.0)] == [k]
            safe = []
            end = last_sent + 2.0
            while not safe and time.monotonic() < end:
                for data, _ in ep.receive(end):
                    m = codec.decode(data)
                    if m.status & CommandStatus.CONTROLLER_SAFE:
                        safe.append((time.monotonic(), m))
            assert safe, "no safe command within 2 s"
            t_safe, m = safe[0]
            assert wd <= t_safe - last_sent < wd + 0.5
            # the safe state of every actuator the controller commands: valves, ankles, thrusters
            assert m.status == CommandStatus.CONTROLLER_SAFE | parts
            ankles = [0.0, 0.0] if mount == "free" else []
            assert codec.command_values(m).tolist() == list(SAFE_COMMAND) + ankles
            thrust_safe = codec.thrust_values(m)
            assert (thrust_safe is not None and not thrust_safe.any()) if thrust else thrust_safe is None
            # readings again: control resumes with a normal command answering them
            r.record[0]["t"] = 3 * 0.004
            ep.send(codec.encode_readings(r, 3))
            end = time.monotonic() + 1.0
            got = []
            while not got and time.monotonic() < end:
                got = [codec.decode(d) for d, _ in ep.receive(end)]
                got = [m for m in got if m.ack == 3]
            assert got and got[0].status == parts
            # the node counts a tick just after sending its command: wait for the count
            end = time.monotonic() + 1.0
            while node.report.ticks < 4 and time.monotonic() < end:
                time.sleep(0.001)
            assert node.report.watchdog_trips == 1 and node.report.ticks == 4
        finally:
            ep.close()


def test_robot_watchdog_puts_the_valves_in_the_safe_state_when_the_controller_stops(params: Params) -> None:
    wd = 0.06
    p = params.with_overrides(bridge={"robot_watchdog_s": wd})
    with controller(p, 1.0, max_ticks=60) as (_node, addr):
        link = RobotLink(addr)
        try:
            _run, remote = run_sim_robot(p, link, 1.0, mode="realtime")
        finally:
            link.close()
    st = remote.stats()
    assert st["watchdog_trips"] == 1
    (delay,) = st["safe_state_delays_s"]
    assert wd <= delay < wd + 0.3
    applied = remote.applied[: remote.ticks]
    safe_rows = applied[applied[:, 4] == 1.0]
    assert len(safe_rows) > 0 and np.all(safe_rows[:, 0:4] == 0.0)
    assert np.all(applied[-5:, 4] == 1.0)  # it stays safe: the controller is gone


@pytest.mark.parametrize(
    ("mount", "drop", "delay_ms", "jitter_ms"),
    [("boom", 0.05, 2.0, 1.0), ("boom", 0.2, 0.0, 0.0), ("free", 0.2, 0.0, 0.0)],
    ids=["5pc-drops-2ms", "20pc-drops", "free-20pc-drops"],
)
def test_realtime_walk_through_a_lossy_link(
    params: Params, mount: str, drop: float, delay_ms: float, jitter_ms: float
) -> None:
    duration = 2.0
    params = params.with_overrides(robot={"mount": mount})
    faults = Faults(drop=drop, delay_ms=delay_ms, jitter_ms=jitter_ms, seed=11)
    with controller(params, duration) as (node, addr):
        endpoint = FaultyEndpoint(faults, peer=addr)
        link = RobotLink(addr, endpoint=endpoint)
        try:
            run, remote = run_sim_robot(params, link, duration, mode="realtime")
        finally:
            link.close()
    st = remote.stats()
    lost = endpoint.sent.dropped + endpoint.received.dropped
    assert lost > 0
    # the link lost datagrams, yet either the robot walked, or its watchdog stopped it safely
    assert (not run.fell) or st["watchdog_trips"] > 0, run.fall_message
    if drop <= 0.05:  # the target: no fall with 5 % drops and 2 +- 1 ms
        assert not run.fell, run.fall_message
    assert run.duration_s == pytest.approx(duration) or run.fell
    assert st["commands_missing"] + st["commands_late"] > 0  # the faults were felt
    assert node.report.ticks > 0.5 * remote.ticks
    assert math.isfinite(run.log.data[-1, 1])


def _bad_commands(codec: Codec) -> list[tuple[bytes, str]]:
    """A malformed command of every kind, the new parts (ankles, thrust) among the bad values."""
    u = np.array([0.1, -0.1, 0.2, 0.2, 0.05, -0.05])
    good = codec.encode_command(u, 1, 0, thrust=np.array([3.0, -2.0]))
    values = {"valve_command": u[:4], "ankle_command": u[4:], "thrust_command": np.zeros(16)}

    def with_value(field: str, k: int, x: float) -> bytes:
        v = {name: a.copy() for name, a in values.items()}
        v[field][k] = x
        return codec.encode(Kind.COMMAND, 1, v, status=int(CommandStatus.ANKLES | CommandStatus.THRUST))

    def with_crc(body: bytes) -> bytes:
        return body[:-4] + struct.pack("<I", zlib.crc32(body[:-4]))

    head = struct.unpack_from("<4sHHIIIIQ", good)
    other_version = struct.pack("<4sHHIIIIQ", head[0], head[1] + 1, *head[2:])
    flipped = bytearray(good)
    flipped[40] ^= 0x01
    return [
        (good[:-1], "short"),
        (good[:10], "short"),
        (good + b"\0", "long"),
        (with_crc(b"AQWX" + good[4:]), "bad_magic"),
        (with_crc(other_version + good[32:]), "bad_version"),
        (codec.encode_readings(_standing(), 1), "bad_kind"),  # readings are not for the robot
        (bytes(flipped), "bad_checksum"),
        (with_value("thrust_command", 1, math.nan), "nan"),
        (with_value("ankle_command", 0, math.inf), "inf"),
        (with_value("valve_command", 2, 1.5), "out_of_range"),
        (with_value("ankle_command", 1, -1.01), "out_of_range"),
        (with_value("thrust_command", 0, 1000.5), "out_of_range"),
    ]


def test_every_malformed_command_is_rejected_and_counted_by_the_robot() -> None:
    codec = Codec()
    with UdpEndpoint(bind=LOCAL) as fake_controller:
        link = RobotLink(fake_controller.address)
        try:
            link.send_readings(_standing(), ReadingsStatus.START)  # the robot's port: where it sent from
            ((_data, robot),) = fake_controller.receive(time.monotonic() + 1.0)
            expected: dict[str, int] = {}
            for data, reason in _bad_commands(codec):
                fake_controller.send(data, robot)
                expected[reason] = expected.get(reason, 0) + 1
            got = []
            end = time.monotonic() + 0.5
            while link.rejected.total < sum(expected.values()) and time.monotonic() < end:
                got += link.receive(min(end, time.monotonic() + 0.05))
            assert got == []  # nothing reached the robot's valves
            assert {k: v for k, v in link.rejected.to_dict().items() if v} == expected
            # a good one is delivered, with the ankles' and the thrust commands
            u = np.array([0.1, -0.1, 0.2, 0.2, 0.05, -0.05])
            fake_controller.send(codec.encode_command(u, 2, 0, thrust=np.array([3.0, -2.0])), robot)
            end = time.monotonic() + 1.0
            while not got and time.monotonic() < end:
                got = link.receive(end)
            (msg, _addr, new), *_ = got
            assert new and codec.command_values(msg).tolist() == u.tolist()
            thrust = codec.thrust_values(msg)
            assert thrust is not None and thrust[:2].tolist() == [3.0, -2.0]
        finally:
            link.close()


def test_robot_watchdog_trips_then_resumes_when_commands_return(params: Params) -> None:
    wd = params.bridge.robot_watchdog_s
    hold = Simulator(params).holding_command()
    codec = Codec()
    stop = threading.Event()
    quiet = (0.3, 0.6)  # simulated s: the fake controller answers no readings of this time
    with UdpEndpoint(bind=LOCAL) as fake_controller:

        def serve() -> None:
            while not stop.is_set():
                for data, addr in fake_controller.receive(time.monotonic() + 0.02):
                    m = codec.decode(data)
                    t = float(m.floats[0])  # the first field of the readings: t
                    if not m.status & ReadingsStatus.END and not quiet[0] <= t < quiet[1]:
                        fake_controller.send(codec.encode_command(hold, m.sequence, m.sequence), addr)

        th = threading.Thread(target=serve, daemon=True)
        th.start()
        link = RobotLink(fake_controller.address)
        try:
            run, remote = run_sim_robot(params, link, 1.2, mode="realtime")
        finally:
            link.close()
            stop.set()
            th.join(timeout=5)
    st = remote.stats()
    assert st["watchdog_trips"] >= 1  # (more if the loaded machine paused the fake controller)
    assert wd <= st["safe_state_delays_s"][0] < wd + 0.3
    applied = remote.applied[: remote.ticks]
    t = run.log["t"][: remote.ticks]
    safe = applied[:, 4] == 1.0
    assert safe[(t > quiet[0] + wd) & (t < quiet[1])].any()  # the silence put the valves in the safe state
    assert np.all(applied[safe, 0:4] == 0.0)
    late = t >= quiet[1] + 0.3
    assert late.any() and not safe[late].any()  # and the commands coming again resumed them
    assert np.all(applied[late, 0:4] == hold)
