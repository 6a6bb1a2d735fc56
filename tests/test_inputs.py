"""CSV inputs at scale and in odd shapes: one line naming the file and the problem, exit 2."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from _identify_synth import decay_signal
from aquawalk.cli.main import main

RIG = ["--spring-stiffness", "120", "--mass", "4.2"]


def _decay_text(scale: float = 1.0, bom: bool = False) -> str:
    rng = np.random.default_rng(0)
    t, y = decay_signal(0.0339, 4.36, phase=0.3, offset=0.1, noise=2e-4, rng=rng)
    body = "".join(f"{a:.6f},{scale * b:.9g}\n" for a, b in zip(t, y, strict=True))
    return ("\ufeff" if bom else "") + "t,y\n" + body


def _damping_text(bom: bool = False) -> str:
    v = np.linspace(-0.4, 0.4, 21)
    f = 18.6 * v + 134.4 * np.abs(v) * v
    return (
        ("\ufeff" if bom else "")
        + "v,force\n"
        + "".join(f"{a:.6g},{b:.6g}\n" for a, b in zip(v, f, strict=True))
    )


def _flow_text(peak: float, t_end: float = 6.0, bom: bool = False) -> str:
    t = np.arange(0.0, t_end, 0.05)
    v = np.where((t > 1.0) & (t < 2.5), peak, 0.0)
    return (
        ("\ufeff" if bom else "") + "t,v\n" + "".join(f"{a:.3f},{b:g}\n" for a, b in zip(t, v, strict=True))
    )


def _one_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    _, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_a_utf8_bom_is_accepted_by_every_csv_reader(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    decay = tmp_path / "decay.csv"
    decay.write_text(_decay_text(bom=True), encoding="utf-8")
    damping = tmp_path / "damping.csv"
    damping.write_text(_damping_text(bom=True), encoding="utf-8")
    flow = tmp_path / "flow.csv"
    flow.write_text(_flow_text(-0.15, bom=True), encoding="utf-8")
    assert main(["identify", "added-mass", str(decay), *RIG, "--json"]) == 0
    assert main(["identify", "damping", str(damping), "--json"]) == 0
    assert main(["plan", "--fluid-velocity-csv", str(flow), "--out", str(tmp_path / "p"), "--json"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("name", "content", "argv", "phrase"),
    [
        ("big_field.csv", "v,force\n0," + "1" * 200_000 + "\n", ["identify", "damping"], "field larger than"),
        ("dup.csv", "v,force,v\n0,0,0\n0.1,2,0\n0.2,5,0\n", ["identify", "damping"], "'v' appears twice"),
        ("huge.csv", None, ["identify", "added-mass", *RIG], "is out of range (|y| <= 100 m)"),
        ("empty.csv", "", ["identify", "damping"], "empty file"),
        (
            "text.csv",
            "v,force\n0,0\n0.1,abc\n0.2,3\n",
            ["identify", "damping"],
            "column force, line 3: 'abc'",
        ),
        ("span.csv", "t,v\n0,0\n1e9,0\n", ["plan", "--fluid-velocity-csv"], "|t| <= 1e+07 s"),
        (
            "day.csv",
            "t,v\n0,0\n100000,0\n",
            ["plan", "--fluid-velocity-csv"],
            "spans 100000 s; at most 86400",
        ),
        ("flow.csv", None, ["plan", "--fluid-velocity-csv"], "-50 m/s is out of range (|v| <= 5 m/s)"),
        (
            "ref.csv",
            "t,uzmp_ref\n0,0\n0.01,1e300\n",
            ["plan", "--zmp-ref"],
            "is out of range (|uzmp_ref| <= 1000 m)",
        ),
    ],
)
def test_bad_csv_inputs_are_one_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    name: str,
    content: str | None,
    argv: list[str],
    phrase: str,
) -> None:
    path = tmp_path / name
    if name == "huge.csv":
        content = _decay_text(scale=1e298)
    elif name == "flow.csv":
        content = _flow_text(-50.0)
    assert content is not None
    path.write_text(content, encoding="utf-8")
    extra = ["--out", str(tmp_path / "o")] if argv[0] == "plan" else []
    if argv[0] == "identify" and argv[1] == "added-mass":
        line = _one_error(capsys, [*argv[:2], str(path), *argv[2:]])
    else:
        line = _one_error(capsys, [*argv, str(path), *extra])
    assert str(path) in line and phrase in line, line
    assert not (tmp_path / "o" / "plan.csv").exists()


def test_row_limit_of_identification_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import aquawalk.identify.io as io

    monkeypatch.setattr(io, "MAX_ROWS", 10)
    path = tmp_path / "long.csv"
    path.write_text(_damping_text())  # 21 rows
    line = _one_error(capsys, ["identify", "damping", str(path)])
    assert "more than 10 data rows" in line


def test_the_documented_row_limit() -> None:
    import aquawalk.identify.io as io
    import aquawalk.planning.series as series

    assert io.MAX_ROWS == 1_000_000
    assert series.MAX_SPAN_S == 86_400.0


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_non_regular_files_are_refused_by_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str
) -> None:
    if kind == "fifo":
        path = tmp_path / "pipe.csv"
        os.mkfifo(path)
    elif kind == "device":
        path = Path("/dev/zero")
    else:
        path = tmp_path
    for argv in (
        ["identify", "damping", str(path)],
        ["plan", "--zmp-ref", str(path), "--out", str(tmp_path / "o")],
    ):
        line = _one_error(capsys, argv)
        assert str(path) in line and ("not a regular file" in line or "is a folder" in line), line


@pytest.mark.parametrize(
    "argv",
    [
        ["walk", "--duration", "1"],
        ["plan"],
        ["model"],
        ["identify", "rig", "--trials", "1"],
        ["sweep", "--config", "examples/sweep.toml"],
    ],
)
def test_an_empty_out_is_refused(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    line = _one_error(capsys, [*argv, "--out", ""])
    assert "--out" in line and "must name a folder" in line


def test_an_argparse_error_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert _one_error(capsys, ["walk", "--duration", "x", "--out", "o"]) == (
        "aquawalk walk: error: argument --duration: invalid float value: 'x'"
    )
    assert _one_error(capsys, ["nonsense"]).startswith("aquawalk: error: argument COMMAND: invalid choice")
