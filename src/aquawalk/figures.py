"""Figures without pyplot: every plot function of aquawalk returns a :class:`matplotlib.figure.Figure`.

The figures are made with ``matplotlib.figure.Figure`` directly, never through ``matplotlib.pyplot``,
so importing aquawalk or calling a plot function neither selects a backend (no ``matplotlib.use``)
nor registers a figure with pyplot: in a notebook a returned figure shows inline like any other,
and in a script nothing is left open. :func:`save_figure` writes a figure as PNG, SVG or PDF
through the atomic writer of :mod:`aquawalk.files`.

The conventions the figures share live here: the support band drawn wherever a Uzmp or a CoP
is drawn (:func:`support_band`), legends outside the axes (:func:`legend_outside`), and axis
labels that name the quantity and its unit.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import ParameterError
from .files import write_figure

if TYPE_CHECKING:  # matplotlib is imported when a figure is made, not with this module
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: file formats of ``--figure-format``
FIGURE_FORMATS: tuple[str, ...] = ("png", "svg", "pdf")
#: resolution of PNG figures, dots per inch (a 10 in wide figure is 1500 px)
PNG_DPI = 150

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


def support_band(
    ax: Axes,
    t: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    label: str = "support region (heel to toe of the feet on the floor)",
) -> None:
    """Shade the support region ``[lower, upper]`` over ``t`` (gaps where it is undefined: NaN)."""
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    ok = np.isfinite(lo) & np.isfinite(hi)
    if not ok.any():
        return
    ax.fill_between(
        np.asarray(t, dtype=float), lo, hi, where=ok, color=COLORS["support"], lw=0, label=label, zorder=0
    )


__all__ = [
    "FIGURE_FORMATS",
    "PNG_DPI",
    "check_format",
    "legend_outside",
    "new_figure",
    "save_figure",
    "save_figures",
    "support_band",
]


def mark_fall(ax: Axes, t_s: float, reason: str | None, *, label: str = "fall") -> None:
    """A red vertical line at the time of a fall (s) with its ``fall_reason`` written beside it."""
    ax.axvline(t_s, color="red", lw=1.5, label=label)
    ax.text(t_s, 0.04, f" {reason} ", color="red", fontsize=8, transform=ax.get_xaxis_transform(), ha="right")
