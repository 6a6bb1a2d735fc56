"""``aquawalk walk``, ``aquawalk recover`` and ``aquawalk ablation``: the paper's experiments on the twin."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..api_checks import LEG_LOG_FORMATS
from ..errors import ParameterError
from ..params import Params
from ..planning.methods import METHODS
from . import signals
from .common import (
    add_figure_format_argument,
    add_mount_argument,
    add_overwrite_argument,
    add_params_argument,
    add_robot_argument,
    dumps,
    ensure_out_dir,
    params_from_args,
    robot_file,
    seed_argument,
    write_text_atomic,
)
from .outputs import keep_summary, run_folder, write_summary
from .progress import simulated_time_bar

#: ``--method``: the pattern generators (:data:`aquawalk.planning.methods.METHODS`)
PLANNER_METHODS = METHODS

#: the balance strategies of ``recover --strategy`` (as :data:`aquawalk.control.strategies.STRATEGIES`)
STRATEGIES = ("paper", "flow-mpc", "footstep-mpc", "upstream", "oracle", "capture")
PLANNER_MODELS = ("full", "damping-only", "terrestrial", "whole")
#: formats of the run log (``--log-format``)
LOG_FORMATS = ("csv", "parquet", "mcap")


#: longest simulated run the experiment commands accept, s (a log row every 4 ms)
MAX_DURATION_S = 3600.0


def check_duration(name: str, value: Any) -> float:
    """``value`` as a simulated time in (0, :data:`MAX_DURATION_S`] s, or :class:`ParameterError`
    naming ``name`` (the option or keyword that gave it)."""
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        seconds = math.nan
    if not (math.isfinite(seconds) and 0 < seconds <= MAX_DURATION_S):
        raise ParameterError(name, value, f"must be in (0, {MAX_DURATION_S:g}] s")
    return seconds


#: file name of the ``--video`` of each command, in DIR (as ``aquawalk demo`` names its videos)
VIDEO_NAMES: dict[str, str] = {"walk": "walk.mp4", "recover": "recover.mp4"}


def _common(p: argparse.ArgumentParser, command: str) -> None:
    add_params_argument(p)
    add_mount_argument(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (log, figures, summary.json)")
    add_overwrite_argument(p)
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object on stdout")
    p.add_argument(
        "--video",
        action="store_true",
        help=f"also write DIR/{VIDEO_NAMES[command]} rendered offscreen (needs EGL or OSMesa; "
        "default: no video)",
    )
    p.add_argument("--seed", type=seed_argument, default=0, help="sensor-noise seed, >= 0 (default: 0)")
    add_method_argument(p)
    p.add_argument(
        "--log-format",
        choices=LOG_FORMATS,
        default="csv",
        help="format of the run log: log.csv, log.parquet or log.mcap (for Foxglove; default: %(default)s)",
    )
    add_figure_format_argument(p)


# ---- the options of walk and recover, shared with `aquawalk control` and `aquawalk sim-robot`
def add_method_argument(p: argparse.ArgumentParser) -> None:
    """``--method``: the pattern generator."""
    p.add_argument(
        "--method", choices=PLANNER_METHODS, default="mpc", help="pattern generator (default: %(default)s)"
    )


def add_speed_thrust_arguments(p: argparse.ArgumentParser) -> None:
    """``--speed V`` and ``--thrust on|off`` of ``walk`` (read by :func:`walk_params`)."""
    p.add_argument(
        "--speed",
        type=float,
        metavar="V",
        help="a gait of mean speed V (m/s) while stepping (default: [gait])",
    )
    p.add_argument(
        "--thrust", choices=("on", "off"), help="use the thrusters of [robot.thrusters] (default: [thrust])"
    )


def add_walk_arguments(
    p: argparse.ArgumentParser, duration_help: str = "simulated time, s (default: %(default)g)"
) -> None:
    """The walk's ``--duration``, ``--steps``, ``--speed`` and ``--thrust``."""
    p.add_argument("--duration", type=float, default=54.0, help=duration_help)
    p.add_argument("--steps", type=int, help="number of swings (default: as many as fit in --duration)")
    add_speed_thrust_arguments(p)


def add_reaction_arguments(p: argparse.ArgumentParser) -> None:
    """The recovery's ``--no-reaction``, ``--planner-model``, ``--fluid-feedforward``, ``--strategy``
    (read by :func:`controller_config`)."""
    p.add_argument(
        "--no-reaction", action="store_true", help="switch the reaction step (Eq 13-14) off (default: on)"
    )
    p.add_argument(
        "--planner-model",
        choices=PLANNER_MODELS,
        default="full",
        help="the model the planner believes (default: %(default)s)",
    )
    p.add_argument(
        "--fluid-feedforward",
        action="store_true",
        help="beyond the paper: feed the sensed flow's Uzmp shift forward into the planner's reference "
        "(default: off)",
    )
    p.add_argument(
        "--strategy",
        choices=STRATEGIES,
        default=None,
        help="how a push is answered: paper (Eq 13-14), flow-mpc, footstep-mpc, upstream, oracle, capture "
        "(default: capture on the free mount, paper on the boom)",
    )


def walk_params(args: argparse.Namespace) -> Params:
    """The parameters of ``--params``, ``--mount``, and (where the command has them) ``--speed``
    and ``--thrust``."""
    from ..experiments.speed import walk_options

    return walk_options(params_from_args(args), getattr(args, "speed", None), getattr(args, "thrust", None))


def walk_steps(args: argparse.Namespace) -> int | None:
    """``--steps``, checked (>= 1), or None."""
    if args.steps is not None and args.steps < 1:
        raise ParameterError("--steps", args.steps, "must be >= 1")
    n: int | None = args.steps
    return n


def controller_config(args: argparse.Namespace) -> Any:
    """The :class:`~aquawalk.control.controller.ControllerConfig` of the options above (those a
    command lacks at their defaults)."""
    from ..control.controller import ControllerConfig

    return ControllerConfig(
        method=args.method,
        planner_model=getattr(args, "planner_model", "full"),
        reaction=not getattr(args, "no_reaction", False),
        fluid_feedforward=getattr(args, "fluid_feedforward", False),
        strategy=getattr(args, "strategy", None),
    )


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    w = sub.add_parser("walk", help="experiment 1: walk the twin (default 54 s at about 0.02 m/s)")
    _common(w, "walk")
    add_walk_arguments(w)
    add_robot_argument(w, allow_file=True)
    w.add_argument(
        "--gait",
        choices=("crawl", "trot"),
        help="four legs (--robot quadruped or FILE.xml): crawl (one leg at a time) or trot (diagonal pairs) "
        "(default: [quadruped.gait] gait, crawl)",
    )
    w.add_argument(
        "--yaw-rate",
        type=float,
        metavar="W",
        help="four legs (--robot quadruped or FILE.xml): turn at W rad/s "
        "(default: [quadruped.gait] yaw_rate, 0)",
    )
    w.set_defaults(func=run_walk_cmd)
    r = sub.add_parser("recover", help="experiment 2: balance recovery from pushes of water")
    _common(r, "recover")
    add_reaction_arguments(r)
    r.add_argument("--duration", type=float, default=12.0, help="simulated time, s (default: %(default)g)")
    add_robot_argument(r, allow_file=True)
    r.add_argument(
        "--push-heading-deg",
        type=float,
        metavar="DEG",
        help="four legs (--robot quadruped or FILE.xml): every push of [current] flows toward DEG, deg "
        "from +x (0: +x, 90: +y, 180: -x as the paper's pushes), its peak speed kept "
        "(default: the pushes as [current] gives them)",
    )
    r.set_defaults(func=run_recover_cmd)
    a = sub.add_parser("ablation", help="walk and recover with each planner model; reaction on and off")
    add_params_argument(a)
    add_mount_argument(a)
    a.add_argument("--out", required=True, metavar="DIR", help="output folder (summary.json)")
    add_overwrite_argument(a)
    a.add_argument("--json", action="store_true", help="print the table as one JSON object on stdout")
    a.add_argument(
        "--walk-duration",
        type=float,
        default=20.0,
        help="simulated time of each walk, s (default: %(default)g)",
    )
    a.add_argument(
        "--recover-duration",
        type=float,
        default=12.0,
        help="simulated time of each recovery, s (default: %(default)g)",
    )
    a.add_argument("--seed", type=seed_argument, default=0, help="sensor-noise seed, >= 0 (default: 0)")
    add_figure_format_argument(a)
    a.add_argument(
        "--strategies",
        action="store_true",
        help="instead: recover with each balance strategy "
        "(paper, flow-mpc, footstep-mpc, upstream, oracle, capture)",
    )
    a.add_argument(
        "--sweep",
        metavar="DIR",
        action="append",
        help="with --strategies: a finished sweep with a strategy axis (drawn: recoverable push vs duration; "
        "its strategy table in strategy_table.md); repeat for several sweeps (e.g. one per mount)",
    )
    a.set_defaults(func=run_ablation_cmd)


def _emit(args: argparse.Namespace, out: Path, summary: dict[str, Any], lines: list[str]) -> int:
    """Print the summary (already written: ``lines`` for a person, or ``--json``); exit 128 + the
    signal when the run was interrupted (what was simulated is kept)."""
    if args.json:
        print(dumps(summary))
    else:
        for line in lines:
            print(line)
        print(f"results in {out} (summary.json, {', '.join(Path(f).name for f in summary.get('logs', []))})")
    if summary.get("interrupted"):
        name = signals.signal_name(signals.received() or 2)
        print(
            f"aquawalk {args.command}: interrupted ({name}); what was simulated is in {out}",
            file=sys.stderr,
        )
        return signals.exit_code()
    return 0


def _write_outputs(
    args: argparse.Namespace,
    out: Path,
    summary: dict[str, Any],
    n_rows: int,
    write_logs: Callable[[], list[str]],
    make_figures: Callable[[], Mapping[str, Any]],
    video: Callable[[], None],
    lines: Callable[[dict[str, Any]], list[str]],
) -> int:
    """``summary.json`` first, then the log, the figures and the video (see cli/outputs.py)."""
    from ..figures import save_figure

    summary["logs"] = []
    summary["figures"] = []
    with keep_summary(out / "summary.json", summary):
        with signals.deferred():
            summary["logs"] = write_logs()
        signals.rearm()  # a signal from now on stops the figures; the summary is kept
        stopped_early = bool(summary.get("interrupted")) and n_rows < 2
        if not stopped_early:
            for name, fig in make_figures().items():
                summary["figures"].append(str(save_figure(fig, out / name, args.figure_format)))
        if not summary.get("interrupted"):
            video()
    if stopped_early:
        return _emit(args, out, summary, [f"{args.command}: interrupted before a period was simulated"])
    return _emit(args, out, summary, lines(summary))


def _video(args: argparse.Namespace, params: Params, log: Any, out: Path, summary: dict[str, Any]) -> None:
    if not args.video:
        return
    from ..experiments.video import render_video, replay_speed

    name = VIDEO_NAMES[args.command]
    fall = (str(summary["fall_reason"]), float(summary["duration_s"])) if summary.get("fell") else None
    summary["video"] = str(render_video(params, log, out / name, speed=replay_speed(log), fall=fall))


def write_log(
    log: Any, out: Path, fmt: str, params: Params, meta: dict[str, Any], run: Any = None
) -> list[str]:
    """Write the run log as ``out/log.<fmt>``; returns the paths written. ``run``: the
    :class:`~aquawalk.experiments.runner.LoopRun` of the log (its start and its fall, for MCAP)."""
    if fmt == "csv":
        return [str(log.to_csv(out / "log.csv"))]
    if fmt == "parquet":
        return [str(log.to_parquet(out / "log.parquet"))]
    if fmt == "mcap":
        from ..experiments.mcap_log import mcap_run_options, write_mcap

        return [str(write_mcap(log, out / "log.mcap", params, metadata=meta, **mcap_run_options(run)))]
    raise ParameterError("--log-format", fmt, f"must be one of {', '.join(LOG_FORMATS)}")


def _mm(x: float) -> str:
    return f"{1000 * x:.1f} mm"


def _fell_line(command: str, summary: dict[str, Any]) -> str:
    wall = summary.get("wall_time_s")
    speed = f", {summary['real_time_factor']:.1f}x real time" if summary.get("real_time_factor") else ""
    state = (
        f"FELL ({summary['fall_reason']}: {summary.get('fall_message') or 'see summary.json'})"
        if summary["fell"]
        else "did not fall"
    )
    wall_text = f"{wall:.1f} s wall{speed}" if isinstance(wall, float) else speed.lstrip(", ")
    return f"{command}: {state} in {summary['duration_s']:.1f} s simulated ({wall_text})"


def walk_lines(summary: dict[str, Any]) -> list[str]:
    """A short account of a walk for a person, with units."""
    joints = ", ".join(
        f"{k} {v:.4f} rad" if k.startswith("Q") else f"{k} {_mm(v)}"
        for k, v in summary["joint_rms_error"].items()
    )
    return [
        _fell_line("walk", summary),
        f"  {summary['steps_taken']} steps, {summary['distance_m']:.3f} m, "
        f"mean speed {summary['mean_speed_mps']:.4f} m/s (the paper: about 0.02 m/s)",
        f"  Uzmp inside the support {100 * summary['uzmp_inside_support_fraction']:.0f} % of the time, "
        f"RMS error {_mm(summary['uzmp_rms_error_m'])}; "
        f"largest stance-foot slip {_mm(summary['max_foot_slip_m'])}",
        f"  joint RMS error: {joints}",
    ]


def recover_lines(summary: dict[str, Any]) -> list[str]:
    """A short account of a recovery for a person, with units."""
    lines = [
        _fell_line("recover", summary),
        f"  planner model {summary['planner_model']}, reaction {'on' if summary['reaction'] else 'off'}; "
        f"largest stance-foot slip {_mm(summary['max_foot_slip_m'])}, "
        f"largest Uzmp error {_mm(summary['max_uzmp_error_m'])}",
    ]
    for k, d in enumerate(summary["disturbances"]):
        rec = "not recovered" if d["recovered_at_s"] is None else f"recovered at {d['recovered_at_s']:.2f} s"
        lines.append(
            f"  push {k + 1} detected at {d['t_start_s']:.2f} s: "
            f"peak {d['peak_fluid_velocity_mps']:+.3f} m/s, Uzmp_aux {d['uzmp_aux_ref_m']:+.3f} m, "
            f"step {d['step_back_m']:+.3f} m, {rec}"
        )
    if not summary["disturbances"]:
        lines.append("  no push detected")
    return lines


def run_walk_cmd(args: argparse.Namespace) -> int:
    from ..control.controller import ControllerConfig
    from ..experiments.plots import walk_figures
    from ..experiments.walk import run_walk
    from ..provenance import provenance

    if robot_file(args) is not None or params_from_args(args).robot.model == "quadruped":
        return run_quadruped_walk_cmd(args)
    for flag, value in (("--gait", args.gait), ("--yaw-rate", args.yaw_rate)):
        if value is not None:
            raise ParameterError(
                flag,
                value,
                "only with a four-legged robot, --robot quadruped or FILE.xml (the biped's gait is [gait])",
            )
    params = walk_params(args)
    duration = check_duration("--duration", args.duration)
    steps = walk_steps(args)
    with (
        run_folder(args.out, overwrite=args.overwrite) as out,
        simulated_time_bar(duration, "walk") as progress,
    ):
        res = run_walk(
            params,
            duration_s=duration,
            n_steps=steps,
            config=ControllerConfig(method=args.method),
            seed=args.seed,
            progress=progress,
        )
    log = res.run.log
    summary = res.to_json_dict()
    summary["wall_time_s"] = res.run.wall_time_s
    prov = provenance(params, args.params, args.seed)
    summary["provenance"] = prov
    return _write_outputs(
        args,
        out,
        summary,
        len(log["t"]),
        lambda: write_log(log, out, args.log_format, params, prov, res.run),
        lambda: walk_figures(log, params),
        lambda: _video(args, params, log, out, summary),
        walk_lines,
    )


def quadruped_walk_params(args: argparse.Namespace) -> Params:
    """``--params``, ``--robot quadruped``, then ``--gait``, ``--speed``, ``--yaw-rate`` over
    ``[quadruped.gait]``."""
    return quadruped_gait_overrides(
        params_from_args(args),
        quadruped_method(args),
        {"gait": args.gait, "speed": args.speed, "yaw_rate": args.yaw_rate},
        {"quadruped.gait.speed": "--speed", "quadruped.gait.yaw_rate": "--yaw-rate"},
    )


def quadruped_gait_overrides(
    params: Params, method: dict[str, Any], values: Mapping[str, Any], names: Mapping[str, str]
) -> Params:
    """``params`` with ``[quadruped.gait]``'s ``method`` (:func:`quadruped_method`'s override) and
    each of ``values`` (gait, speed, yaw_rate) that is not None; a value out of range is named
    as ``names`` says (the option that gave it)."""
    gait: dict[str, Any] = dict(method)
    for key, value in values.items():
        if value is not None:
            gait[key] = value
    if not gait:
        return params
    try:
        return params.with_overrides(quadruped={"gait": gait})
    except ParameterError as e:
        name = names.get(e.name)
        if name is None:
            raise
        raise ParameterError(name, e.value, e.valid) from None


#: how a command names a four-legged robot in its messages
CLI_LEGS = "--robot quadruped or FILE.xml"


def quadruped_method(args: argparse.Namespace) -> dict[str, Any]:
    """``--method`` as the ``[quadruped.gait]`` override it makes (:func:`quadruped_method_override`)."""
    return quadruped_method_override(args.method, "--method", CLI_LEGS)


def quadruped_method_override(method: str, name: str, legs: str) -> dict[str, Any]:
    """``method`` as the ``[quadruped.gait]`` override it makes: ``mpc-constrained`` sets
    ``method``; ``mpc`` (the default) leaves the parameter file's; anything else (``preview``,
    the biped's) raises :class:`ParameterError` naming ``name``, ``legs`` saying how the caller
    names a four-legged robot."""
    if method == "mpc":
        return {}
    if method != "mpc-constrained":
        raise ParameterError(
            name, method, f"must be mpc or mpc-constrained with a four-legged robot ({legs})"
        )
    return {"method": method}


def refuse_biped_options(checks: Sequence[tuple[str, Any, str | None]], legs: str = CLI_LEGS) -> None:
    """Raise :class:`ParameterError` on the first of ``checks`` (name, value or None when unset or
    at its allowed value, what it must be or None for "not available") set for a four-legged
    robot; ``legs`` says how the caller names one."""
    for flag, value, allowed in checks:
        if value is not None:
            why = f"must be {allowed}" if allowed else "not available"
            raise ParameterError(flag, value, f"{why} with a four-legged robot ({legs})")


def _quadruped_logs(args: argparse.Namespace, res: Any, out: Path, summary: dict[str, Any]) -> list[str]:
    return write_quadruped_log(res, out, args.log_format, summary)


def write_quadruped_log(res: Any, out: Path, log_format: str, summary: dict[str, Any]) -> list[str]:
    """A quadruped run's log: ``out/log.mcap`` (``log_format`` mcap) or ``out/log.csv``."""
    if log_format == "mcap":
        from ..quadruped.mcap_log import write_quadruped_mcap

        meta = {k: v for k, v in summary.get("provenance", {}).items() if not isinstance(v, dict)}
        start = time.time() - res.wall_time_s
        return [str(write_quadruped_mcap(res, out / "log.mcap", meta, start_unix_s=start))]
    from ..files import write_columns_csv
    from ..quadruped.walk import COLUMNS

    return [str(write_columns_csv(out / "log.csv", COLUMNS, [res.log[c] for c in COLUMNS]))]


def _quadruped_video(args: argparse.Namespace, res: Any, out: Path, summary: dict[str, Any]) -> None:
    """``--video``: ``out/walk.mp4`` or ``out/recover.mp4``, the run from a 3/4 view."""
    if args.video:
        summary["video"] = str(quadruped_video(res, out / VIDEO_NAMES[args.command], summary))


def quadruped_video(res: Any, path: Path, summary: dict[str, Any]) -> Path:
    """The quadruped run ``res`` as an MP4 at ``path`` from a 3/4 view, its fall (``summary``) held."""
    from ..experiments.video import replay_speed
    from ..quadruped.video import render_quadruped_video

    fall = (str(summary["fall_reason"]), float(summary["fall_time_s"])) if summary.get("fell") else None
    return Path(render_quadruped_video(res, path, speed=replay_speed(res.log), fall=fall))


def _common_quadruped_checks(args: argparse.Namespace) -> list[tuple[str, Any, str | None]]:
    return [
        (
            "--log-format",
            None if args.log_format in LEG_LOG_FORMATS else args.log_format,
            " or ".join(LEG_LOG_FORMATS),
        ),
    ]


def run_quadruped_walk_cmd(args: argparse.Namespace) -> int:
    """``walk --robot quadruped``: the built-in quadruped's walk (docs/quadruped.md)."""
    from ..provenance import provenance
    from ..quadruped.plots import quadruped_figures
    from ..quadruped.walk import run_quadruped_walk

    params = quadruped_walk_params(args)
    refuse_biped_options(
        [("--steps", args.steps, None), ("--thrust", args.thrust, None), *_common_quadruped_checks(args)]
    )
    duration = check_duration("--duration", args.duration)
    with (
        run_folder(args.out, overwrite=args.overwrite) as out,
        simulated_time_bar(duration, "walk") as progress,
    ):
        if robot_file(args) is not None:
            from ..quadruped.user_walk import run_user_walk

            res = run_user_walk(str(robot_file(args)), params, duration, progress=progress, seed=args.seed)
        else:
            res = run_quadruped_walk(params, duration, progress=progress, seed=args.seed)
    summary = dict(res.summary)
    summary["provenance"] = provenance(params, args.params, args.seed)
    return _write_outputs(
        args,
        out,
        summary,
        len(res.log["t"]),
        lambda: _quadruped_logs(args, res, out, summary),
        lambda: quadruped_figures(res.log, res.plan),
        lambda: _quadruped_video(args, res, out, summary),
        quadruped_walk_lines,
    )


def run_quadruped_recover_cmd(args: argparse.Namespace) -> int:
    """``recover --robot quadruped``: the quadruped standing in pushes from any heading
    (docs/quadruped.md, Pushes)."""
    from ..provenance import provenance
    from ..quadruped.plots import quadruped_recover_figures
    from ..quadruped.recover import pushes_toward, run_quadruped_recover

    params = params_from_args(args)
    method = quadruped_method(args)
    if method:
        params = params.with_overrides(quadruped={"gait": method})
    refuse_biped_options(
        [
            ("--strategy", args.strategy, None),
            ("--no-reaction", args.no_reaction or None, None),
            ("--planner-model", None if args.planner_model == "full" else args.planner_model, "full"),
            ("--fluid-feedforward", args.fluid_feedforward or None, None),
            *_common_quadruped_checks(args),
        ]
    )
    duration = check_duration("--duration", args.duration)
    true = pushes_toward(params, args.push_heading_deg)  # a bad heading before the folder is made
    with (
        run_folder(args.out, overwrite=args.overwrite) as out,
        simulated_time_bar(duration, "recover") as progress,
    ):
        res, summary = run_quadruped_recover(
            params,
            duration,
            push_heading_deg=args.push_heading_deg,
            robot_file=robot_file(args),
            progress=progress,
            seed=args.seed,
        )
    summary["provenance"] = provenance(true, args.params, args.seed)
    return _write_outputs(
        args,
        out,
        summary,
        len(res.log["t"]),
        lambda: _quadruped_logs(args, res, out, summary),
        lambda: quadruped_recover_figures(res.log, res.plan, summary["disturbances"]),
        lambda: _quadruped_video(args, res, out, summary),
        quadruped_recover_lines,
    )


def quadruped_recover_lines(summary: dict[str, Any]) -> list[str]:
    """A short account of the quadruped's recovery for a person, with units."""
    state = (
        f"FELL at {summary['fall_time_s']:.2f} s ({summary['fall_reason']})"
        if summary["fell"]
        else "did not fall"
    )
    lines = [f"recover ({summary['robot']}, standing): {state} in {summary['simulated_s']:.1f} s simulated"]
    for d in summary["disturbances"]:
        rec = (
            "not recovered"
            if d["recovered_at_s"] is None
            else f"recovered at {d['recovered_at_s']:.2f} s ({d['recovery_s']:.2f} s after it passed)"
        )
        ceiling = (
            ""
            if d["steady_ceiling_mps"] is None
            else f", {d['fraction_of_steady_ceiling']:.2f} of the steady ceiling "
            f"{d['steady_ceiling_mps']:.2f} m/s"
        )
        lines.append(
            f"  push at {d['t_start_s']:.1f} s: {d['peak_speed_mps']:.3f} m/s toward "
            f"{d['heading_deg']:.0f} deg{ceiling}; CoM moved {_mm(d['max_com_excursion_m'])}, "
            f"tilt {d['max_tilt_rad']:.3f} rad; {rec}"
        )
    return lines


def quadruped_walk_lines(summary: dict[str, Any]) -> list[str]:
    wall = summary.get("wall_time_s")
    state = (
        f"FELL at {summary['fall_time_s']:.2f} s ({summary['fall_reason']})"
        if summary["fell"]
        else "did not fall"
    )
    lines = [
        f"walk ({summary['robot']}, {summary['gait']}): {state} in {summary['simulated_s']:.1f} s simulated "
        f"({wall:.1f} s wall)"
    ]
    if "distance_m" in summary:
        lines += [
            f"  distance {summary['distance_m']:.3f} m, mean speed {summary['mean_speed_mps']:.4f} m/s "
            f"(command {summary['speed_command_mps']:g} m/s after {summary.get('start_s', 0):g} s standing)",
            f"  heading error max {summary['heading_error_rad']:.4f} rad, "
            f"lateral drift {summary['lateral_drift_m']:.4f} m, "
            f"max |roll| {summary['max_abs_roll_rad']:.4f} rad",
            f"  Uzmp inside the support polygon "
            f"{100 * summary['uzmp_inside_support_fraction']:.1f} % of the time",
        ]
    return lines


def run_recover_cmd(args: argparse.Namespace) -> int:
    from ..experiments.plots import recover_figures
    from ..experiments.recover import run_recover, with_default_pushes
    from ..provenance import provenance

    if robot_file(args) is not None or params_from_args(args).robot.model == "quadruped":
        return run_quadruped_recover_cmd(args)
    if args.push_heading_deg is not None:
        raise ParameterError(
            "--push-heading-deg",
            args.push_heading_deg,
            "only with a four-legged robot, --robot quadruped or FILE.xml "
            "(the biped is planar: its pushes are [current] pulses along x)",
        )
    params = params_from_args(args)
    duration = check_duration("--duration", args.duration)
    cfg = controller_config(args)
    with (
        run_folder(args.out, overwrite=args.overwrite) as out,
        simulated_time_bar(duration, "recover") as progress,
    ):
        res = run_recover(params, duration_s=duration, config=cfg, seed=args.seed, progress=progress)
    log = res.run.log
    summary = res.to_json_dict()
    summary["wall_time_s"] = res.run.wall_time_s
    true_params = with_default_pushes(params)
    prov = provenance(params, args.params, args.seed)
    summary["provenance"] = prov
    return _write_outputs(
        args,
        out,
        summary,
        len(log["t"]),
        lambda: write_log(log, out, args.log_format, true_params, prov, res.run),
        lambda: recover_figures(log, params, args.planner_model, true_params.current.pulse_start),
        lambda: _video(args, true_params, log, out, summary),
        recover_lines,
    )


def run_strategies_cmd(args: argparse.Namespace, params: Params, out: Path) -> int:
    """``ablation --strategies``: the recovery experiment per strategy, its table and figures."""
    import json

    from ..errors import AquawalkError
    from ..experiments.strategies import (
        cop_figure,
        cop_window,
        recoverable_push_figure,
        run_strategy_comparison,
    )
    from ..sweep.store import RowStore
    from ..sweep.strategy_table import sweep_strategy_table, sweep_table_markdown

    sweep_summaries: list[dict[str, Any]] = []
    sweep_rows = []
    for folder in args.sweep or []:
        path = Path(folder) / "summary.json"
        try:
            sweep_summaries.append(json.loads(path.read_text(encoding="utf-8")))
            sweep_rows.append(RowStore(folder).read_rows())
        except (OSError, ValueError, AquawalkError) as err:
            raise ParameterError(
                "--sweep", folder, f"must be a finished sweep's folder with a summary.json ({err})"
            ) from err
    recover_s = check_duration("--recover-duration", args.recover_duration)
    from ..balance.ceiling import push_ceiling

    ceiling = push_ceiling(params)
    with simulated_time_bar(6 * recover_s, "ablation --strategies") as progress:
        rows, results = run_strategy_comparison(
            params, duration_s=recover_s, seed=args.seed, progress=progress
        )
    from ..figures import save_figures

    window, title = cop_window(params)
    figs = {"strategies_cop": cop_figure(results, window, title=title)}
    table = None
    if sweep_summaries:
        import pandas as pd

        figs["recoverable_push"] = recoverable_push_figure(sweep_summaries)
        # a case in two of the sweeps (the same case id: the same inputs) counts once
        rows_all = pd.concat(sweep_rows, ignore_index=True).drop_duplicates("case_id")
        table = sweep_strategy_table(rows_all)
        text = sweep_table_markdown(table, ceiling)
        write_text_atomic(out / "strategy_table.md", text + "\n")
    figures = [str(p) for p in save_figures(figs, out, args.figure_format).values()]
    summary: dict[str, Any] = {"rows": [r.to_json_dict() for r in rows], "figures": figures}
    summary["push_ceiling"] = ceiling["push_ceiling"]
    summary["push_ceiling_forward"] = ceiling["push_ceiling_forward"]
    if table is not None:
        summary["max_recoverable_push_by_strategy"] = [
            e for sm in sweep_summaries for e in (sm.get("max_recoverable_push_by_model") or [])
        ]
        summary["strategy_table"] = [r.to_json_dict() for r in table]
    write_summary(out / "summary.json", summary)
    if args.json:
        print(dumps(summary))
    else:
        print(
            f"{'strategy':13s} {'fell':5s} {'slip (m)':>9s} {'steps':>5s} {'Uzmp in soles':>13s} "
            f"{'CoP in soles':>12s} {'Uzmp out (m)':>12s}  recovery (s)"
        )
        for r in rows:
            rec = _recovery_text(r.recovery_times_s)
            print(
                f"{r.strategy:13s} {r.fell!s:5s} {r.max_foot_slip_m:9.4f} {r.steps:5d} "
                f"{r.uzmp_in_soles_during_pushes:13.3f} {r.cop_in_soles_during_pushes:12.3f} "
                f"{r.max_uzmp_outside_m:12.3f}  {rec}"
            )
        if table is not None:
            print(sweep_table_markdown(table, ceiling))
        print(f"results in {out}")
    return 0


def _recovery_text(times_s: Sequence[float | None]) -> str:
    """Recovery times (s) for a table row: two decimals each, ``-`` for a push never recovered."""
    return ", ".join("-" if x is None else f"{x:.2f}" for x in times_s)


def run_ablation_cmd(args: argparse.Namespace) -> int:
    from ..experiments.ablation import run_ablation

    params = params_from_args(args)
    out = ensure_out_dir(args.out, overwrite=args.overwrite)
    if args.strategies:
        return run_strategies_cmd(args, params, out)
    if args.sweep is not None:
        raise ParameterError("--sweep", args.sweep, "is an option of --strategies")
    walk_s = check_duration("--walk-duration", args.walk_duration)
    recover_s = check_duration("--recover-duration", args.recover_duration)
    total = len(PLANNER_MODELS) * walk_s + (len(PLANNER_MODELS) + 2) * recover_s
    with simulated_time_bar(total, "ablation") as progress:
        rows = run_ablation(
            params, walk_duration_s=walk_s, recover_duration_s=recover_s, seed=args.seed, progress=progress
        )
    interrupted = any(r.interrupted for r in rows)
    summary: dict[str, Any] = {"rows": [r.to_json_dict() for r in rows], "interrupted": interrupted}
    write_summary(out / "summary.json", summary)
    if args.json:
        print(dumps(summary))
    else:
        print(
            f"{'experiment':10s} {'model':13s} {'reaction':8s} {'fell':5s} {'Uzmp RMS (m)':>12s} "
            f"{'slip (m)':>9s}  recovery (s)"
        )
        for r in rows:
            rec = _recovery_text(r.recovery_times_s)
            print(
                f"{r.experiment:10s} {r.planner_model:13s} {r.reaction!s:8s} {r.fell!s:5s} "
                f"{r.uzmp_rms_error_m:12.4f} {r.max_foot_slip_m:9.4f}  {rec}"
            )
    if interrupted:
        name = signals.signal_name(signals.received() or 2)
        print(f"aquawalk ablation: interrupted ({name}); the rows so far are in {out}", file=sys.stderr)
        return signals.exit_code()
    return 0
