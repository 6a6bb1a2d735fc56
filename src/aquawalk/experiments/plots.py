"""Figures of the experiments, with the content of the paper's Figs 20-22 and 24-27.

Each function returns a :class:`matplotlib.figure.Figure` (see :mod:`aquawalk.figures`);
:func:`walk_figures` and :func:`recover_figures` give the figures of a run under the file names
that ``aquawalk walk``, ``aquawalk recover`` and ``aquawalk demo`` all use. A long run's series
are drawn from their envelope (:func:`aquawalk.figures.trace`): at most four samples per pixel
column, every extreme among them, so a figure shows every spike of the log.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..figures import COLORS, legend_outside, new_figure, trace
from ..hydro import UnderwaterPendulum
from ..params import Params
from ..robot import ACTUATOR_NAMES
from .runner import RunLog
from .smoothing import smoothed

#: the true vertical flow of Figs 22/24 is drawn averaged over this window, s
TRUE_Z_AVERAGE_S = 0.1

#: the paper's Uzmp_aux of the two pushes (Fig 25), m
PAPER_UZMP_AUX_M: tuple[float, ...] = (-0.05, -0.1)

#: file names (without suffix) of the figures of a walk and of a recovery
WALK_FIGURE_NAMES: tuple[str, ...] = ("fig20_com_uzmp_feet", "fig21_actuators", "fig22_fluid_velocity")
RECOVER_FIGURE_NAMES: tuple[str, ...] = (
    "fig24_fluid_velocity",
    "fig25_uzmp_aux",
    "fig26_com_reaction",
    "fig27_actuators",
)

_ACTUATOR_LABELS = {
    "Q1": "hip angle Q1 (rad)",
    "Q2": "hip angle Q2 (rad)",
    "L1": "leg length L1 (m)",
    "L2": "leg length L2 (m)",
}


def plot_com_feet(log: RunLog, title: str, params: Params | None = None) -> Figure:
    """CoM, Uzmp and feet along x over each sole in contact, heel to toe (a band per foot, from the
    load cells and ``params``' ``[robot.leg]``, default :class:`Params`); feet heights (Fig 20 /
    Fig 26)."""
    from .mounts import draw_soles

    fig = new_figure(11, 7)
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    t = log["t"]
    draw_soles(ax1, log, params if params is not None else Params())
    trace(ax1, t, log["foot_1_x"], color=COLORS["foot_1"], lw=1, label="foot 1 (ankle) x")
    trace(ax1, t, log["foot_2_x"], color=COLORS["foot_2"], lw=1, label="foot 2 (ankle) x")
    trace(ax1, t, log["uzmp_true"], color=COLORS["uzmp"], lw=0.6, alpha=0.7, label="Uzmp (Eq 8, measured)")
    trace(ax1, t, log["uzmp_ref"], color=COLORS["uzmp_ref"], ls=":", lw=1.6, label="Uzmp reference")
    trace(ax1, t, log["com_ref_x"], color=COLORS["com_ref"], ls="--", lw=1, label="CoM x (MPC plan)")
    trace(ax1, t, log["x"], color=COLORS["com"], lw=2, label="CoM x (measured)")
    ax1.set_ylabel("position along x (m)")
    ax1.set_title(title)
    ax1.grid(True, alpha=0.3)
    legend_outside(ax1)
    trace(ax2, t, log["foot_1_z"], color=COLORS["foot_1"], label="foot 1 z")
    trace(ax2, t, log["foot_2_z"], color=COLORS["foot_2"], label="foot 2 z")
    trace(ax2, t, log["foot_1_ref_z"], color=COLORS["foot_1"], ls="--", lw=0.8, label="foot 1 z reference")
    trace(ax2, t, log["foot_2_ref_z"], color=COLORS["foot_2"], ls="--", lw=0.8, label="foot 2 z reference")
    ax2.set_xlabel("time t (s)")
    ax2.set_ylabel("ankle height z (m)")
    ax2.grid(True, alpha=0.3)
    legend_outside(ax2)
    return fig


def plot_actuators(log: RunLog, title: str) -> Figure:
    """Reference and measured position of each actuator (Fig 21 / Fig 27)."""
    fig = new_figure(11, 6)
    axes = fig.subplots(2, 2, sharex=True)
    t = log["t"]
    for ax, name in zip(axes.flat, ACTUATOR_NAMES, strict=True):
        trace(ax, t, log[f"{name}_ref"], color="C0", lw=1.4, label="reference")
        trace(ax, t, log[name], color="C1", lw=0.9, label="measured")
        ax.set_ylabel(_ACTUATOR_LABELS.get(name, name))
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper right", ncols=2, fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("time t (s)")
    fig.suptitle(title)
    return fig


def plot_fluid_velocity(log: RunLog, title: str) -> Figure:
    """Fluid velocity along x and z sensed by the Fig 11 sensor, beside the truth (Fig 22 / Fig 24).

    The y axis is left out: the planar twin has no flow across the plane of motion, so the sensor's
    y channel is its noise alone (it stays in the log as ``sensed_fluid_y``).
    """
    fig = new_figure(11, 6)
    axes = fig.subplots(2, 1, sharex=True)
    t = log["t"]
    # the trunk's vertical velocity carries the contact solver's chatter (millimetres a second at
    # 250 Hz): the truth along z is drawn averaged over TRUE_Z_AVERAGE_S, and said so
    window = max(1, round(TRUE_Z_AVERAGE_S / float(np.median(np.diff(t))))) if t.size > 1 else 1
    true_rel = {"x": log["current_x"] - log["xd"], "z": smoothed(log["current_z"] - log["zd"], window)}
    true_label = {
        "x": "true, relative to the trunk",
        "z": f"true, relative to the trunk ({TRUE_Z_AVERAGE_S:g} s average)",
    }
    for ax, axis in zip(axes, ("x", "z"), strict=True):
        if axis == "x":
            trace(ax, t, log["current_x"], color="C2", lw=1.2, label="current (world frame)")
        trace(ax, t, true_rel[axis], color="k", lw=0.8, alpha=0.55, label=true_label[axis])
        trace(ax, t, log[f"sensed_fluid_{axis}"], color="C0", lw=0.8, label="sensed, relative to the trunk")
        ax.set_ylabel(f"fluid velocity v_{axis} (m/s)")
        ax.grid(True, alpha=0.3)
        legend_outside(ax)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time t (s)")
    return fig


def plot_uzmp_aux(
    log: RunLog, params: Params, model: str, push_starts_s: Sequence[float] = (), hold_s: float = 2.0
) -> Figure:
    """Eq 14 of the sensed fluid velocity and the reference offset held (Fig 25).

    The paper's Uzmp_aux of each push (Fig 25: -0.05 m and -0.1 m) is drawn from each start in
    ``push_starts_s`` over ``hold_s``.
    """
    from ..planning.planner import planner_pendulum

    pend: UnderwaterPendulum = planner_pendulum(params, model)
    t = log["t"]
    v = log["fluid_world_est_x"]
    fig = new_figure(11, 4.2)
    ax = fig.subplots()
    trace(
        ax, t, pend.uzmp_aux(np.asarray(v)), color="C0", lw=0.8, label="Uzmp_aux of the sensed flow (Eq 14)"
    )
    trace(
        ax,
        t,
        log["uzmp_aux_offset"],
        color="C1",
        lw=2,
        label="reference offset held (extreme over the window)",
    )
    for k, (t0, value) in enumerate(zip(push_starts_s, PAPER_UZMP_AUX_M, strict=False)):
        ax.hlines(
            value,
            t0,
            t0 + hold_s,
            color=COLORS["paper"],
            ls="--",
            lw=1.6,
            label="paper, Fig 25 (−0.05 m, −0.1 m)" if k == 0 else "_nolegend_",
        )
        ax.annotate(
            f"paper {value:g} m".replace("-", "−"),
            (t0 + hold_s, value),
            xytext=(4, 0),
            textcoords="offset points",
            va="center",
            fontsize=8,
            color=COLORS["paper"],
        )
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("Uzmp_aux (m)")
    ax.set_title("Auxiliary Uzmp and its reference (content of Fig 25)")
    ax.grid(True, alpha=0.3)
    legend_outside(ax)
    return fig


def walk_figures(log: RunLog, params: Params | None = None) -> dict[str, Figure]:
    """The figures of a walk (Figs 20-22) under their file names (:data:`WALK_FIGURE_NAMES`);
    ``params``: the run's (the soles' lengths; default :class:`Params`)."""
    figs = (
        plot_com_feet(log, "Walking: CoM, Uzmp and feet (content of Fig 20)", params),
        plot_actuators(log, "Walking: actuator positions (content of Fig 21)"),
        plot_fluid_velocity(log, "Walking: sensed fluid velocity (content of Fig 22)"),
    )
    return dict(zip(WALK_FIGURE_NAMES, figs, strict=True))


def recover_figures(
    log: RunLog, params: Params, planner_model: str, push_starts_s: Sequence[float] = ()
) -> dict[str, Figure]:
    """The figures of a recovery (Figs 24-27) under their file names (:data:`RECOVER_FIGURE_NAMES`)."""
    figs = (
        plot_fluid_velocity(log, "Pushes of water: sensed fluid velocity (content of Fig 24)"),
        plot_uzmp_aux(log, params, planner_model, push_starts_s),
        plot_com_feet(log, "Reaction: CoM, Uzmp and feet (content of Fig 26)", params),
        plot_actuators(log, "Reaction: actuator positions (content of Fig 27)"),
    )
    return dict(zip(RECOVER_FIGURE_NAMES, figs, strict=True))
