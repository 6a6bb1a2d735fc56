"""Figures of the twin: the standing robot under the paper's two pushes of water (Fig 24)."""

from __future__ import annotations

import dataclasses

from matplotlib.figure import Figure

from ..figures import legend_outside, new_figure
from ..params import Params
from .current import paper_pushes
from .simulator import SimLog, Simulator


def push_response(params: Params, duration_s: float = 8.0, seed: int = 0) -> SimLog:
    """The robot standing at its holding valve commands (no feedback) under Section 3.2's pushes."""
    p = dataclasses.replace(params, current=paper_pushes(params.current))
    n = round(duration_s / 0.001)
    sim = Simulator(p, seed=seed, n_steps=n, log_every=10)
    u = sim.holding_command()
    sim.run(u, n)
    return sim.log


def plot_push_response(log: SimLog) -> Figure:
    """Fluid velocity (true, relative, sensed) and the trunk's displacement of :func:`push_response`."""
    t = log["t"]
    fig = new_figure(10, 5.5)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(t, log["current_x"], label="current (true)", color="tab:blue")
    rel = log["current_x"] - log["xd"]
    ax1.plot(t, rel, label="fluid relative to trunk (true)", color="tab:green", lw=1.0)
    ax1.plot(t, log["sensed_fluid_x"], label="fluid sensor (Fig 11 model)", color="tab:orange", lw=0.8)
    ax1.set_ylabel("fluid velocity v_x (m/s)")
    legend_outside(ax1)
    ax1.grid(alpha=0.3)
    ax2.plot(t, 1000 * (log["x"] - log["x"][0]), label="trunk x", color="tab:red")
    ax2.plot(t, 1000 * (log["z"] - log["z"][0]), label="trunk z", color="tab:purple")
    ax2.set_ylabel("trunk displacement (mm)")
    ax2.set_xlabel("time t (s)")
    legend_outside(ax2)
    ax2.grid(alpha=0.3)
    fig.suptitle("Standing robot, valves at the holding command, two pushes of water", fontsize=10)
    return fig
