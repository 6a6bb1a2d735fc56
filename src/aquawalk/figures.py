"""Figures without pyplot: every plot function of aquawalk returns a :class:`matplotlib.figure.Figure`.

The figures are made with ``matplotlib.figure.Figure`` directly, never through ``matplotlib.pyplot``,
so importing aquawalk or calling a plot function neither selects a backend (no ``matplotlib.use``)
nor registers a figure with pyplot: in a notebook a returned figure shows inline like any other,
and in a script nothing is left open. :func:`save_figure` writes a figure as PNG, SVG or PDF
through the atomic writer of :mod:`aquawalk.files`.

The conventions the figures share live here: the support band drawn wherever a Uzmp or a CoP
is drawn (:func:`support_band`), legends outside the axes (:func:`legend_outside`), and axis
labels that name the quantity and its unit.

A long series is drawn from its envelope (:func:`envelope`, :func:`trace`): in each slice of the
samples as wide as a pixel column of the PNG at most, its first, smallest, largest and last
sample, so that the line covers in every column the span the line through every sample covers:
no spike or extreme is hidden, and a figure's memory and drawing time do not grow with the run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ParameterError
from .files import write_figure

FloatArray = NDArray[np.float64]

if TYPE_CHECKING:  # matplotlib is imported when a figure is made, not with this module
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: file formats of ``--figure-format``
FIGURE_FORMATS: tuple[str, ...] = ("png", "svg", "pdf")
#: resolution of PNG figures, dots per inch (a 10 in wide figure is 1500 px)
PNG_DPI = 150

#: samples per slice of a series drawn from its envelope are at most those of one pixel column
#: of the PNG divided by this (the slices are this many times finer than the figure's pixels)
ENVELOPE_OVERSAMPLING = 1

#: colours shared by the figures (matplotlib's tab10)
COLORS = {
    "com": "C3",
    "com_ref": "k",
    "uzmp": "C4",
    "uzmp_ref": "C2",
    "foot_1": "C0",
    "foot_2": "C1",
    "paper": "C3",
    "support": "0.82",
}

#: the band of each foot's sole in contact (light tints of its colour), by foot number
SOLE_COLORS = {1: "#a9cde8", 2: "#f9c99a"}


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure of ``width_in`` x ``height_in`` inches with constrained layout (room for outside legends)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), layout="constrained")


def check_format(fmt: str) -> str:
    """``fmt`` lower-cased, or a :class:`ParameterError` naming ``--figure-format``."""
    f = fmt.lower().lstrip(".")
    if f not in FIGURE_FORMATS:
        raise ParameterError("--figure-format", fmt, f"must be one of {', '.join(FIGURE_FORMATS)}")
    return f


def save_figure(fig: Figure, path: str | Path, fmt: str | None = None) -> Path:
    """Write ``fig`` to ``path`` with the suffix of ``fmt`` (default: ``path``'s suffix, else PNG).

    PNG is rendered by the Agg canvas at :data:`PNG_DPI`; SVG and PDF by their vector back-ends.
    Returns the path written.
    """
    p = Path(path)
    f = check_format(fmt or p.suffix or "png")
    p = p.with_suffix(f".{f}")
    if f == "png":
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
    return write_figure(fig, p, dpi=PNG_DPI)


def save_figures(figures: Mapping[str, Figure], out_dir: str | Path, fmt: str = "png") -> dict[str, Path]:
    """Save each ``name: figure`` as ``out_dir/name.<fmt>``; returns ``name: path``."""
    out = Path(out_dir)
    return {name: save_figure(fig, out / name, fmt) for name, fig in figures.items()}


def legend_outside(ax: Axes, **kwargs: Any) -> None:
    """The legend of ``ax`` to the right of its axes, where it covers no data."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    opts: dict[str, Any] = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0}
    opts["fontsize"] = 8
    opts.update(kwargs)
    ax.legend(handles, labels, **opts)


def columns(ax: Axes) -> int:
    """Slices a long series drawn in ``ax`` is reduced to: the figure's width in PNG pixels (at
    :data:`PNG_DPI`, wider than the axes) times :data:`ENVELOPE_OVERSAMPLING`."""
    fig: Any = ax.figure
    while not hasattr(fig, "get_figwidth"):  # a SubFigure: its figure's width
        fig = fig.figure
    width_in = float(fig.get_figwidth())
    return max(1, math.ceil(width_in * PNG_DPI * ENVELOPE_OVERSAMPLING))


def _slices(n: int, n_columns: int) -> tuple[int, int]:
    """``(width, count)``: slices of ``width`` consecutive samples (the last one shorter)."""
    width = -(-n // n_columns)
    return width, -(-n // width)


def envelope(x: ArrayLike, y: ArrayLike, n_columns: int) -> tuple[FloatArray, FloatArray]:
    """The samples of ``y(x)`` a line needs to look, ``n_columns`` columns wide, as the line through
    every sample: ``x`` and ``y`` themselves when there are at most ``4 n_columns`` samples, else,
    in each of at most ``n_columns`` slices of consecutive samples, the first, the smallest, the
    largest and the last (M4 aggregation, in their order), and the first NaN of a slice that has one
    (so that a gap stays a gap). Every extreme of ``y`` is among them: the plot does not lie about
    a spike, it only leaves out the samples a column of pixels cannot show apart.
    """
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = ys.size
    if n <= 4 * n_columns:
        return xs, ys
    width, count = _slices(n, n_columns)
    pad = np.full(width * count, np.nan)
    pad[:n] = ys
    rows = pad.reshape(count, width)
    nan = np.isnan(rows)
    lo = np.where(nan, np.inf, rows).argmin(axis=1)
    hi = np.where(nan, -np.inf, rows).argmax(axis=1)
    first_nan = np.where(nan.any(axis=1), nan.argmax(axis=1), 0)
    base = np.arange(count) * width
    last = np.minimum(base + width, n) - 1
    idx = np.unique(np.concatenate([base, base + lo, base + hi, base + first_nan, last]))
    idx = idx[idx < n]
    return xs[idx], ys[idx]


def trace(ax: Axes, x: ArrayLike, y: ArrayLike, **kwargs: Any) -> Any:
    """``ax.plot(x, y, **kwargs)`` through :func:`envelope` (the line of every sample, as drawn)."""
    return ax.plot(*envelope(x, y, columns(ax)), **kwargs)


def support_band(
    ax: Axes,
    t: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    label: str = "support region (heel to toe of the feet on the floor)",
    *,
    color: str | None = None,
) -> None:
    """Shade the support region ``[lower, upper]`` over ``t`` (gaps where it is undefined: NaN).

    A long series is shaded slice by slice (as :func:`envelope`): over each slice, from its first
    to its last time, between the lowest ``lower`` and the highest ``upper`` in it; a slice where
    the support is undefined throughout is a gap.
    """
    ts = np.asarray(t, dtype=float)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    ok = np.isfinite(lo) & np.isfinite(hi)
    if not ok.any():
        return
    n, n_columns = ts.size, columns(ax)
    if n > 4 * n_columns:
        width, count = _slices(n, n_columns)
        starts = np.arange(count) * width
        ends = np.minimum(starts + width, n) - 1
        with np.errstate(invalid="ignore"):
            lo_s = np.fmin.reduceat(np.where(ok, lo, np.nan), starts)
            hi_s = np.fmax.reduceat(np.where(ok, hi, np.nan), starts)
        ts = np.column_stack([ts[starts], ts[ends]]).ravel()
        lo, hi = np.repeat(lo_s, 2), np.repeat(hi_s, 2)
        ok = np.isfinite(lo) & np.isfinite(hi)
    ax.fill_between(
        ts, lo, hi, where=ok, color=color or COLORS["support"], lw=0, label=label, zorder=0, alpha=0.85
    )


__all__ = [
    "FIGURE_FORMATS",
    "PNG_DPI",
    "SOLE_COLORS",
    "check_format",
    "columns",
    "envelope",
    "legend_outside",
    "new_figure",
    "save_figure",
    "save_figures",
    "support_band",
    "trace",
]


def mark_fall(ax: Axes, t_s: float, reason: str | None, *, label: str = "fall") -> None:
    """A red vertical line at the time of a fall (s) with its ``fall_reason`` written beside it."""
    ax.axvline(t_s, color="red", lw=1.5, label=label)
    ax.text(t_s, 0.04, f" {reason} ", color="red", fontsize=8, transform=ax.get_xaxis_transform(), ha="right")
