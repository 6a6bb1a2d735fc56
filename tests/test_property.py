"""Property tests: random parameter files and random CSVs at the public entry points.

Every case ends in exit 0, or in exit 2 with exactly one line on stderr; never a traceback, a
library warning, or a NaN in an output. Examples are derandomized (the same on every run, so CI
is deterministic) and bounded in number to keep the CPU cost modest.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aquawalk.cli.main import main

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

SETTINGS = settings(
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _defaults() -> dict[str, Any]:
    from aquawalk.params import defaults_toml

    data: dict[str, Any] = tomllib.loads(defaults_toml())
    return data


def _leaves(table: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], Any]]:
    out: list[tuple[tuple[str, ...], Any]] = []
    for k, v in table.items():
        if isinstance(v, dict):
            out.extend(_leaves(v, (*prefix, k)))
        else:
            out.append(((*prefix, k), v))
    return out


LEAVES = _leaves(_defaults())


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def _toml(changes: dict[tuple[str, ...], Any]) -> str:
    tables: dict[tuple[str, ...], list[str]] = {}
    for path, value in changes.items():
        tables.setdefault(path[:-1], []).append(f"{path[-1]} = {_toml_value(value)}")
    return "".join(f"[{'.'.join(t)}]\n" + "\n".join(lines) + "\n\n" for t, lines in tables.items())


def _scaled(v: Any) -> st.SearchStrategy[Any]:
    """Values a hostile but realistic user writes in place of the default ``v``."""
    wild: st.SearchStrategy[Any] = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(min_value=-(10**30), max_value=10**30),
        st.sampled_from([0, -1, 10**400, 1e-300, 1e300, -1e300, 1e30, True, "", "1.0"]),
        st.booleans(),
        st.text(max_size=12),
    )
    if isinstance(v, bool) or not isinstance(v, (int, float, list)):
        return wild
    if isinstance(v, list):
        return st.one_of(st.lists(st.floats(allow_nan=False, width=32), max_size=4), wild)
    exponents = st.integers(min_value=-12, max_value=12)
    scaled = st.builds(
        lambda k, s: type(v)(v * s * 10.0**k) if isinstance(v, float) else v * s * 10**k,
        exponents,
        st.sampled_from([1, -1]),
    )
    return st.one_of(scaled, wild)


@st.composite
def parameter_files(draw: st.DrawFn) -> str:
    n = draw(st.integers(min_value=1, max_value=3))
    picks = draw(st.lists(st.sampled_from(range(len(LEAVES))), min_size=n, max_size=n, unique=True))
    changes = {LEAVES[i][0]: draw(_scaled(LEAVES[i][1])) for i in picks}
    return _toml(changes)


CELL = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-2.0, max_value=2.0).map(lambda x: f"{x:.6g}"),
    st.sampled_from(["", "x", "1e298", "-1e298", "nan", "1e-320", "0", " 1 "]),
)


@st.composite
def csv_files(draw: st.DrawFn, names: tuple[str, str]) -> str:
    header = draw(
        st.sampled_from(
            [
                ",".join(names),
                "\ufeff" + ",".join(names),
                f"{names[1]},{names[0]}",
                f"{names[0]},{names[1]},{names[0]}",
                names[0],
                "",
            ]
        )
    )
    width = len(header.split(","))
    rows = draw(st.lists(st.lists(CELL, min_size=width, max_size=width), max_size=40))
    if draw(st.booleans()) and names[0] == "t":  # a regular time axis, as real records have
        rows = [[f"{0.05 * k:.2f}", *r[1:]] for k, r in enumerate(rows)]
    return header + "\n" + "".join(",".join(r) + "\n" for r in rows)


def _check_run(capsys: pytest.CaptureFixture[str], argv: list[str], outputs: list[Path]) -> None:
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Warning" not in err, err
    if code == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("aquawalk "), err
        return
    assert code == 0, (code, err)
    assert err == "", err
    assert "NaN" not in out and "nan" not in out.lower().split(), out
    for p in outputs:
        if p.exists() and p.suffix == ".csv":
            _assert_finite_csv(p)


def _assert_finite_csv(path: Path) -> None:
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    for line in lines[1:]:
        for name, cell in zip(header, line.split(","), strict=True):
            if name.startswith(("support_", "foot_")):
                continue  # undefined (NaN) where no foot is on the floor, by design
            assert math.isfinite(float(cell)), (path.name, name, line)


def _in_tmp(fn: Callable[[Path], None]) -> None:
    with tempfile.TemporaryDirectory() as d:
        fn(Path(d))


@settings(SETTINGS, max_examples=60)
@given(text=parameter_files())
def test_random_parameter_files(capsys: pytest.CaptureFixture[str], text: str) -> None:
    def run(d: Path) -> None:
        f = d / "p.toml"
        f.write_text(text, encoding="utf-8")
        _check_run(capsys, ["params", "--check", str(f)], [])
        _check_run(capsys, ["analyze", "--params", str(f), "--json"], [])
        _check_run(capsys, ["identify", "added-mass-table", "--params", str(f), "--json"], [])

    _in_tmp(run)


@settings(SETTINGS, max_examples=12)
@given(text=parameter_files())
def test_random_parameter_files_plan_and_model(capsys: pytest.CaptureFixture[str], text: str) -> None:
    def run(d: Path) -> None:
        f = d / "p.toml"
        f.write_text(text, encoding="utf-8")
        _check_run(
            capsys, ["plan", "--params", str(f), "--out", str(d / "plan"), "--json"], [d / "plan/plan.csv"]
        )
        _check_run(capsys, ["model", "--params", str(f), "--out", str(d / "model")], [])

    _in_tmp(run)


@settings(SETTINGS, max_examples=40)
@given(decay=csv_files(("t", "y")), damping=csv_files(("v", "force")))
def test_random_identification_csvs(capsys: pytest.CaptureFixture[str], decay: str, damping: str) -> None:
    def run(d: Path) -> None:
        (d / "decay.csv").write_text(decay, encoding="utf-8")
        (d / "damping.csv").write_text(damping, encoding="utf-8")
        rig = ["--spring-stiffness", "120", "--mass", "4.2"]
        _check_run(capsys, ["identify", "added-mass", str(d / "decay.csv"), *rig, "--json"], [])
        _check_run(capsys, ["identify", "damping", str(d / "damping.csv"), "--json"], [])

    _in_tmp(run)


@settings(SETTINGS, max_examples=10)
@given(flow=csv_files(("t", "v")))
def test_random_plan_csvs(capsys: pytest.CaptureFixture[str], flow: str) -> None:
    def run(d: Path) -> None:
        (d / "flow.csv").write_text(flow, encoding="utf-8")
        (d / "ref.csv").write_text(flow.replace(",v", ",uzmp_ref", 1), encoding="utf-8")
        out = d / "o"
        _check_run(
            capsys,
            ["plan", "--fluid-velocity-csv", str(d / "flow.csv"), "--out", str(out)],
            [out / "plan.csv"],
        )
        _check_run(
            capsys,
            ["plan", "--zmp-ref", str(d / "ref.csv"), "--method", "preview", "--out", str(out)],
            [out / "plan.csv"],
        )

    _in_tmp(run)


@pytest.mark.parametrize(
    "text",
    [
        "[current]\nvelocity = [1e300, 0.0, 0.0]\n",
        "[robot.sensor]\ncontact_threshold = 1e30\n",
        "[body]\nmass = 1e-300\n",
        "[current]\npulse_start = [0.1]\npulse_rise = [0.1]\npulse_duration = [0.5]\n"
        "pulse_peak_x = [1e200]\npulse_peak_y = [0.0]\npulse_peak_z = [0.0]\n",
    ],
)
def test_hostile_parameter_files_in_a_walk(tmp_path: Path, text: str) -> None:
    """A few subprocess cases of the closed loop: refused in one line, or a run that ends in a
    documented fall; never a warning (NumPy's or MuJoCo's) or a NaN with ``fell: false``."""
    f = tmp_path / "p.toml"
    f.write_text(text)
    out = tmp_path / "o"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "aquawalk.cli.main",
            "walk",
            "--duration",
            "1.5",
            "--params",
            str(f),
            "--out",
            str(out),
            "--json",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    if r.returncode == 2:
        assert len(r.stderr.splitlines()) == 1 and r.stderr.startswith("aquawalk walk: error: "), r.stderr
        return
    assert r.returncode == 0 and r.stderr == "", r.stderr
    summary = json.loads(r.stdout)
    if not summary["fell"]:
        import pandas as pd

        log = pd.read_csv(out / "log.csv")
        defined = log.drop(columns=["cop_x", "support_true_lower", "support_true_upper"])
        assert defined.notna().all().all()
    else:
        assert summary["fall_reason"] in {
            "diverged",
            "simulation",
            "no_contact",
            "sank",
            "slip",
            "force",
            "workspace",
        }
