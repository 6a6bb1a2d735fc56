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
    """Top view (world x, y, m): the footholds as committed (the gait's, moved at lift-off by the
    capture steps) and where each foot touched down, the support polygon of the feet in contact
    every ``polygons_every_s``, the CoM and its plan, the Uzmp (Eq 8, true motion) and its
    reference; the current as arrows when there is one."""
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
        ax.plot(
            ends[:, 0], ends[:, 1], "x", color=LEG_COLOURS[k], ms=6, label=f"{k} footholds (as committed)"
        )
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


def recover_figure(log: dict[str, FloatArray], disturbances: list[dict[str, Any]]) -> Any:
    """A standing recovery against time: the flow at the trunk, the CoM from where it stood at the
    start, the Uzmp of the true motion (Eq 8) from its reference, each in x and y; every push
    shaded from its start to its end, its recovery marked."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True, layout="constrained")
    t = log["t"]
    panels = (
        ("flow (m/s)", log["current_x"], log["current_y"]),
        ("CoM from its start (m)", log["com_x"] - log["com_x"][:1], log["com_y"] - log["com_y"][:1]),
        (
            "Uzmp (true) - reference (m)",
            log["uzmp_x_true"] - log["uzmp_x_ref"],
            log["uzmp_y_true"] - log["uzmp_y_ref"],
        ),
    )
    for ax, (label, x, y) in zip(axes, panels, strict=True):
        ax.plot(t, x, color="tab:blue", lw=1.0, label="x")
        ax.plot(t, y, color="tab:orange", lw=1.0, label="y")
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
    for n, d in enumerate(disturbances):
        for ax in axes:
            ax.axvspan(
                d["t_start_s"], d["t_end_s"], color="tab:cyan", alpha=0.15, label="push" if n == 0 else None
            )
            if d["recovered_at_s"] is not None:
                ax.axvline(
                    d["recovered_at_s"],
                    color="tab:green",
                    ls="--",
                    lw=1.0,
                    label="recovered" if n == 0 else None,
                )
    axes[0].legend(loc="upper right", fontsize=7, ncols=4)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("quadruped standing in pushes of water: flow, CoM, Uzmp")
    return fig


def quadruped_recover_figures(
    log: dict[str, FloatArray], plan: GaitPlan, disturbances: list[dict[str, Any]]
) -> dict[str, Any]:
    """The figures of a quadruped recovery by file stem."""
    return {"top_view": top_view_figure(log, plan), "recover": recover_figure(log, disturbances)}
