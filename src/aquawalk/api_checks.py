"""The flat API's checks of its keywords, shared by :mod:`aquawalk.api` and
:mod:`aquawalk.api_legs`: a bad value raises :class:`~aquawalk.errors.ParameterError` naming the
keyword, its value and what it must be."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .errors import ParameterError

#: the log formats of a four-legged robot's run (the command's ``--log-format``, the API's
#: ``log_format``)
LEG_LOG_FORMATS: tuple[str, ...] = ("csv", "mcap")


def choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    """``value`` must be one of ``choices``."""
    if value not in choices:
        raise ParameterError(name, value, f"must be one of {', '.join(repr(c) for c in choices)}")


def check_figure_format(fmt: str) -> str:
    """``fmt`` must be a figure format (png, svg, pdf)."""
    from .figures import FIGURE_FORMATS

    choice("figure_format", fmt, FIGURE_FORMATS)
    return fmt


def out_dir(path: str | Path) -> Path:
    """The folder ``path``, made if needed (refused as ``dir`` if it cannot be)."""
    from .cli.common import ensure_out_dir

    return ensure_out_dir(path, "dir")
