"""The summary's verdicts, the doc links of the page and the figures' soles: each loaded sole its own
band on the sole itself, and the captions' shares computed from the log."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from aquawalk.cli.demo_experiments import soles_caption
from aquawalk.experiments.mounts import draw_soles, on_soles_fraction, sole_spans
from aquawalk.experiments.runner import RunLog
from aquawalk.experiments.video import frame_banner, overlay, particle_offsets
from aquawalk.figures import new_figure
from aquawalk.params import Params
from aquawalk.report import VERDICTS, Report, numeric_verdict


def test_numeric_verdict_says_how_far() -> None:
    assert numeric_verdict(0.0195, 0.02, 0.1, "m/s")[0] == "reproduced"
    verdict, why = numeric_verdict(-0.179, -0.05, 0.1, "m")
    assert verdict == "differs" and "258 % off" in why
    assert numeric_verdict(None, 4.0, 0.1)[0] == "differs"


def test_summary_rows_carry_a_verdict_and_a_doc_link_that_resolves(tmp_path: Path) -> None:
    report = Report(tmp_path, "t")
    s = report.section("Walk", intro="See docs/physics.md for the arithmetic.")
    report.add_summary(
        "speed",
        0.0195,
        0.02,
        "m/s",
        "close",
        section=s,
        verdict="reproduced",
        doc="docs/control.md",
        doc_section="Results with the defaults",
    )
    report.add_summary("boom", "no: held by the boom (up to 5.77 N m)", "no", verdict="held by the boom")
    with pytest.raises(ValueError, match="verdict"):
        report.add_summary("x", 1.0, verdict="fine")
    page = report.write().read_text(encoding="utf-8")
    assert "<th>verdict</th>" in page
    assert "verdict-reproduced'>reproduced<" in page and "verdict-held-by-the-boom'>held by the boom<" in page
    hrefs = re.findall(r"href='(docs/[^']+)'", page)
    assert set(hrefs) == {"docs/control.md", "docs/physics.md"}
    for h in hrefs:  # copies beside the page, the same text as the repository's
        assert (tmp_path / h).read_text(encoding="utf-8") == (Path(__file__).parents[1] / h).read_text(
            encoding="utf-8"
        )
    assert "Results with the defaults" in page


def _soles_log(params: Params) -> RunLog:
    """Ten samples: foot 1 loaded throughout at x = 0, foot 2 loaded for the last five at x = 0.3;
    the Uzmp on sole 1 for three samples, between the feet for the rest."""
    n = 10
    t = np.arange(n) * 0.1
    cols = {
        "t": t,
        "foot_1_x": np.zeros(n),
        "foot_2_x": np.full(n, 0.3),
        "touch_1_heel": np.full(n, 20.0),
        "touch_1_toe": np.full(n, 20.0),
        "touch_2_heel": np.where(t >= 0.5, 20.0, 0.0),
        "touch_2_toe": np.where(t >= 0.5, 20.0, 0.0),
        "uzmp_true": np.where(t < 0.3, 0.0, 0.15),
        "cop_x": np.where(t < 0.5, 0.0, 0.3),
        # the span of the loaded points: from sole 1's heel to sole 2's toe once both are loaded
        "support_true_lower": np.full(n, -params.robot.leg.heel),
        "support_true_upper": np.where(t >= 0.5, 0.3 + params.robot.leg.toe, params.robot.leg.toe),
    }
    return RunLog(tuple(cols), np.column_stack(list(cols.values())))


def test_each_loaded_sole_is_its_own_band_on_the_sole() -> None:
    params = Params()
    leg = params.robot.leg
    assert 0.15 > leg.toe and 0.3 - leg.heel > 0.15  # the Uzmp of the log lies between the soles
    log = _soles_log(params)
    fig = new_figure(6, 3)
    ax = fig.subplots()
    draw_soles(ax, log, params)
    bands = {c.get_label(): c for c in ax.collections}
    assert set(bands) == {f"sole of foot {k} in contact (heel to toe)" for k in (1, 2)}
    for k, ankle in ((1, 0.0), (2, 0.3)):
        verts = np.concatenate(
            [p.vertices for p in bands[f"sole of foot {k} in contact (heel to toe)"].get_paths()]
        )
        assert verts[:, 1].min() == pytest.approx(ankle - leg.heel)
        assert verts[:, 1].max() == pytest.approx(ankle + leg.toe)
        if k == 2:  # drawn only where foot 2 is loaded
            assert verts[:, 0].min() == pytest.approx(0.5)
    ((lo2, _),) = sole_spans(log, params)[1:]
    assert np.isnan(lo2[:5]).all()


def test_caption_shares_come_from_the_log() -> None:
    params = Params()
    log = _soles_log(params)
    assert on_soles_fraction(log, params, "uzmp_true") == pytest.approx(0.3)
    assert on_soles_fraction(log, params, "cop_x") == pytest.approx(1.0)
    text = soles_caption(log, params)
    # on a sole 3 of 10 samples; inside the loaded points' span 8 of 10 (between the feet counts there)
    assert "lies on a loaded sole 30 % of the time, the measured CoP 100 %" in text
    assert "the Uzmp is inside 80 % of the time" in text


def test_video_banners_mark_a_push_and_a_fall() -> None:
    assert frame_banner(1.0, 0.0, None) is None
    push = frame_banner(1.0, -0.15, None)
    assert push is not None and push[0] == "PUSH: current -0.150 m/s"
    fall = frame_banner(7.83, -0.15, ("tipped", 7.83))
    assert fall is not None and fall[0] == "FELL at t = 7.83 s: tipped"
    assert frame_banner(7.0, 0.0, ("tipped", 7.83)) is None
    # the particles move with the current: 0.1 m/s for 2 s carries them 0.2 m
    t = np.linspace(0.0, 2.0, 201)
    assert particle_offsets(t, np.full(t.size, 0.1))[-1] == pytest.approx(0.2)
    assert VERDICTS[:2] == ("reproduced", "differs")


def test_the_current_arrow_never_crosses_its_label() -> None:
    frame = np.full((544, 960, 3), 90, np.uint8)
    lines = ["boom mount", "t = 1.00 s", "current v_x = -0.200 m/s", "steps: 0"]
    still = np.asarray(overlay(frame, lines, 0.0, None))
    label = still[4 * 28 : 5 * 28 + 10, :60]  # the "flow" label (it ends near x = 55 px)
    for v in (-1.0, -0.2, 0.2, 1.0):
        drawn = np.asarray(overlay(frame, lines, v, None))
        assert np.array_equal(drawn[4 * 28 : 5 * 28 + 10, :60], label)
        assert not np.array_equal(drawn, still)  # the arrow is drawn somewhere else
