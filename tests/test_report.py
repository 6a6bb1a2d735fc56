"""The report page's structure, without a browser: sections in one call, figures in any format,
numbers as a reader wants them."""

from __future__ import annotations

from pathlib import Path

import pytest

from aquawalk.figures import new_figure
from aquawalk.report import Report
from aquawalk.report.html import format_value


def _figure() -> object:
    fig = new_figure(3, 2)
    fig.subplots().plot([0, 1], [0, 1])
    return fig


@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_a_section_with_a_figure_in_each_format(tmp_path: Path, fmt: str) -> None:
    report = Report(tmp_path, "t", figure_format=fmt)
    s = report.section("Boom vs free", intro="why")
    s.outcome("what happened")
    rel = s.figure(_figure(), "boom/fig", "a caption", look_for="a thing")  # type: ignore[arg-type]
    page = report.write().read_text(encoding="utf-8")
    shown = "svg" if fmt == "svg" else "png"  # a PDF is linked, a PNG beside it is shown
    assert rel == f"boom/fig.{shown}"
    assert (tmp_path / rel).is_file()
    assert f"src='boom/fig.{shown}'" in page
    if fmt == "pdf":
        assert (tmp_path / "boom/fig.pdf").read_bytes().startswith(b"%PDF")
        assert "href='boom/fig.pdf'" in page
    assert "id='boom-vs-free'" in page and "href='#boom-vs-free'" in page
    assert "What to look for:" in page and "what happened" in page


def test_sections_with_one_title_get_distinct_anchors(tmp_path: Path) -> None:
    report = Report(tmp_path, "t")
    a, b = report.section("Thrusters"), report.section("Thrusters")
    assert a.anchor != b.anchor


def test_values_for_a_reader() -> None:
    assert format_value(53.99999999996485) == "54"
    assert format_value(None) == "—"
    assert format_value(float("nan")) == "—"
    assert format_value(True) == "yes"
    assert format_value(-0.1791) == "−0.179"
    assert format_value(0.016734) == "0.0167"
