"""``aquawalk identify``: JSON keys, figures, and every bad input as exit 2 naming the file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from _identify_synth import decay_signal, write_csv
from aquawalk.cli.main import main

K, M = 120.0, 4.2
RIG = ["--spring-stiffness", "120", "--mass", "4.2"]


def _good_trial(path: Path, seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    t, y = decay_signal(0.0339, 4.36, phase=rng.uniform(-3, 3), offset=0.1, noise=2e-4, rng=rng)
    return write_csv(path, "t,y", t, y)


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["identify", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_added_mass_json_and_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    files = [str(_good_trial(tmp_path / f"trial{i}.csv", i)) for i in range(3)]
    code, out, _ = _run(
        capsys, "added-mass", *files, *RIG, "--volume", "1.111e-3", "--json", "--out", str(tmp_path)
    )
    assert code == 0
    d = json.loads(out)
    assert list(d) == [
        "trials",
        "mean_added_mass_kg",
        "std_added_mass_kg",
        "mean_added_mass_coefficient",
        "std_added_mass_coefficient",
    ]
    assert [tr["file"] for tr in d["trials"]] == files
    wn = 4.36 / math.sqrt(1 - 0.0339**2)
    assert d["mean_added_mass_kg"] == pytest.approx(K / wn**2 - M, abs=0.01)
    assert d["mean_added_mass_coefficient"] == pytest.approx((K / wn**2 - M) / 1.111, abs=0.01)
    assert (tmp_path / "added_mass.png").stat().st_size > 10_000
    assert (tmp_path / "added_mass_trials.csv").read_text().count("\n") == 4


def test_damping_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    v = np.linspace(-0.5, 0.5, 21)
    path = write_csv(tmp_path / "cfd.csv", "v,force", v, 18.6 * v + 134.4 * np.abs(v) * v)
    code, out, _ = _run(capsys, "damping", str(path), "--json", "--out", str(tmp_path))
    assert code == 0
    d = json.loads(out)
    assert list(d) == [
        "linear_damping",
        "quadratic_damping",
        "linear_damping_ci",
        "quadratic_damping_ci",
        "r_squared",
    ]
    assert d["linear_damping"] == pytest.approx(18.6, rel=1e-8)
    assert len(d["quadratic_damping_ci"]) == 2
    assert (tmp_path / "damping.png").exists()


def test_table_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, "added-mass-table", "--json")
    assert code == 0
    d = json.loads(out)
    assert list(d) == ["bodies", "total_kg"]
    assert set(d["bodies"][0]) == {
        "name",
        "mass_kg",
        "added_mass_kg",
        "total_kg",
        "added_mass_coefficient",
        "geometric_estimate",
    }
    assert round(d["total_kg"], 3) == 10.551


def _bad_decay_files(tmp: Path) -> dict[str, tuple[Path, str]]:
    t, y = decay_signal(0.0339, 4.36, offset=0.1)
    cases: dict[str, tuple[Path, str]] = {}
    cases["missing"] = (write_csv(tmp / "missing.csv", "time,y", t, y), "missing column")
    y_nan = y.copy()
    y_nan[40] = np.nan
    cases["nan"] = (write_csv(tmp / "nan.csv", "t,y", t, y_nan), "NaN")
    t_back = t.copy()
    t_back[50], t_back[51] = t_back[51], t_back[50]
    cases["backwards"] = (write_csv(tmp / "backwards.csv", "t,y", t_back, y), "not increasing")
    t_dup = t.copy()
    t_dup[60] = t_dup[59]
    cases["duplicate"] = (write_csv(tmp / "duplicate.csv", "t,y", t_dup, y), "duplicated")
    ts, ys = decay_signal(0.0339, 4.36, duration=1.5 * 2 * math.pi / 4.36)
    cases["short"] = (write_csv(tmp / "short.csv", "t,y", ts, ys), "fewer than two cycles")
    to = np.arange(0.0, 10.0, 0.01)
    cases["overdamped"] = (
        write_csv(tmp / "overdamped.csv", "t,y", to, 0.03 * np.exp(-2.0 * to) + 0.01 * np.exp(-0.3 * to)),
        "does not oscillate",
    )
    cases["flat"] = (write_csv(tmp / "flat.csv", "t,y", to, np.full(to.size, 0.2)), "does not oscillate")
    noise = np.random.default_rng(0).normal(0.0, 1e-3, to.size)
    cases["noise"] = (write_csv(tmp / "noise.csv", "t,y", to, noise), "oscillat")
    text = tmp / "text.csv"
    text.write_text("t,y\n0,0.1\n0.01,abc\n")
    cases["text"] = (text, "not a number")
    few = tmp / "few.csv"
    few.write_text("t,y\n0,0.1\n0.01,0.2\n")
    cases["few"] = (few, "samples")
    return cases


@pytest.mark.parametrize(
    "case",
    ["missing", "nan", "backwards", "duplicate", "short", "overdamped", "flat", "noise", "text", "few"],
)
def test_bad_decay_file_exit_2_names_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    path, phrase = _bad_decay_files(tmp_path)[case]
    code, out, err = _run(capsys, "added-mass", str(path), *RIG)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1  # one line
    assert str(path) in err
    assert phrase in err


def test_one_bad_file_among_several_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = [_good_trial(tmp_path / f"good{i}.csv", i) for i in range(3)]
    bad, _ = _bad_decay_files(tmp_path)["nan"]
    code, _, err = _run(capsys, "added-mass", str(good[0]), str(bad), str(good[1]), *RIG)
    assert code == 2
    assert str(bad) in err
    assert all(str(g) not in err for g in good)


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "nowhere.csv"
    code, _, err = _run(capsys, "added-mass", str(path), *RIG)
    assert code == 2 and str(path) in err and "cannot read" in err


def test_negative_added_mass(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _good_trial(tmp_path / "heavy.csv")
    code, _, err = _run(capsys, "added-mass", str(path), "--spring-stiffness", "120", "--mass", "50")
    assert code == 2 and str(path) in err and "m' = " in err and "< 0" in err


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--spring-stiffness", "-120"),
        ("--mass", "-4.2"),
        ("--mass", "0"),
        ("--volume", "-0.001"),
        ("--density", "nan"),
        ("--spring-stiffness", "1e300"),
        ("--mass", "1e-300"),
    ],
)
def test_bad_constants(tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str, value: str) -> None:
    path = _good_trial(tmp_path / "ok.csv")
    argv = {"--spring-stiffness": "120", "--mass": "4.2"}
    argv[option] = value
    flat = [x for kv in argv.items() for x in kv]
    code, _, err = _run(capsys, "added-mass", str(path), *flat)
    assert code == 2
    assert err.startswith(f"aquawalk identify added-mass: error: {option} = ") and "must be in [" in err


def test_bad_damping_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    v = np.linspace(-0.5, 0.5, 11)
    f = 18.6 * v + 134.4 * np.abs(v) * v
    f_nan = f.copy()
    f_nan[3] = np.nan
    cases = [
        (write_csv(tmp_path / "cols.csv", "speed,force", v, f), "missing column"),
        (write_csv(tmp_path / "nan.csv", "v,force", v, f_nan), "NaN"),
        (write_csv(tmp_path / "sign.csv", "v,force", v, -f), "no damping found"),
        (write_csv(tmp_path / "one.csv", "v,force", np.full(4, 0.3), np.full(4, 17.0)), "two distinct"),
        (write_csv(tmp_path / "rows.csv", "v,force", v[:2], f[:2]), "rows"),
    ]
    for path, phrase in cases:
        code, out, err = _run(capsys, "damping", str(path))
        assert code == 2, path
        assert str(path) in err and phrase in err, err
        assert out == ""
