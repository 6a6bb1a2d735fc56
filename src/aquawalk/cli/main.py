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
)


def _err(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    restore = signals.install()  # first: a signal during the imports below is handled too
    try:
        from .app import run

        return run(argv, COMMAND_MODULES)
    except signals.Interrupted as err:
        signals.hold()
        _err(f"aquawalk: interrupted ({err.name})")
        return err.exit_code
    except KeyboardInterrupt:
        signals.hold()
        _err("aquawalk: interrupted")
        return 130
    except BrokenPipeError:
        signals.hold()
        from .app import stdout_gone

        stdout_gone()
        return 0
    finally:
        restore()


if __name__ == "__main__":
    sys.exit(main())
