"""Functions shared by the subcommands: parameters, output folders, seeds (and, re-exported from
:mod:`aquawalk.files`, JSON output and atomic files)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import DataError, RunFolderError
from ..files import (
    begin_outputs,
    dumps,
    jsonable,
    remove_run_outputs,
    run_outputs,
    write_json,
    write_text_atomic,
)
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


def add_robot_argument(parser: argparse.ArgumentParser, *, allow_file: bool = False) -> None:
    if not allow_file:
        parser.add_argument(
            "--robot",
            choices=("biped", "quadruped"),
            help="biped: the paper's planar biped; quadruped: the built-in quadruped twin "
            "(docs/quadruped.md) (default: [robot] model, biped)",
        )
        return
    parser.add_argument(
        "--robot",
        type=_robot_choice,
        metavar="{biped,quadruped,FILE.xml}",
        help="biped: the paper's planar biped; quadruped: the built-in quadruped twin; FILE.xml: your own "
        "legged robot's MJCF, watered by aquawalk (docs/quadruped.md, Your own robot) "
        "(default: [robot] model, biped)",
    )


def _robot_choice(text: str) -> str:
    if text in ("biped", "quadruped") or text.lower().endswith(".xml"):
        return text
    raise argparse.ArgumentTypeError(f"must be biped, quadruped or a file ending in .xml, not {text!r}")


def robot_file(args: argparse.Namespace) -> str | None:
    """The MJCF file ``--robot FILE.xml`` names, or None (a built-in robot)."""
    robot = getattr(args, "robot", None)
    return robot if robot is not None and robot not in ("biped", "quadruped") else None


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
    robot = getattr(args, "robot", None)
    if robot is not None and robot_file(args) is None:
        params = params.with_overrides(robot={"model": robot})
    return params


def add_overwrite_argument(parser: argparse.ArgumentParser) -> None:
    """``--overwrite``: a run into a folder that holds another run's outputs removes them first
    (read by :func:`ensure_out_dir`)."""
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="--out may hold another run's outputs: remove them first (only the files aquawalk wrote, "
        "listed in DIR/.aquawalk-outputs; default: refuse such a folder)",
    )


def ensure_out_dir(path: str | Path, flag: str = "--out", *, overwrite: bool | None = None) -> Path:
    """Create the output folder ``path`` (and its parents) given by option ``flag``; a clear error
    naming it if that is impossible.

    ``overwrite`` not None: ``path`` is the folder of this run's outputs. A folder that holds
    another run's (:func:`aquawalk.files.run_outputs`: the files its manifest lists, or a
    ``summary.json`` or ``log.*``) is refused unless ``overwrite``, which removes them first; the
    files written from now on are listed in its manifest."""
    p = _make_out_dir(path, flag)
    if overwrite is None:
        return p
    old = run_outputs(p)
    if old and not overwrite:
        names = [q.relative_to(p).as_posix() for q in old]
        more = f", and {len(names) - 3} more" if len(names) > 3 else ""
        raise RunFolderError(
            f"{flag} {p} holds another run's outputs ({', '.join(names[:3])}{more}): choose a new or "
            f"empty folder, or pass --overwrite to remove them first"
        )
    if old:
        remove_run_outputs(p)
    begin_outputs(p)
    return p


def _make_out_dir(path: str | Path, flag: str) -> Path:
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
    "add_overwrite_argument",
    "add_params_argument",
    "add_robot_argument",
    "dumps",
    "ensure_out_dir",
    "jsonable",
    "params_from_args",
    "seed_argument",
    "write_json",
    "write_text_atomic",
]
