"""The command line for a person: ``--version``, ``python -m aquawalk``, help and defaults on every option."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys

import pytest

import aquawalk
from aquawalk.cli.app import build_parser as _build
from aquawalk.cli.main import COMMAND_MODULES

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow


def build_parser() -> argparse.ArgumentParser:
    return _build(COMMAND_MODULES)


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


def test_walk_prints_a_short_summary_with_units(tmp_path: object, capsys: pytest.CaptureFixture[str]) -> None:
    from aquawalk.cli.main import main

    assert main(["walk", "--duration", "2", "--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert err == ""  # no progress bar when stderr is not a terminal
    lines = out.strip().splitlines()
    assert len(lines) <= 8
    assert "did not fall" in lines[0] and "s simulated" in lines[0]
    assert "m/s" in out and "mm" in out and "rad" in out
    assert "None" not in out
    assert re.search(r"\d\.\d{6,}", out) is None  # no 53.99999999996485


def test_progress_bar_draws_only_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    from aquawalk.cli import progress

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    for stream, drawn in ((io.StringIO(), False), (Tty(), True)):
        monkeypatch.setattr(sys, "stderr", stream)
        with progress.simulated_time_bar(2.0, "walk") as update:
            update(1.0)
            update(2.0)
        assert ("aquawalk walk" in stream.getvalue()) is drawn


def test_compile_covers_every_kernel_of_the_package() -> None:
    import json
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "aquawalk", "compile", "--json"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["left_out"] == []
    assert report["kernels"] == len(report["compiled"]) + len(report["cached"]) >= 16
    assert "aquawalk.experiments.capture.capture" in report["compiled"] + report["cached"]
