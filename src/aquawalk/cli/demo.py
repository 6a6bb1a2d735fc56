"""``aquawalk demo``: run the main jobs with the built-in defaults and write a report.

This module is the command line only; the steps and their runner are in :mod:`.demo_steps`,
imported when the command runs, so that every other command's start does not pay for the
demo's imports (planning, identification, plotting, the quadruped).
"""

from __future__ import annotations

import argparse
import sys

from . import signals
from .common import (
    add_figure_format_argument,
    add_mount_argument,
    add_overwrite_argument,
    add_params_argument,
    ensure_out_dir,
    params_from_args,
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="run the main jobs with the defaults and write an HTML report")
    add_params_argument(p)
    add_mount_argument(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (index.html, summary.json)")
    add_overwrite_argument(p)
    p.add_argument("--no-video", action="store_true", help="skip rendering videos (default: render them)")
    add_figure_format_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .demo_steps import run_demo

    out = ensure_out_dir(args.out, overwrite=args.overwrite)
    params = params_from_args(args)
    ctx = run_demo(
        out,
        params,
        params_file=getattr(args, "params", None),
        video=not args.no_video,
        figure_format=args.figure_format,
    )
    if ctx.summary.get("interrupted"):
        what = signals.signal_name(signals.received() or 2)
        print(f"aquawalk demo: interrupted ({what}); what was finished is in {out}", file=sys.stderr)
        return signals.exit_code()
    total = sum(ctx.report.stage_times.values())
    print(f"report: {out / 'index.html'} ({total:.0f} s)")
    return 0
