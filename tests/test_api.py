"""The flat API (aquawalk.walk, recover, sweep) as a notebook uses it, in an empty folder."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from matplotlib.figure import Figure

import aquawalk
from aquawalk.experiments.plots import RECOVER_FIGURE_NAMES, WALK_FIGURE_NAMES
from aquawalk.experiments.runner import LOG_COLUMNS

#: end-to-end runs (closed loops of several seconds): left out of ``make test-fast``
pytestmark = pytest.mark.slow


@pytest.fixture
def empty_folder(tmp_path: Path) -> Path:
    cwd = Path.cwd()
    os.chdir(tmp_path)
    yield tmp_path  # type: ignore[misc]
    os.chdir(cwd)


def test_walk_in_an_empty_folder(empty_folder: Path) -> None:
    r = aquawalk.walk(duration=10)
    assert r.summary["fell"] is False
    assert r.summary["distance_m"] > 0.0
    assert r.summary["steps_taken"] >= 1
    log = r.log
    assert isinstance(log, pd.DataFrame)
    assert list(log.columns) == list(LOG_COLUMNS)
    assert len(log) == round(10 / 0.004) + 1
    assert log["x"].iloc[-1] - log["x"].iloc[0] == pytest.approx(r.summary["distance_m"])
    figures = r.figures()
    assert list(figures) == list(WALK_FIGURE_NAMES)
    assert all(isinstance(fig, Figure) and fig.axes for fig in figures.values())
    written = r.save(empty_folder / "walk")
    names = {p.name for p in written}
    assert {"summary.json", "log.csv"} | {f"{n}.png" for n in WALK_FIGURE_NAMES} <= names
    assert all(p.is_file() and p.stat().st_size > 0 for p in written)
    on_disk = pd.read_csv(empty_folder / "walk" / "log.csv")
    assert list(on_disk.columns) == list(log.columns)  # .log has the CSV's columns
    assert on_disk["x"].to_numpy() == pytest.approx(log["x"].to_numpy(), rel=1e-6)
    summary = json.loads((empty_folder / "walk" / "summary.json").read_text())
    assert summary["distance_m"] == pytest.approx(r.summary["distance_m"])
    assert summary["logs"] and summary["figures"]
    assert list(empty_folder.iterdir()) == [empty_folder / "walk"]  # nothing written elsewhere


def test_recover_in_an_empty_folder(empty_folder: Path) -> None:
    r = aquawalk.recover(duration=4, mount="boom")
    first = r.summary["disturbances"][0]  # the paper's first push, at 0 s
    assert first["uzmp_aux_ref_m"] < 0.0 and first["step_back_m"] < 0.0
    assert r.summary["reaction"] is True and r.summary["strategy"] == "paper"
    assert list(r.log.columns) == list(LOG_COLUMNS)
    assert r.log["current_x"].min() < -0.1  # the push is in the log
    assert list(r.figures()) == list(RECOVER_FIGURE_NAMES)
    written = r.save("rec", log_format="parquet", figure_format="svg")
    assert {p.name for p in written} >= {"summary.json", "log.parquet", "fig25_uzmp_aux.svg"}
    assert pd.read_parquet("rec/log.parquet").shape == r.log.shape


def test_params_as_a_dict_and_as_a_file(empty_folder: Path) -> None:
    (empty_folder / "slow.toml").write_text("[reaction]\nthreshold_mps = 0.5\n")
    by_file = aquawalk.recover("slow.toml", duration=2)
    by_dict = aquawalk.recover({"reaction": {"threshold_mps": 0.5}}, duration=2)
    # a threshold above the push: no disturbance detected, whichever way it was given
    assert by_file.summary["disturbances"] == by_dict.summary["disturbances"] == []
    assert by_file.summary["provenance"]["params_file"] == "slow.toml"
    with pytest.raises(aquawalk.ParameterError, match="threshold_mps"):
        aquawalk.recover({"reaction": {"threshold_mps": -1.0}}, duration=1)
    with pytest.raises(aquawalk.ParameterError, match="planner_model"):
        aquawalk.recover(duration=1, planner_model="nonsense")  # type: ignore[arg-type]


def test_sweep_in_one_call(empty_folder: Path) -> None:
    config = {"scenario": "pendulum", "peak_velocity_mps": [-0.1, -0.6], "duration_s": [0.5]}
    s = aquawalk.sweep(config, out="sweep", workers=1)
    assert s.summary["cases_total"] == s.summary["cases_done"] == 2
    assert len(s.log) == 2 and {"case_id", "fell", "peak_velocity_mps"} <= set(s.log.columns)
    assert isinstance(s.figures()["robustness"], Figure)
    written = s.save("copy")
    assert pd.read_parquet("copy/rows.parquet").shape == s.log.shape
    assert {p.name for p in written} == {"summary.json", "rows.parquet", "robustness.png"}


def test_the_walk_figures_draw_the_run_s_own_soles(empty_folder: Path) -> None:
    import numpy as np

    r = aquawalk.walk({"robot": {"leg": {"heel": 0.06}}}, duration=1)

    def lowest_sole_edge(fig: Figure) -> float:
        # the soles' bands (fill_between: heel to toe of each loaded foot) in the top panel
        bands = [c for c in fig.axes[0].collections if len(c.get_paths())]
        return min(float(np.min(p.vertices[:, 1])) for c in bands for p in c.get_paths())

    ankles = float(np.nanmin(r.log[["foot_1_x", "foot_2_x"]].to_numpy()))
    edge = lowest_sole_edge(r.figures()["fig20_com_uzmp_feet"])
    assert edge == pytest.approx(ankles - 0.06, abs=0.005)  # the run's heel, not the default 0.03


def test_a_quadruped_walks_and_stands_in_pushes_in_one_call(empty_folder: Path) -> None:
    """``robot="quadruped"``: the built-in quadruped's walk (its gait a keyword) and its pushes
    turned toward a heading, with the same summary, log, figures and save as the biped's."""
    from aquawalk.quadruped.walk import COLUMNS, LOG_PERIOD_S

    w = aquawalk.walk(robot="quadruped", gait="trot", duration=2.0)
    assert w.summary["robot"] == "quadruped" and w.summary["gait"] == "trot" and not w.summary["fell"]
    assert list(w.log.columns) == list(COLUMNS)
    assert len(w.log) == pytest.approx(2.0 / LOG_PERIOD_S, abs=2)
    assert w.log["x"].iloc[-1] > w.log["x"].iloc[0] + 0.05  # it walked forward
    assert all(isinstance(f, Figure) for f in w.figures().values()) and "top_view" in w.figures()
    paths = w.save("walk")
    assert {p.name for p in paths} == {"summary.json", "log.csv", "top_view.png"}
    back = pd.read_csv("walk/log.csv")
    assert list(back.columns) == list(COLUMNS)
    assert back["x"].to_numpy() == pytest.approx(w.log["x"].to_numpy(), abs=1e-9)
    assert json.loads(Path("walk/summary.json").read_text())["distance_m"] == w.summary["distance_m"]
    r = aquawalk.recover(robot="quadruped", duration=2.0, push_heading_deg=90.0)
    (push,) = r.summary["disturbances"]
    assert push["heading_deg"] == pytest.approx(90.0)
    assert r.log["current_y"].max() > 0.1 and r.log["current_x"].abs().max() < 1e-9
    assert {"top_view", "recover"} <= set(r.figures())


def test_your_own_mjcf_walks_in_one_call(empty_folder: Path) -> None:
    from test_user_walk import robot_xml

    Path("mine.xml").write_text(robot_xml(), encoding="utf-8")
    w = aquawalk.walk(robot="mine.xml", duration=1.0)
    assert w.summary["robot"] == "mine.xml" and not w.summary["fell"]


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: aquawalk.walk(robot="quadruped", steps=3), "steps"),
        (lambda: aquawalk.walk(robot="quadruped", thrust=True), "thrust"),
        (lambda: aquawalk.walk(robot="quadruped", method="preview"), "method"),
        (lambda: aquawalk.walk(robot="quadruped", speed=5.0), "speed"),
        (lambda: aquawalk.recover(robot="quadruped", strategy="capture"), "strategy"),
        (lambda: aquawalk.recover(robot="quadruped", reaction=False), "reaction"),
        (lambda: aquawalk.walk(gait="trot"), "gait"),
        (lambda: aquawalk.recover(push_heading_deg=90.0), "push_heading_deg"),
        (lambda: aquawalk.walk(robot="no_such_robot.xml"), "robot"),
        (lambda: aquawalk.recover(robot="quadruped", push_heading_deg=float("inf")), "push_heading_deg"),
        (lambda: aquawalk.recover(robot="quadruped", push_heading_deg="east"), "push_heading_deg"),
    ],
)
def test_options_of_the_other_robot_are_refused_by_name(call: Any, name: str) -> None:
    with pytest.raises(aquawalk.ParameterError) as info:
        call()
    assert info.value.name == name


@pytest.mark.parametrize("robot", [None, "quadruped"])
@pytest.mark.parametrize("duration", [0.0, -1.0, float("nan"), 1e9, "ten"])
def test_a_duration_out_of_range_is_refused_by_name(robot: str | None, duration: Any) -> None:
    """As ``--duration`` is: in (0, 3600] s (1e9 s of simulation ran until killed before)."""
    for call in (aquawalk.walk, aquawalk.recover):
        with pytest.raises(aquawalk.ParameterError) as info:
            call(robot=robot, duration=duration)
        assert info.value.name == "duration" and "3600" in str(info.value)
