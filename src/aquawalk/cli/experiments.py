"""``aquawalk walk``, ``aquawalk recover`` and ``aquawalk ablation``: the paper's experiments on the twin."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..params import Params
from .common import (
    add_mount_argument,
    add_params_argument,
    dumps,
    ensure_out_dir,
    params_from_args,
    seed_argument,
    write_json,
)

PLANNER_METHODS = ("mpc", "mpc-constrained", "preview")
PLANNER_MODELS = ("full", "damping-only", "terrestrial")


#: longest simulated run the experiment commands accept, s (a log row every 4 ms)
MAX_DURATION_S = 3600.0


def _positive(name: str, value: float) -> float:
    if not (math.isfinite(value) and 0 < value <= MAX_DURATION_S):
        raise ParameterError(name, value, f"must be in (0, {MAX_DURATION_S:g}] s")
    return value


def _common(p: argparse.ArgumentParser) -> None:
    add_params_argument(p)
    add_mount_argument(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (log, figures, summary.json)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--video", action="store_true", help="also write an MP4 rendered offscreen (needs EGL/OSMesa)"
    )
    p.add_argument("--seed", type=seed_argument, default=0, help="sensor-noise seed, >= 0 (default 0)")
    p.add_argument("--method", choices=PLANNER_METHODS, default="mpc", help="pattern generator (default mpc)")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    w = sub.add_parser("walk", help="experiment 1: walk the twin (default 54 s at about 0.02 m/s)")
    _common(w)
    w.add_argument("--duration", type=float, default=54.0, help="simulated time, s (default 54)")
    w.add_argument("--steps", type=int, help="number of swings (default: as many as fit in --duration)")
    w.set_defaults(func=run_walk_cmd)
    r = sub.add_parser("recover", help="experiment 2: balance recovery from pushes of water")
    _common(r)
    r.add_argument("--no-reaction", action="store_true", help="switch the reaction step (Eq 13-14) off")
    r.add_argument("--planner-model", choices=PLANNER_MODELS, default="full", help="the planner's model")
    r.add_argument("--duration", type=float, default=12.0, help="simulated time, s (default 12)")
    r.add_argument(
        "--fluid-feedforward",
        action="store_true",
        help="beyond the paper: feed the sensed flow's Uzmp shift forward into the planner's reference",
    )
    r.set_defaults(func=run_recover_cmd)
    a = sub.add_parser("ablation", help="walk and recover with each planner model; reaction on and off")
    add_params_argument(a)
    add_mount_argument(a)
    a.add_argument("--out", required=True, metavar="DIR")
    a.add_argument("--json", action="store_true")
    a.add_argument("--walk-duration", type=float, default=20.0, help="s (default 20)")
    a.add_argument("--recover-duration", type=float, default=12.0, help="s (default 12)")
    a.add_argument("--seed", type=seed_argument, default=0, help="sensor-noise seed, >= 0 (default 0)")
    a.set_defaults(func=run_ablation_cmd)


def _emit(args: argparse.Namespace, out: Path, summary: dict[str, Any]) -> int:
    """Write and print the summary; exit code 130 when the run was interrupted (its log is kept)."""
    write_json(out / "summary.json", summary)
    if args.json:
        print(dumps(summary))
    else:
        for key, value in summary.items():
            if not isinstance(value, (list, dict)):
                print(f"{key:32s} {value}")
        print(f"results in {out}")
    if summary.get("interrupted"):
        print(f"aquawalk {args.command}: interrupted; what was simulated is in {out}", file=sys.stderr)
        return 130
    return 0


def _video(args: argparse.Namespace, params: Params, log: Any, out: Path, summary: dict[str, Any]) -> None:
    if not args.video:
        return
    from ..experiments.video import render_video

    speed = 4.0 if log["t"][-1] > 20 else 1.0
    summary["video"] = str(render_video(params, log, out / "video.mp4", speed=speed))


def run_walk_cmd(args: argparse.Namespace) -> int:
    from ..control.controller import ControllerConfig
    from ..experiments.plots import plot_actuators, plot_com_feet, plot_fluid_velocity
    from ..experiments.walk import run_walk

    params = params_from_args(args)
    duration = _positive("--duration", args.duration)
    if args.steps is not None and args.steps < 1:
        raise ParameterError("--steps", args.steps, "must be >= 1")
    out = ensure_out_dir(args.out)
    res = run_walk(
        params,
        duration_s=duration,
        n_steps=args.steps,
        config=ControllerConfig(method=args.method),
        seed=args.seed,
    )
    log = res.run.log
    log.to_csv(out / "log.csv")
    summary = res.to_json_dict()
    summary["figures"] = [
        str(
            plot_com_feet(
                log, out / "fig20_com_uzmp_feet.png", "Walking: CoM, Uzmp and feet (content of Fig 20)"
            )
        ),
        str(
            plot_actuators(
                log, out / "fig21_actuators.png", "Walking: actuator positions (content of Fig 21)"
            )
        ),
        str(
            plot_fluid_velocity(
                log, out / "fig22_fluid_velocity.png", "Walking: sensed fluid velocity (Fig 22)"
            )
        ),
    ]
    _video(args, params, log, out, summary)
    return _emit(args, out, summary)


def run_recover_cmd(args: argparse.Namespace) -> int:
    from ..control.controller import ControllerConfig
    from ..experiments.plots import plot_actuators, plot_com_feet, plot_fluid_velocity, plot_uzmp_aux
    from ..experiments.recover import run_recover, with_default_pushes

    params = params_from_args(args)
    duration = _positive("--duration", args.duration)
    out = ensure_out_dir(args.out)
    cfg = ControllerConfig(
        method=args.method,
        planner_model=args.planner_model,
        reaction=not args.no_reaction,
        fluid_feedforward=args.fluid_feedforward,
    )
    res = run_recover(params, duration_s=duration, config=cfg, seed=args.seed)
    log = res.run.log
    log.to_csv(out / "log.csv")
    summary = res.to_json_dict()
    summary["figures"] = [
        str(
            plot_fluid_velocity(
                log, out / "fig24_fluid_velocity.png", "Pushes of water: sensed velocity (Fig 24)"
            )
        ),
        str(plot_uzmp_aux(log, params, args.planner_model, out / "fig25_uzmp_aux.png")),
        str(
            plot_com_feet(
                log, out / "fig26_com_reaction.png", "Reaction: CoM, Uzmp and feet (content of Fig 26)"
            )
        ),
        str(
            plot_actuators(
                log, out / "fig27_actuators.png", "Reaction: actuator positions (content of Fig 27)"
            )
        ),
    ]
    _video(args, with_default_pushes(params), log, out, summary)
    return _emit(args, out, summary)


def run_ablation_cmd(args: argparse.Namespace) -> int:
    from ..experiments.ablation import run_ablation

    params = params_from_args(args)
    out = ensure_out_dir(args.out)
    rows = run_ablation(
        params,
        walk_duration_s=_positive("--walk-duration", args.walk_duration),
        recover_duration_s=_positive("--recover-duration", args.recover_duration),
        seed=args.seed,
    )
    summary = {"rows": [r.to_json_dict() for r in rows]}
    write_json(out / "summary.json", summary)
    if args.json:
        print(dumps(summary))
    else:
        print(
            f"{'experiment':10s} {'model':13s} {'reaction':8s} {'fell':5s} {'Uzmp RMS (m)':>12s} "
            f"{'slip (m)':>9s}  recovery (s)"
        )
        for r in rows:
            rec = ", ".join("-" if x is None else f"{x:.2f}" for x in r.recovery_times_s)
            print(
                f"{r.experiment:10s} {r.planner_model:13s} {r.reaction!s:8s} {r.fell!s:5s} "
                f"{r.uzmp_rms_error_m:12.4f} {r.max_foot_slip_m:9.4f}  {rec}"
            )
    return 0
