"""The figure of a plan: CoM, Uzmp and reference, support, feet (Fig 20); fluid and Uzmp_aux (Fig 24-26)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..figures import COLORS, legend_outside, new_figure, support_band
from .plan import Plan


def uzmp_outside_support(plan: Plan) -> tuple[float, float, float] | None:
    """Where the planned Uzmp lies farthest outside the planned feet's support region: its time
    (s), its value (m) and its distance from the region's nearer edge (m); None when it never leaves
    it (or the plan has no support region)."""
    ex = plan.extra
    if "support_lower" not in ex:
        return None
    u = np.asarray(plan.uzmp, dtype=float)
    lo, hi = np.asarray(ex["support_lower"], dtype=float), np.asarray(ex["support_upper"], dtype=float)
    with np.errstate(invalid="ignore"):
        out = np.nan_to_num(np.maximum(lo - u, u - hi), nan=0.0)
    if not (out > 0.0).any():
        return None
    k = int(np.argmax(out))
    return float(plan.t[k]), float(u[k]), float(out[k])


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
    if "support_lower" in ex:
        worst = uzmp_outside_support(plan)
        if worst is not None:
            t_out, u_out, d_out = worst
            ax[i].annotate(
                f"planned Uzmp {d_out:.3g} m outside the feet: {u_out:+.3g} m at t = {t_out:.3g} s".replace(
                    "-", "−"
                ),
                (t_out, u_out),
                xytext=(14, -4),
                textcoords="offset points",
                fontsize=8,
                color=COLORS["uzmp"],
                arrowprops={"arrowstyle": "->", "color": COLORS["uzmp"], "lw": 0.8},
                va="top",
            )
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
