"""The controller and the twin as two processes over loopback UDP (``aquawalk control`` and
``aquawalk sim-robot``), on both mounts: latency, faults, and the robot's watchdog.

Method, per mount (``boom``, the prototype's rig; ``free``, pitch free with ankles):
``aquawalk control --listen 127.0.0.1:0 --mount M`` started as a child process (its report read
from ``--json`` after SIGTERM); the robot run in this process through
:func:`aquawalk.hil.sim_robot.run_sim_robot` on the default robot and the default 54 s walk:
(a) lockstep, compared bit for bit with the in-process ``run_walk`` (the plant's columns of the
log), with the round trip (readings sent to the command answering them received, on the robot's
clock); (b) real time, clean link; (c) real time with 5 % drops and 2 +- 1 ms delay on every
datagram in both directions; (d) real time with 20 % drops; (e) real time with the controller
killed (SIGKILL) at ``KILL_AFTER_S`` s simulated: the time from the last valid command to the
robot's safe state (its watchdog, ``[bridge] robot_watchdog_s``), measured on the robot's clock,
and what the twin did after. Controller compute is ``WalkingController.step`` timed inside the
controller process (``compute_us_*``); ``inprocess_compute_us_p50`` is the same step timed in
this process on the in-process walk, for the ratio. The numbers depend on the machine's load
(real time on a shared machine is the worst case for the real-time runs): the 1-minute load
average is recorded at the start and at the end of each mount's runs.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from typing import Any

import numpy as np

WALK_S = 54.0
KILL_AFTER_S = 20.0
MOUNTS = ("boom", "free")


def _params(mount: str) -> Any:
    from aquawalk.params import Params

    return Params().with_overrides(robot={"mount": mount})


class _Control:
    """``aquawalk control`` as a child process on an ephemeral loopback port."""

    def __init__(self, mount: str) -> None:
        cmd = [sys.executable, "-m", "aquawalk.cli.main", "control", "--listen", "127.0.0.1:0"]
        self.proc = subprocess.Popen(
            [*cmd, "--mount", mount, "--json"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.proc.stderr is not None
        line = self.proc.stderr.readline()
        if "listening on" not in line:
            self.proc.kill()
            raise RuntimeError(f"aquawalk control did not start: {line!r}")
        host, port = line.split("listening on ")[1].split()[0].rsplit(":", 1)
        self.address = (host, int(port))
        self.killed_at_s: float | None = None

    def report(self) -> dict[str, Any]:
        self.proc.send_signal(signal.SIGTERM)
        out, _ = self.proc.communicate(timeout=120)
        return dict(json.loads(out))

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.communicate(timeout=60)


def _robot(c: _Control, mount: str, mode: str, faults: Any = None, kill: bool = False) -> Any:
    from aquawalk.bridge import FaultyEndpoint, RobotLink, UdpEndpoint
    from aquawalk.hil.sim_robot import run_sim_robot

    endpoint = FaultyEndpoint(faults, peer=c.address) if faults is not None else UdpEndpoint(peer=c.address)
    link = RobotLink(c.address, endpoint=endpoint)
    progress = None
    if kill:

        def progress(t: float) -> None:
            if t >= KILL_AFTER_S and c.proc.poll() is None:
                c.proc.send_signal(signal.SIGKILL)
                c.killed_at_s = t

    try:
        run, remote = run_sim_robot(_params(mount), link, WALK_S, mode=mode, progress=progress)
    finally:
        link.close()
    return run, remote


def _compute(rep: dict[str, Any], prefix: str) -> dict[str, Any]:
    keys = ("ticks", "late_ticks", "compute_us_p50", "compute_us_p99", "compute_us_max", "turnaround_us_p99")
    out = {f"{prefix}_{k}": rep[k] for k in keys}
    out[f"{prefix}_controller_watchdog_trips"] = rep["watchdog_trips"]
    return out


def _outcome(run: Any, remote: Any, prefix: str) -> dict[str, Any]:
    st = remote.stats()
    x = run.log["x"]
    return {
        f"{prefix}_fell": run.fell,
        f"{prefix}_fall_reason": run.fall_reason,
        f"{prefix}_duration_s": run.duration_s,
        f"{prefix}_distance_m": float(x[-1] - x[0]),
        f"{prefix}_commands_late": st["commands_late"],
        f"{prefix}_commands_missing": st["commands_missing"],
        f"{prefix}_robot_watchdog_trips": st["watchdog_trips"],
        f"{prefix}_safe_state_s": st["safe_state_s"],
        f"{prefix}_overruns": st["overruns"],
        f"{prefix}_round_trip_us_p50": st["round_trip_us_p50"],
        f"{prefix}_round_trip_us_p99": st["round_trip_us_p99"],
        f"{prefix}_real_time_factor": run.duration_s / max(run.wall_time_s - st["connect_wait_s"], 1e-9),
    }


def _inprocess_compute_us(mount: str) -> float:
    from aquawalk.control.controller import WalkingController
    from aquawalk.experiments.walk import walking_gait
    from aquawalk.sim import Simulator

    params = _params(mount)
    sim = Simulator(params, n_steps=1, log_every=0, copy_readings=False)
    ctrl = WalkingController(params, walking_gait(params, WALK_S))
    r = sim.reset()
    ctrl.reset(r)
    times = []
    for _ in range(2500):  # 10 s of walking
        t0 = time.perf_counter_ns()
        u = ctrl.step(r)
        times.append((time.perf_counter_ns() - t0) / 1000.0)
        r = sim.step(u, 4)
    return float(np.percentile(times, 50))


def _mount(mount: str) -> dict[str, Any]:
    from aquawalk.bridge import Faults
    from aquawalk.experiments.runner import TRUTH_COLUMNS
    from aquawalk.experiments.walk import run_walk

    out: dict[str, Any] = {"load_average_1min_start": os.getloadavg()[0]}
    expected = run_walk(_params(mount), duration_s=WALK_S).run
    n = len(TRUTH_COLUMNS)
    out["inprocess_fell"] = expected.fell

    c = _Control(mount)
    try:
        run, remote = _robot(c, mount, "lockstep")
    finally:
        rep = c.report()
    out["lockstep_equals_in_process"] = bool(
        run.log.data[:, :n].tobytes() == expected.log.data[:, :n].tobytes()
    )
    out.update(_compute(rep, "lockstep"))
    out.update(_outcome(run, remote, "lockstep"))
    inproc = _inprocess_compute_us(mount)
    out["inprocess_compute_us_p50"] = inproc
    out["lockstep_compute_p50_ratio_to_inprocess"] = rep["compute_us_p50"] / inproc

    cases = {
        "realtime": None,
        "realtime_drop5_delay2": Faults(drop=0.05, delay_ms=2.0, jitter_ms=1.0, seed=1),
        "realtime_drop20": Faults(drop=0.20, seed=2),
    }
    for name, faults in cases.items():
        c = _Control(mount)
        try:
            run, remote = _robot(c, mount, "realtime", faults)
        finally:
            rep = c.report()
        out.update(_compute(rep, name))
        out.update(_outcome(run, remote, name))

    c = _Control(mount)
    try:
        run, remote = _robot(c, mount, "realtime", kill=True)
    finally:
        c.kill()
    out.update(_outcome(run, remote, "killed"))
    delays = remote.stats()["safe_state_delays_s"]
    out["killed_at_s"] = c.killed_at_s
    out["killed_safe_state_delay_s"] = delays[0] if delays else None
    out["killed_fell_after_kill_s"] = (
        run.duration_s - c.killed_at_s if run.fell and c.killed_at_s is not None else None
    )
    out["robot_watchdog_s"] = _params(mount).bridge.robot_watchdog_s
    out["load_average_1min_end"] = os.getloadavg()[0]
    return out


def run() -> dict[str, Any]:
    out: dict[str, Any] = {"walk_s": WALK_S, "kill_after_s": KILL_AFTER_S}
    for mount in MOUNTS:
        out[mount] = _mount(mount)
    return out


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
