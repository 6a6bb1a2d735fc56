"""``aquawalk control`` and ``aquawalk sim-robot``: the controller and the twin as two processes
joined over UDP (docs/protocol.md)."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from ..errors import ParameterError
from . import signals
from .common import (
    add_figure_format_argument,
    add_mount_argument,
    add_overwrite_argument,
    add_params_argument,
    dumps,
    ensure_out_dir,
    seed_argument,
    write_json,
)
from .experiments import (
    LOG_FORMATS,
    add_method_argument,
    add_reaction_arguments,
    add_speed_thrust_arguments,
    add_walk_arguments,
    check_duration,
    controller_config,
    walk_params,
    walk_steps,
)

#: the walk's summary keys that need the controller's references, which the robot does not see
REMOTE_UNKNOWN_KEYS = (
    "steps_taken",
    "joint_rms_error",
    "uzmp_rms_error_m",
    "steps_planned",
    "planner_method",
    "planner_model",
)


def _probability(flag: str) -> Any:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise argparse.ArgumentTypeError(f"{text!r}: must be a probability in [0, 1]")
        return value

    parse.__name__ = flag
    return parse


def _milliseconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= 10_000.0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be in [0, 10000] ms")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer >= 1")
    return value


def _add_key_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--key-file",
        metavar="FILE",
        help="authenticate every datagram with HMAC-SHA256 under the key held by FILE (16 to 4096 "
        "bytes, the same file at both ends; docs/protocol.md); default: CRC-32 only",
    )


def _codec(args: argparse.Namespace) -> Any:
    """The codec of ``--key-file`` (None: the default, without a key)."""
    from ..bridge.auth import read_key
    from ..bridge.protocol import Codec

    return Codec(key=read_key(args.key_file)) if args.key_file is not None else None


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    c = sub.add_parser(
        "control",
        help="run the walking controller as a process answering readings over UDP (docs/protocol.md)",
    )
    c.add_argument("--listen", required=True, metavar="HOST:PORT", help="UDP address to listen on")
    add_params_argument(c)
    c.add_argument("--log", metavar="DIR", help="write DIR/log.csv (received and sent) and DIR/summary.json")
    c.add_argument("--json", action="store_true", help="print the report as one JSON object on stdout")
    c.add_argument("--max-ticks", type=_positive_int, help="stop after N commands (default: until a signal)")
    _add_key_argument(c)
    add_mount_argument(c)
    add_walk_arguments(c, "length of the walk the gait is planned for, s (default: %(default)g)")
    add_method_argument(c)
    add_reaction_arguments(c)
    c.set_defaults(func=run_control_cmd)

    r = sub.add_parser("sim-robot", help="run the twin as a stand-in robot for `aquawalk control` over UDP")
    r.add_argument("--connect", required=True, metavar="HOST:PORT", help="the controller's UDP address")
    _add_key_argument(r)
    mode = r.add_mutually_exclusive_group()
    mode.add_argument(
        "--realtime",
        dest="mode",
        action="store_const",
        const="realtime",
        help="step on the wall clock at the control period, holding the last command (default)",
    )
    mode.add_argument(
        "--lockstep",
        dest="mode",
        action="store_const",
        const="lockstep",
        help="wait for each command before stepping (deterministic: the in-process walk; default: realtime)",
    )
    add_params_argument(r)
    add_mount_argument(r)
    r.add_argument("--duration", type=float, default=54.0, help="simulated time, s (default: %(default)g)")
    add_speed_thrust_arguments(r)
    r.add_argument("--out", required=True, metavar="DIR", help="output folder (log, figures, summary.json)")
    add_overwrite_argument(r)
    r.add_argument("--json", action="store_true", help="print the summary as one JSON object on stdout")
    r.add_argument("--seed", type=seed_argument, default=0, help="sensor-noise seed, >= 0 (default: 0)")
    r.add_argument(
        "--log-format",
        choices=LOG_FORMATS,
        default="csv",
        help="log.csv or log.parquet (default: %(default)s)",
    )
    add_figure_format_argument(r)
    f = r.add_argument_group("fault injection (applied to every datagram, both directions)")
    f.add_argument(
        "--drop",
        type=_probability("--drop"),
        default=0.0,
        metavar="P",
        help="loss probability (default: %(default)s)",
    )
    f.add_argument(
        "--delay-ms", type=_milliseconds, default=0.0, metavar="D", help="delay, ms (default: %(default)s)"
    )
    f.add_argument(
        "--jitter-ms",
        type=_milliseconds,
        default=0.0,
        metavar="J",
        help="delay +- J ms, uniform (default: %(default)s)",
    )
    f.add_argument(
        "--duplicate",
        type=_probability("--duplicate"),
        default=0.0,
        metavar="P",
        help="duplication probability (default: %(default)s)",
    )
    f.add_argument(
        "--reorder",
        type=_probability("--reorder"),
        default=0.0,
        metavar="P",
        help="probability of holding a datagram back one period (default: %(default)s)",
    )
    f.add_argument(
        "--corrupt",
        type=_probability("--corrupt"),
        default=0.0,
        metavar="P",
        help="probability of one bit flipped (default: %(default)s)",
    )
    f.add_argument(
        "--fault-seed",
        type=seed_argument,
        default=0,
        help="seed of the fault injection (default: %(default)s)",
    )
    r.set_defaults(func=run_sim_robot_cmd, mode="realtime")


def _say(command: str) -> Any:
    def notify(message: str) -> None:
        print(f"aquawalk {command}: {message}", file=sys.stderr, flush=True)

    return notify


def run_control_cmd(args: argparse.Namespace) -> int:
    from ..bridge.link import ControllerLink
    from ..bridge.transport import parse_address
    from ..experiments.walk import walking_gait
    from ..hil.control_node import ControllerNode

    params = walk_params(args)
    address = parse_address(args.listen, "--listen")
    duration = check_duration("--duration", args.duration)
    log_dir = ensure_out_dir(args.log, "--log") if args.log else None
    gait = walking_gait(params, duration, walk_steps(args))
    config = controller_config(args)
    codec = _codec(args)
    try:
        link = ControllerLink(
            address, codec, period_s=params.control.period_s, release_s=params.bridge.watchdog_s
        )
    except OSError as err:  # the address is in use, not this machine's, or a name without an address
        why = err.strerror or str(err)
        raise ParameterError("--listen", args.listen, f"cannot listen on this address ({why})") from err
    say = _say("control")
    # SIGINT, SIGTERM or SIGHUP stops the serving at the next datagram or poll; the report and the
    # log are written, then the signal ends the command (128 + its number, one line)
    with signals.deferred():
        try:
            node = ControllerNode(
                params, gait, config, link, max_ticks=args.max_ticks, log=log_dir is not None, notify=say
            )
            host, port = link.endpoint.address
            say(f"listening on {host}:{port} (period {params.control.period_s:g} s)")
            report = node.serve(lambda: signals.pending() is not None)
        finally:
            link.close()
        summary = report.to_json_dict()
        summary["interrupted"] = signals.pending() is not None
        if log_dir is not None:
            summary["logs"] = [str(log_dir / "log.csv")]
            write_json(log_dir / "summary.json", summary)
            run_log = node.run_log()
            assert run_log is not None
            run_log.to_csv(log_dir / "log.csv")
        if args.json:
            print(dumps(summary), flush=True)
        else:
            for key, value in summary.items():
                print(f"{key:20s} {value}", flush=True)
    return 0


def run_sim_robot_cmd(args: argparse.Namespace) -> int:
    import numpy as np

    from ..bridge.link import RobotLink
    from ..bridge.transport import Faults, FaultyEndpoint, UdpEndpoint, parse_address, resolve
    from ..control.controller import ControllerConfig
    from ..experiments.plots import walk_figures
    from ..experiments.runner import RunLog
    from ..experiments.walk import WalkResult, walking_gait
    from ..hil.sim_robot import run_sim_robot
    from ..provenance import provenance
    from .experiments import _write_outputs, write_log
    from .outputs import interrupted_before_run

    params = walk_params(args)
    peer = parse_address(args.connect, "--connect")
    duration = check_duration("--duration", args.duration)
    faults = Faults(
        drop=args.drop,
        delay_ms=args.delay_ms,
        jitter_ms=args.jitter_ms,
        duplicate=args.duplicate,
        reorder=args.reorder,
        corrupt=args.corrupt,
        reorder_hold_ms=1000.0 * params.control.period_s,
        seed=args.fault_seed,
    )
    codec = _codec(args)
    peer = resolve(peer, "--connect", args.connect)  # the address its commands come from
    out = ensure_out_dir(args.out, overwrite=args.overwrite)
    endpoint = FaultyEndpoint(faults, peer=peer) if faults.active else UdpEndpoint(peer=peer)
    link = RobotLink(peer, codec, endpoint=endpoint, period_s=params.control.period_s)
    try:
        with interrupted_before_run(out / "summary.json"):
            run, remote = run_sim_robot(
                params, link, duration, mode=args.mode, seed=args.seed, notify=_say("sim-robot")
            )
    finally:
        link.close()
    n = run.log.data.shape[0]
    extra = np.full((n, len(remote.columns)), np.nan)
    m = min(n, remote.ticks)
    extra[:m] = remote.applied[:m]
    log = RunLog(run.log.columns + remote.columns, np.hstack([run.log.data, extra]))
    summary: dict[str, Any] = WalkResult(
        run=run, gait=walking_gait(params, duration), config=ControllerConfig()
    ).to_json_dict()
    for key in REMOTE_UNKNOWN_KEYS:
        summary[key] = None
    summary["wall_time_s"] = run.wall_time_s
    summary.update(remote.stats())
    active = run.wall_time_s - remote.connect_wait_s
    summary["real_time_factor"] = run.duration_s / active if active > 0 else None
    if isinstance(endpoint, FaultyEndpoint):
        sent, received = endpoint.sent.to_dict(), endpoint.received.to_dict()
        summary["faults_injected"] = {"sent": sent, "received": received}
    prov = provenance(params, args.params, args.seed)
    summary["provenance"] = prov
    mode = args.mode

    def lines(s: dict[str, Any]) -> list[str]:
        state = f"FELL ({s['fall_reason']})" if s["fell"] else "did not fall"
        return [
            f"sim-robot ({mode}): {state} in {s['duration_s']:.1f} s simulated, "
            f"{s['distance_m']:.3f} m walked",
            f"commands late {s['commands_late']}, missing {s['commands_missing']}; "
            f"robot watchdog trips {s['watchdog_trips']}; rejected {sum(s['rejected'].values())}",
        ]

    return _write_outputs(
        args,
        out,
        summary,
        n,
        lambda: write_log(log, out, args.log_format, params, prov, run),
        lambda: walk_figures(log, params),
        lambda: None,
        lines,
    )
