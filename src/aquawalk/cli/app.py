"""The body of the ``aquawalk`` command: the parser, the dispatch, and how errors, signals,
warnings and a closed stdout end a command (imported by :func:`aquawalk.cli.main.main` once its
signal handlers are in).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence
from typing import NoReturn

from ..errors import AquawalkError
from . import signals

#: longest message printed for bad input; longer ones (a huge value echoed) are cut
MAX_MESSAGE_CHARS = 400


def one_line(message: str) -> str:
    """``message`` on one line and at most :data:`MAX_MESSAGE_CHARS` characters."""
    text = " ".join(part.strip() for part in str(message).strip().splitlines() if part.strip())
    if len(text) > MAX_MESSAGE_CHARS:
        text = text[: MAX_MESSAGE_CHARS - 1] + "…"
    return text


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors have the form of every other error: one line,
    ``aquawalk COMMAND: error: ...``, exit 2 (no usage block: ``--help`` shows it)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")


#: MuJoCo's warnings of this process (its text would go to stderr and MUJOCO_LOG.TXT otherwise);
#: the simulator reads MuJoCo's warning counters and reports a bad state as a fall
MUJOCO_WARNINGS: list[str] = []


def _quiet_mujoco() -> None:
    mujoco = sys.modules.get("mujoco")  # imported by the command modules that simulate
    if mujoco is None or not hasattr(mujoco, "set_mju_user_warning"):
        return
    mujoco.set_mju_user_warning(lambda text: MUJOCO_WARNINGS.append(str(text)))


def build_parser(command_modules: Sequence[str]) -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="aquawalk",
        description="Dynamic walking of legged robots under water (underwater ZMP, MPC, MuJoCo twin).",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"aquawalk {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in command_modules:
        importlib.import_module(f"{__package__}.{name}").register(sub)
    return parser


def stdout_gone() -> None:
    """The reader of stdout went away (``| head``): say nothing more there, and let the
    interpreter's last flush succeed."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _err(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def run(argv: Sequence[str] | None, command_modules: Sequence[str]) -> int:
    """Run one command with the warnings routed; see :func:`aquawalk.cli.main.main`."""
    with warnings.catch_warnings():
        # library chatter (deprecations, layout notes) never reaches the terminal; a numerical
        # warning is a bug or a missing bound, and becomes an error (caught below)
        warnings.simplefilter("ignore")
        warnings.simplefilter("error", RuntimeWarning)
        return _run(argv, command_modules)


def _run(argv: Sequence[str] | None, command_modules: Sequence[str]) -> int:
    try:
        parser = build_parser(command_modules)
    except (signals.Interrupted, KeyboardInterrupt):
        raise
    except Exception as err:
        if signals.interruption(err) is not None:  # a signal inside an import (cli/main.py)
            raise
        # MuJoCo loads the OpenGL back-end named by MUJOCO_GL when it is imported; a back-end that
        # cannot load breaks every command, so say so instead of a traceback from inside it
        backend = os.environ.get("MUJOCO_GL")
        if backend is None:
            raise
        _err(
            f"aquawalk: error: MUJOCO_GL = {backend!r}: MuJoCo cannot load this OpenGL back-end "
            f"({type(err).__name__}: {one_line(str(err))}); unset MUJOCO_GL, or install the back-end "
            "(egl: libegl1, osmesa: libosmesa6)"
        )
        return 2
    _quiet_mujoco()
    try:
        args = parser.parse_args(argv)
    except SystemExit as done:  # --help, or a one-line usage error (OneLineParser.error)
        sys.stdout.flush()
        return done.code if isinstance(done.code, int) else 2
    prefix = f"aquawalk {args.command}"
    if getattr(args, "identify_command", None):
        prefix += f" {args.identify_command}"
    out = getattr(args, "out", None)
    if isinstance(out, str) and not out.strip():
        _err(f"{prefix}: error: argument --out: {out!r}: must name a folder (use --out . for this one)")
        return 2
    from ..files import end_outputs

    try:
        code: int = args.func(args)
        sys.stdout.flush()
    except BaseException as err:
        return _ended(prefix, err)
    finally:
        end_outputs()
    return code


def _ended(prefix: str, err: BaseException) -> int:
    """The exit code of a command that raised ``err``, after its one line on stderr."""
    intr = signals.interruption(err)
    if intr is not None:
        signals.hold()
        _err(f"{prefix}: interrupted ({intr.name}); what was computed is kept")
        return intr.exit_code
    if isinstance(err, KeyboardInterrupt):
        signals.hold()
        _err(f"{prefix}: interrupted; what was computed is kept")
        return signals.exit_code()
    if isinstance(err, BrokenPipeError):
        raise err
    if isinstance(err, AquawalkError):
        _err(f"{prefix}: error: {one_line(str(err))}")
        return 2
    if isinstance(err, OSError):  # a path given on the command line that cannot be read or written
        where = f"{err.filename}: " if err.filename else ""
        _err(f"{prefix}: error: {where}{one_line(err.strerror or str(err))}")
        return 2
    if isinstance(err, (RuntimeWarning, FloatingPointError, OverflowError)):
        _err(
            f"{prefix}: error: numerical failure ({one_line(str(err))}): an input is outside the range "
            "the model can compute (check the magnitudes in the parameter file and the inputs)"
        )
        return 2
    raise err
