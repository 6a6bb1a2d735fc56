"""Entry point of the ``aquawalk`` command.

Exit codes: 0 success; 2 bad input or bad parameters (one line on stderr naming the field
and its valid range, no traceback); 1 an unexpected internal error.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from ..errors import AquawalkError

#: Modules under ``aquawalk.cli`` that each provide ``register(subparsers)``.
COMMAND_MODULES: tuple[str, ...] = (
    "params_cmd",
    "analyze",
    "plan",
    "demo",
    "model_cmd",
    "identify",
    "sim_check",
    "sweep",
    "experiments",
    "bridge_cmd",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="aquawalk",
        description="Dynamic walking of legged robots under water (underwater ZMP, MPC, MuJoCo twin).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__package__}.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        parser = build_parser()
    except Exception as err:
        # MuJoCo loads the OpenGL back-end named by MUJOCO_GL when it is imported; a back-end that
        # cannot load breaks every command, so say so instead of a traceback from inside it
        backend = os.environ.get("MUJOCO_GL")
        if backend is None:
            raise
        print(
            f"aquawalk: error: MUJOCO_GL = {backend!r}: MuJoCo cannot load this OpenGL back-end "
            f"({type(err).__name__}: {err}); unset MUJOCO_GL, or install the back-end "
            "(egl: libegl1, osmesa: libosmesa6)",
            file=sys.stderr,
        )
        return 2
    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
    except AquawalkError as err:
        print(f"aquawalk {args.command}: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # a path given on the command line that cannot be read or written
        where = f"{err.filename}: " if err.filename else ""
        print(f"aquawalk {args.command}: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"aquawalk {args.command}: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
