"""Figures of the experiments, with the content of the paper's Figs 20-22 and 24-27."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..hydro import UnderwaterPendulum
from ..params import Params
from ..robot import ACTUATOR_NAMES
from .runner import RunLog


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    _plt().close(fig)
    return path


def plot_com_feet(log: RunLog, path: Path, title: str) -> Path:
    """CoM, Uzmp and feet along x, feet height (Fig 20 / Fig 26)."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True, height_ratios=(2, 1))
    t = log["t"]
    ax1.plot(t, log["x"], color="C3", lw=2, label="CoM x (measured)")
    ax1.plot(t, log["com_ref_x"], color="k", ls="--", lw=1, label="CoM x (MPC)")
    ax1.plot(t, log["uzmp_ref"], color="C2", ls=":", lw=1.5, label="Uzmp reference")
    ax1.plot(t, log["uzmp_true"], color="C4", lw=0.6, alpha=0.6, label="Uzmp (Eq 8, measured)")
    ax1.plot(t, log["foot_1_x"], color="C0", label="foot 1 x")
    ax1.plot(t, log["foot_2_x"], color="C1", label="foot 2 x")
    ax1.set_ylabel("x (m)")
    ax1.set_title(title)
    ax1.grid(True, alpha=0.3)
    ax1.legend(ncol=3, fontsize=8)
    ax2.plot(t, log["foot_1_z"], color="C0", label="foot 1 z")
    ax2.plot(t, log["foot_2_z"], color="C1", label="foot 2 z")
    ax2.plot(t, log["foot_1_ref_z"], color="C0", ls="--", lw=0.8, label="foot 1 z ref")
    ax2.plot(t, log["foot_2_ref_z"], color="C1", ls="--", lw=0.8, label="foot 2 z ref")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("sole height (m)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(ncol=4, fontsize=8)
    return _save(fig, path)


def plot_actuators(log: RunLog, path: Path, title: str) -> Path:
    """Reference (blue) and measured (orange) position of each actuator (Fig 21 / Fig 27)."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    t = log["t"]
    for ax, name in zip(axes.flat, ACTUATOR_NAMES, strict=True):
        unit = "rad" if name.startswith("Q") else "m"
        ax.plot(t, log[f"{name}_ref"], color="C0", label="reference")
        ax.plot(t, log[name], color="C1", lw=1, label="measured")
        ax.set_title(name)
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(title)
    return _save(fig, path)


def plot_fluid_velocity(log: RunLog, path: Path, title: str) -> Path:
    """Fluid velocity sensed by the Fig 11 sensor in 3 axes, beside the truth (Fig 22 / Fig 24)."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
    t = log["t"]
    true_rel = {
        "x": log["current_x"] - log["xd"],
        "y": log["current_y"],
        "z": log["current_z"] - log["zd"],
    }
    for ax, axis in zip(axes, ("x", "y", "z"), strict=True):
        ax.plot(t, log[f"sensed_fluid_{axis}"], color="C0", lw=0.8, label="sensed (relative to the trunk)")
        ax.plot(t, true_rel[axis], color="k", ls="--", lw=0.8, label="true relative velocity")
        if axis == "x":
            ax.plot(t, log["current_x"], color="C2", lw=1, label="current (world)")
        ax.set_ylabel(f"v_{axis} (m/s)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    return _save(fig, path)


def plot_uzmp_aux(log: RunLog, params: Params, model: str, path: Path) -> Path:
    """Eq 14 of the sensed fluid velocity (blue) and the reference offset held (orange) (Fig 25)."""
    from ..planning.planner import planner_pendulum

    plt = _plt()
    pend: UnderwaterPendulum = planner_pendulum(params, model)
    t = log["t"]
    v = log["fluid_world_est_x"]
    fig, ax = plt.subplots(figsize=(11, 4))
    ax.plot(t, pend.uzmp_aux(np.asarray(v)), color="C0", lw=0.8, label="Uzmp_aux of the sensed flow (Eq 14)")
    ax.plot(t, log["uzmp_aux_offset"], color="C1", lw=2, label="reference offset (extreme over 0.5 s)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("m")
    ax.set_title("Auxiliary Uzmp and its reference (content of Fig 25)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)
