"""Figures of a quadruped run: the top view (docs/quadruped.md, The run's outputs)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from .design import LEGS
from .gait import GaitPlan

FloatArray = NDArray[np.float64]

LEG_COLOURS = {"fl": "tab:blue", "fr": "tab:orange", "hl": "tab:green", "hr": "tab:red"}


def top_view_figure(log: dict[str, FloatArray], plan: GaitPlan, *, polygons_every_s: float = 1.0) -> Any:
    """Top view (world x, y, m): the footholds of the plan and where each foot touched down, the
    support polygon of the feet in contact every ``polygons_every_s``, the CoM and its plan, the
    Uzmp (Eq 8, true motion) and its reference; the current as arrows when there is one."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 5.5), layout="constrained")
    t = log["t"]
    end = float(t[-1]) if t.size else 0.0
    every = max(1, round(polygons_every_s / float(np.median(np.diff(t))))) if t.size > 1 else 1
    first = True
    for r in range(0, t.size, every):
        pts = np.array(
            [[log[f"{k}_foot_x"][r], log[f"{k}_foot_y"][r]] for k in LEGS if log[f"{k}_contact"][r] > 0.0]
        )
        if len(pts) < 2:
            continue
        try:
            ring = pts[ConvexHull(pts).vertices] if len(pts) >= 3 else pts
        except QhullError:
            ring = pts
        ring = np.vstack([ring, ring[:1]])
        ax.plot(
            ring[:, 0],
            ring[:, 1],
            color="0.6",
            lw=0.8,
            label="support polygon (feet in contact)" if first else None,
        )
        first = False
    for i, k in enumerate(LEGS):
        ends = np.array([s.end for s in plan.swings[i] if s.t_land <= end]).reshape(-1, 2)
        ax.plot(ends[:, 0], ends[:, 1], "x", color=LEG_COLOURS[k], ms=6, label=f"{k} footholds (plan)")
    ax.plot(log["com_x_ref"], log["com_y_ref"], color="k", lw=1.0, ls="--", label="CoM plan")
    ax.plot(log["com_x"], log["com_y"], color="k", lw=1.6, label="CoM")
    ax.plot(log["uzmp_x_ref"], log["uzmp_y_ref"], color="tab:purple", lw=0.8, ls="--", label="Uzmp reference")
    ax.plot(
        log["uzmp_x_true"],
        log["uzmp_y_true"],
        color="tab:purple",
        lw=0.6,
        alpha=0.7,
        label="Uzmp (Eq 8, true motion)",
    )
    cx, cy = log["current_x"], log["current_y"]
    speed = np.hypot(cx, cy)
    ax.set_aspect("equal", adjustable="datalim")
    if t.size and float(np.max(speed)) > 0.0:
        r = int(np.argmax(speed))
        ax.apply_aspect()  # the limits the equal aspect gives, for arrows that can be seen
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        scale = 0.3 * min(x1 - x0, y1 - y0) / float(speed[r])
        for fx in np.linspace(x0, x1, 5)[1:-1]:
            ax.annotate(
                "", xy=(fx + scale * 0.5 * cx[r], y0 + 0.1 * (y1 - y0) + scale * 0.5 * cy[r]),
                xytext=(fx, y0 + 0.1 * (y1 - y0)), arrowprops={"arrowstyle": "->", "color": "tab:cyan"},
            )  # fmt: skip
        heading = math.degrees(math.atan2(cy[r], cx[r]))
        ax.plot([], [], color="tab:cyan", label=f"current {speed[r]:.2f} m/s toward {heading:.0f} deg")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"quadruped {plan.gait}: top view, {end:.1f} s")
    ax.legend(loc="upper left", fontsize=7, ncols=2)
    ax.grid(True, lw=0.3)
    return fig


def quadruped_figures(log: dict[str, FloatArray], plan: GaitPlan) -> dict[str, Any]:
    """The figures of a quadruped walk by file stem."""
    return {"top_view": top_view_figure(log, plan)}
