"""Functions shared by the subcommands: parameters, output folders, seeds (and, re-exported from
:mod:`aquawalk.files`, JSON output and atomic files)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import DataError
from ..files import dumps, jsonable, write_json, write_text_atomic
from ..params import Params, load_params


def add_params_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--params",
        metavar="FILE",
        help="TOML parameter file merged over the defaults (the paper's Table 2)",
    )


def add_mount_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--mount",
        choices=("boom", "free"),
        help="boom: the prototype's rig holds the pitch; free: pitch free, ankles, flat soles "
        "(default: [robot] mount, boom)",
    )


def add_figure_format_argument(parser: argparse.ArgumentParser) -> None:
    from ..figures import FIGURE_FORMATS

    parser.add_argument(
        "--figure-format",
        choices=FIGURE_FORMATS,
        default="png",
        help="file format of the figures (default: %(default)s)",
    )


def params_from_args(args: argparse.Namespace) -> Params:
    params = load_params(getattr(args, "params", None))
    mount = getattr(args, "mount", None)
    if mount is not None:
        params = params.with_overrides(robot={"mount": mount})
    return params


def ensure_out_dir(path: str | Path, flag: str = "--out") -> Path:
    """Create the output folder ``path`` (and its parents) given by option ``flag``; a clear error
    naming it if that is impossible."""
    if not str(path).strip():
        raise DataError(repr(str(path)), f"{flag} must name a folder (use {flag} . for this one)")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DataError(str(p), f"{flag} must be a folder, and this is a file")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise DataError(str(p), f"cannot create the output folder ({err.strerror})") from err
    return p


def seed_argument(text: str) -> int:
    """argparse type of ``--seed``: an integer >= 0 (numpy's generators take no negative seed)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer >= 0")
    return value


__all__ = [
    "add_figure_format_argument",
    "add_mount_argument",
    "add_params_argument",
    "dumps",
    "ensure_out_dir",
    "jsonable",
    "params_from_args",
    "seed_argument",
    "write_json",
    "write_text_atomic",
]
