"""The figure of a plan: CoM, Uzmp and reference, support, feet (Fig 20); fluid and Uzmp_aux (Fig 24-26)."""

from __future__ import annotations

from matplotlib.figure import Figure

from ..figures import COLORS, legend_outside, new_figure, support_band
from .plan import Plan


def plot_plan(plan: Plan, title: str = "") -> Figure:
    """The plan's CoM and Uzmp over the support region; feet; fluid velocity and Uzmp_aux."""
    ex = plan.extra
    has_feet = "foot_1_x" in ex
    has_fluid = "v_fluid" in ex
    n = 1 + (2 if has_feet else 0) + (2 if has_fluid else 0)
    fig = new_figure(11, 2.4 * n + 0.6)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)
    ax = axes[:, 0]
    t = plan.t
    i = 0
    if "support_lower" in ex:
        support_band(ax[i], t, ex["support_lower"], ex["support_upper"], "support region (planned feet)")
    ax[i].plot(t, plan.uzmp_ref, color=COLORS["uzmp_ref"], ls="--", label="Uzmp reference")
    ax[i].plot(t, plan.uzmp, color=COLORS["uzmp"], label="Uzmp (planned, Eq 9)")
    ax[i].plot(t, plan.x, color=COLORS["com"], lw=2, label="CoM x")
    ax[i].set_ylabel("position along x (m)")
    legend_outside(ax[i])
    ax[i].set_title(title or f"plan ({plan.method}, dt = {plan.dt_s} s)")
    if has_feet:
        i += 1
        ax[i].plot(t, ex["foot_1_x"], label="foot 1 x")
        ax[i].plot(t, ex["foot_2_x"], label="foot 2 x", ls="--")
        ax[i].plot(t, plan.x, color=COLORS["com"], lw=1, alpha=0.6, label="CoM x")
        ax[i].set_ylabel("position along x (m)")
        legend_outside(ax[i])
        i += 1
        ax[i].plot(t, ex["foot_1_z"], label="foot 1 z")
        ax[i].plot(t, ex["foot_2_z"], label="foot 2 z", ls="--")
        ax[i].set_ylabel("ankle height z (m)")
        legend_outside(ax[i])
    if has_fluid:
        i += 1
        ax[i].plot(t, ex["v_fluid"], color="C2", label="fluid velocity at the trunk")
        ax[i].set_ylabel("fluid velocity v (m/s)")
        legend_outside(ax[i])
        i += 1
        ax[i].plot(t, ex["uzmp_aux"], label="Uzmp_aux (Eq 14)")
        ax[i].plot(t, ex["uzmp_aux_ref"], label="Uzmp_aux reference (window extreme)")
        ax[i].set_ylabel("Uzmp_aux (m)")
        legend_outside(ax[i])
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[-1].set_xlabel("time t (s)")
    return fig
