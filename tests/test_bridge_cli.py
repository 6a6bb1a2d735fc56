"""``aquawalk control`` and ``aquawalk sim-robot`` as processes over loopback: the lockstep walk
equals ``walk``, the report on SIGTERM, the robot's watchdog when the controller is killed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pytest

from aquawalk.cli.main import main
from aquawalk.control.controller import REFERENCE_COLUMNS
from aquawalk.experiments.runner import TRUTH_COLUMNS

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

CLI = [sys.executable, "-m", "aquawalk.cli.main"]


@contextmanager
def control(*extra: str) -> Iterator[tuple[subprocess.Popen[str], str]]:
    """``aquawalk control`` on an ephemeral loopback port; yields the process and HOST:PORT."""
    proc = subprocess.Popen(
        [*CLI, "control", "--listen", "127.0.0.1:0", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()  # "aquawalk control: listening on HOST:PORT (...)"
        assert "listening on" in line, line
        yield proc, line.split("listening on ")[1].split()[0]
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=30)
        for f in (proc.stdout, proc.stderr):
            if f is not None:
                f.close()


def _csv(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, dtype=str, keep_default_na=False)


@pytest.mark.parametrize("mount", ["boom", "free"])
def test_lockstep_processes_give_the_walk_and_the_report(tmp_path: Path, mount: str) -> None:
    duration = "0.5"
    m = ["--mount", mount]
    assert main(["walk", *m, "--duration", duration, "--out", str(tmp_path / "walk")]) == 0
    dest = ["--out", str(tmp_path / "robot"), "--json"]
    with control(*m, "--duration", duration, "--log", str(tmp_path / "ctl"), "--json") as (proc, addr):
        r = subprocess.run(
            [*CLI, "sim-robot", "--connect", addr, *m, "--lockstep", "--duration", duration, *dest],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert r.returncode == 0, r.stderr
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err  # stopped by the signal, like every command
    report = json.loads(out)
    for key in ("ticks", "late_ticks", "compute_us_p50", "compute_us_p99", "compute_us_max", "rejected"):
        assert key in report
    assert report["ticks"] == 126 and report["watchdog_trips"] == 0 and report["sequence_gaps"] == 0
    assert 0 < report["compute_us_p50"] <= report["compute_us_p99"] <= report["compute_us_max"]
    summary = json.loads(r.stdout)
    walk = json.loads((tmp_path / "walk" / "summary.json").read_text())
    for key in ("fell", "duration_s", "distance_m", "max_foot_slip_m", "uzmp_inside_support_fraction"):
        assert summary[key] == walk[key], key
    assert summary["commands_late"] == 0 and summary["commands_missing"] == 0
    w, rob, ctl = (_csv(tmp_path / d / "log.csv") for d in ("walk", "robot", "ctl"))
    assert list(rob.columns[: len(w.columns)]) == list(w.columns)
    assert rob[list(TRUTH_COLUMNS)].equals(w[list(TRUTH_COLUMNS)])  # the plant moved as in `walk`
    assert ctl[list(REFERENCE_COLUMNS)].equals(w[list(REFERENCE_COLUMNS)])  # the controller planned so
    valves = [
        f"valve_{n}" for n in ("Q1", "Q2", "L1", "L2", *(("ankle1", "ankle2") if mount == "free" else ()))
    ]
    assert [c for c in rob.columns if c.startswith("valve_")] == valves
    assert rob[valves].equals(ctl[valves])  # the robot applied every command sent, the ankles' too
    assert {p.name for p in (tmp_path / "robot").iterdir()} >= {"log.csv", "summary.json"}
    assert len(summary["figures"]) == 3


def test_controller_killed_mid_walk_the_robot_goes_safe(tmp_path: Path) -> None:
    params = tmp_path / "p.toml"
    params.write_text("[bridge]\nrobot_watchdog_s = 0.08\n")
    dest = ["--out", str(tmp_path / "robot"), "--json"]
    with control("--duration", "3") as (proc, addr):
        robot = subprocess.Popen(
            [
                *CLI,
                "sim-robot",
                "--connect",
                addr,
                "--realtime",
                "--duration",
                "3",
                "--params",
                str(params),
                *dest,
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            # kill the controller half a second into the walk
            assert proc.stderr is not None
            line = proc.stderr.readline()
            assert "run 1 started" in line, line
            time.sleep(0.5)
            os.kill(proc.pid, signal.SIGKILL)
            out, err = robot.communicate(timeout=120)
        finally:
            if robot.poll() is None:
                robot.kill()
                robot.wait()
    assert robot.returncode == 0, err
    s = json.loads(out)
    assert s["watchdog_trips"] == 1
    (delay,) = s["safe_state_delays_s"]
    assert 0.08 <= delay < 0.08 + 0.5
    assert s["safe_state_s"] > 0.5  # the rest of the walk in the safe state
    assert "valves in the safe state" in err
    log = pd.read_csv(tmp_path / "robot" / "log.csv")
    safe = log[log["robot_safe"] == 1.0]
    assert len(safe) > 0 and (safe[[f"valve_{n}" for n in ("Q1", "Q2", "L1", "L2")]] == 0.0).all().all()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["control", "--listen", "nohost"], "--listen = 'nohost': must be HOST:PORT"),
        (["control", "--listen", "127.0.0.1:99999"], "must be HOST:PORT with a port in [0, 65535]"),
        (["sim-robot", "--connect", "127.0.0.1:1", "--out", "o", "--drop", "2"], "argument --drop"),
        (
            ["sim-robot", "--connect", "x:1", "--out", "o", "--jitter-ms", "3"],
            "--jitter-ms = 3.0: must be <=",
        ),
    ],
)
def test_bad_bridge_arguments_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    argv = [a if a != "o" else str(tmp_path / "o") for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert len([line for line in err.splitlines() if "error" in line]) == 1


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_a_signal_keeps_the_controllers_report_and_log(tmp_path: Path, sig: int, code: int) -> None:
    from aquawalk.bridge import Codec, ReadingsStatus
    from aquawalk.bridge.transport import UdpEndpoint, parse_address
    from aquawalk.interface import Readings

    codec, ticks = Codec(), 40
    r = Readings.empty()
    r.joint_position[:] = (0.0, 0.0, 0.4, 0.4)
    r.imu_accel[2] = 9.81
    with control("--log", str(tmp_path / "ctl"), "--json") as (proc, addr):
        with UdpEndpoint(peer=parse_address(addr, "addr")) as robot:
            for k in range(ticks):  # a run of 40 readings, each answered before the next
                r.set(t=0.004 * k)
                status = ReadingsStatus.START if k == 0 else 0
                robot.send(codec.encode_readings(r, k, status=status, timestamp_ns=7))
                end = time.monotonic() + 30
                answered = False
                while not answered and time.monotonic() < end:
                    answered = any(codec.decode(d).ack == k for d, _ in robot.receive(end))
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert err.splitlines()[-1] == (
        f"aquawalk control: interrupted ({signal.Signals(sig).name}); what was computed is kept"
    )
    report = json.loads(out)
    assert report["ticks"] == ticks and report["interrupted"] is True
    saved = json.loads((tmp_path / "ctl" / "summary.json").read_text())
    assert saved["ticks"] == ticks and saved["interrupted"] is True
    log = pd.read_csv(tmp_path / "ctl" / "log.csv")
    assert len(log) == ticks and log["readings_sequence"].tolist() == list(range(ticks))


def test_a_busy_address_and_a_log_file_are_one_line_naming_the_option(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{busy.getsockname()[1]}"
        assert main(["control", "--listen", address, "--max-ticks", "1"]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [
        f"aquawalk control: error: --listen = '{address}': cannot listen on this address "
        "(Address already in use)"
    ]
    log = tmp_path / "log.csv"
    log.write_text("")
    assert main(["control", "--listen", "127.0.0.1:0", "--log", str(log)]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [f"aquawalk control: error: {log}: --log must be a folder, and this is a file"]
    assert main(["sim-robot", "--connect", "nohost.invalid:9870", "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(
        "aquawalk sim-robot: error: --connect = 'nohost.invalid:9870': cannot find this host"
    )


def test_both_ends_with_a_key_file_walk_and_a_keyless_robot_is_refused(tmp_path: Path) -> None:
    key = tmp_path / "bridge.key"
    key.write_bytes(os.urandom(32))
    robot = [*CLI, "sim-robot", "--lockstep", "--duration", "0.3", "--json"]
    with control("--key-file", str(key), "--duration", "0.3", "--json") as (proc, addr):
        params = tmp_path / "p.toml"
        params.write_text("[bridge]\nconnect_timeout_s = 0.5\n")
        keyless = subprocess.run(
            [*robot, "--connect", addr, "--params", str(params), "--out", str(tmp_path / "k")],
            capture_output=True,
            text=True,
            timeout=300,
        )
        keyed = subprocess.run(
            [*robot, "--connect", addr, "--key-file", str(key), "--out", str(tmp_path / "r")],
            capture_output=True,
            text=True,
            timeout=300,
        )
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=60)
    assert keyless.returncode == 2 and "no controller answered" in keyless.stderr
    assert keyed.returncode == 0, keyed.stderr
    s = json.loads(keyed.stdout)
    assert s["commands_missing"] == 0 and not s["fell"]
    report = json.loads(out)
    assert report["runs"] == 1 and report["rejected"]["unauthenticated"] > 0  # the keyless robot's


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "': cannot read the key file (No such file or directory)"),
        (b"short", "': must hold a key of 16 to 4096 bytes (it holds 5 bytes)"),
    ],
    ids=["missing", "short"],
)
def test_a_bad_key_file_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes | None, message: str
) -> None:
    key = tmp_path / "bridge.key"
    if content is not None:
        key.write_bytes(content)
    for argv in (
        ["control", "--listen", "127.0.0.1:0", "--key-file", str(key)],
        ["sim-robot", "--connect", "127.0.0.1:9", "--key-file", str(key), "--out", str(tmp_path / "o")],
    ):
        assert main(argv) == 2
        (line,) = capsys.readouterr().err.splitlines()  # the path, shortened if long, then why
        assert line.startswith(f"aquawalk {argv[0]}: error: --key-file = '") and line.endswith(message)
