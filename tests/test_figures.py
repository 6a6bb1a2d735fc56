"""Figures are made without pyplot: importing aquawalk never changes the user's backend; a long
series is drawn from an envelope that keeps every extreme of every pixel column."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aquawalk.errors import ParameterError
from aquawalk.figures import check_format, columns, envelope, new_figure, save_figure, support_band, trace

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

_CHECK = """
import importlib, pkgutil, sys
import matplotlib
matplotlib.use("svg")
import aquawalk
for m in pkgutil.walk_packages(aquawalk.__path__, "aquawalk."):
    if m.name.endswith("__main__"):
        continue
    importlib.import_module(m.name)
from aquawalk.analysis import plot_analysis
from aquawalk.params import Params

fig = plot_analysis(Params())
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, type(fig).__name__)
"""


def test_importing_everything_and_plotting_keeps_the_backend() -> None:
    out = subprocess.run([sys.executable, "-c", _CHECK], capture_output=True, text=True, check=True)
    backend, pyplot_loaded, kind = out.stdout.split()
    assert backend == "svg"
    assert pyplot_loaded == "False"
    assert kind == "Figure"


@pytest.mark.parametrize("fmt, magic", [("png", b"\x89PNG"), ("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_save_figure_writes_the_format_asked_for(tmp_path: Path, fmt: str, magic: bytes) -> None:
    fig = new_figure(4, 3)
    ax = fig.subplots()
    t = np.linspace(0, 1, 11)
    support_band(ax, t, t - 0.1, t + 0.1)
    path = save_figure(fig, tmp_path / "f", fmt)
    assert path == tmp_path / f"f.{fmt}"
    assert path.read_bytes().startswith(magic)


def test_unknown_figure_format_is_refused_by_name() -> None:
    with pytest.raises(ParameterError, match="--figure-format"):
        check_format("jpeg")


def _slices(n: int, n_columns: int) -> list[range]:
    """Consecutive slices of at most ceil(n / n_columns) samples (recomputed here independently)."""
    width = -(-n // n_columns)
    return [range(a, min(a + width, n)) for a in range(0, n, width)]


def test_envelope_keeps_each_slices_first_last_extremes_and_gaps() -> None:
    rng = np.random.default_rng(5)
    n, n_columns = 10_007, 300
    x = np.arange(n) * 0.004
    y = np.cumsum(rng.normal(size=n))
    y[rng.integers(0, n, 20)] += rng.normal(size=20) * 50  # one-sample spikes
    y[5000:5003] = np.nan  # a gap inside a slice
    y[-40:] = np.nan  # a gap at the end
    xe, ye = envelope(x, y, n_columns)
    assert xe.size <= 5 * n_columns < n
    assert np.all(np.diff(xe) > 0)  # samples of the series, in their order
    kept = np.searchsorted(x, xe)
    np.testing.assert_array_equal(x[kept], xe)
    np.testing.assert_array_equal(y[kept], ye)
    kept_set = set(kept.tolist())
    for sl in _slices(n, n_columns):
        part = y[sl.start : sl.stop]
        mine = [k for k in sl if k in kept_set]
        assert sl.start in mine and sl.stop - 1 in mine
        if np.isfinite(part).any():
            assert np.nanmin(y[mine]) == np.nanmin(part) and np.nanmax(y[mine]) == np.nanmax(part)
        if np.isnan(part).any():
            assert np.isnan(y[mine]).any()  # the line is broken where the series is
    assert np.nanmax(ye) == np.nanmax(y) and np.nanmin(ye) == np.nanmin(y)


def test_a_short_series_is_drawn_as_it_is() -> None:
    fig = new_figure(4, 3)
    ax = fig.subplots()
    n = 4 * columns(ax)
    y = np.sin(np.arange(n) * 0.01)
    (line,) = trace(ax, np.arange(n), y)
    np.testing.assert_array_equal(line.get_ydata(), y)
    (long_line,) = trace(ax, np.arange(n + 1), np.append(y, 0.0))
    assert len(long_line.get_ydata()) < n


def test_a_long_support_band_covers_each_slices_span() -> None:
    fig = new_figure(4, 3)
    ax = fig.subplots()
    n_columns = columns(ax)
    n = 20 * n_columns
    t = np.arange(n) * 0.004
    lo = np.sin(t) - 0.1 * (np.arange(n) % 7 == 0)
    hi = lo + 0.2 + 0.3 * (np.arange(n) % 11 == 0)
    lo[1000:3000], hi[1000:3000] = np.nan, np.nan  # undefined over whole slices
    support_band(ax, t, lo, hi)
    (band,) = ax.collections
    verts = np.concatenate([p.vertices for p in band.get_paths()])
    assert len(verts) < n
    for sl in _slices(n, n_columns):
        a, b = sl.start, sl.stop - 1
        inside = (verts[:, 0] >= t[a]) & (verts[:, 0] <= t[b])
        part_lo, part_hi = lo[a : b + 1], hi[a : b + 1]
        if np.isfinite(part_lo).any():
            assert verts[inside, 1].min() <= np.nanmin(part_lo) and verts[inside, 1].max() >= np.nanmax(
                part_hi
            )
        elif a > 1000 and b < 3000:
            assert not inside.any()  # a gap stays a gap
