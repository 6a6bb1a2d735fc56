"""Entry point of the ``aquawalk`` command.

Exit codes: 0 success; 2 bad input or bad parameters (one line on stderr naming the field
and its valid range, no traceback); 1 an unexpected internal error; 128 + the signal's number
(130 SIGINT, 143 SIGTERM, 129 SIGHUP) when interrupted, after writing what was computed; 0 when
the reader of stdout went away (``| head``), quietly.

This module imports only :mod:`sys` and :mod:`.signals` (the standard library's ``signal``): the
signal handlers are installed by the first instruction of :func:`main`, before the command
modules (argparse, NumPy, MuJoCo, matplotlib) are imported.
"""

from __future__ import annotations

import sys

from . import signals

TYPE_CHECKING = False
if TYPE_CHECKING:
    from collections.abc import Sequence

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
    "compile_cmd",
)


def _err(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command of ``argv`` (None: the process's own command line, and then this is the
    process's end: see :func:`aquawalk.cli.signals.settle`) and return its exit code."""
    process = argv is None
    restore = signals.install()  # first: a signal during the imports below is handled too
    if process:
        signals.guard_exit()
    try:
        code = _dispatch(argv)
        if process:
            code = signals.settle(code)
    except signals.Interrupted as err:  # landed after the command's end, before settle
        signals.hold()
        _err(f"aquawalk: interrupted ({err.name})")
        code = signals.settle(err.exit_code) if process else err.exit_code
    finally:
        if not process:
            restore()
    return code


def _dispatch(argv: Sequence[str] | None) -> int:
    try:
        from .app import run

        return run(argv, COMMAND_MODULES)
    except KeyboardInterrupt as err:
        signals.hold()
        if isinstance(err, signals.Interrupted):
            _err(f"aquawalk: interrupted ({err.name})")
            return err.exit_code
        _err("aquawalk: interrupted")
        return 130
    except BrokenPipeError:
        signals.hold()
        from .app import stdout_gone

        stdout_gone()
        return 0
    except BaseException as err:
        # a signal inside the import of a compiled module comes back as the loader's own error
        # (MuJoCo's ``ImportError: initialization failed``), the handler's exception in its chain
        intr = signals.interruption(err)
        if intr is None:
            raise
        signals.hold()
        _err(f"aquawalk: interrupted ({intr.name})")
        return intr.exit_code


if __name__ == "__main__":
    sys.exit(main())
