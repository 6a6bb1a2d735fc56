"""The command line for a person: ``--version``, ``python -m aquawalk``, help and defaults on every option."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

import aquawalk
from aquawalk.cli.main import build_parser


def _parsers(
    parser: argparse.ArgumentParser, name: str = "aquawalk"
) -> list[tuple[str, argparse.ArgumentParser]]:
    found = [(name, parser)]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                found += _parsers(sub, f"{name} {sub_name}")
    return found


def test_every_option_has_help_and_its_default() -> None:
    missing: list[str] = []
    for name, parser in _parsers(build_parser()):
        for action in parser._actions:
            if isinstance(
                action, (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)
            ):
                continue
            flag = action.option_strings[0] if action.option_strings else action.dest
            if not action.help or action.help == argparse.SUPPRESS:
                missing.append(f"{name} {flag}: no help")
                continue
            has_default = action.default is not None and action.default is not False and not action.required
            if action.option_strings and has_default and "default" not in action.help:
                missing.append(f"{name} {flag}: default {action.default!r} not shown")
    assert missing == []


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"aquawalk {aquawalk.__version__}"


def test_python_dash_m() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "aquawalk", "--version"], capture_output=True, text=True, check=False
    )
    assert out.returncode == 0
    assert out.stdout.strip() == f"aquawalk {aquawalk.__version__}"
