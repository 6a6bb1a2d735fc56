"""``aquawalk params``: print the default parameters or their JSON Schema, or check a parameter file."""

from __future__ import annotations

import argparse
import json
import sys

from ..params import defaults_toml, json_schema, load_params
from ..validity import check_params


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("params", help="print the default parameters or check a parameter file")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--defaults", action="store_true", help="print the full default TOML")
    g.add_argument(
        "--check",
        metavar="FILE",
        help="validate FILE (merged over the defaults) as walk, recover, plan and model would",
    )
    g.add_argument(
        "--schema", action="store_true", help="print the JSON Schema of a parameter file (for editors)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.defaults:
        sys.stdout.write(defaults_toml())
        return 0
    if args.schema:
        sys.stdout.write(json.dumps(json_schema(), indent=2) + "\n")
        return 0
    check_params(load_params(args.check))
    print(f"{args.check}: ok")
    return 0
