"""The figure of a plan: CoM, Uzmp and reference, support, feet (Fig 20); fluid and Uzmp_aux (Fig 24-26)."""

from __future__ import annotations

from pathlib import Path

from .plan import Plan


def plot_plan(plan: Plan, path: str | Path, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ex = plan.extra
    has_feet = "foot_1_x" in ex
    has_fluid = "v_fluid" in ex
    n = 1 + (2 if has_feet else 0) + (2 if has_fluid else 0)
    fig, axes = plt.subplots(n, 1, figsize=(10, 2.4 * n + 0.6), sharex=True, squeeze=False)
    ax = axes[:, 0]
    t = plan.t
    i = 0
    if "support_lower" in ex:
        ax[i].fill_between(t, ex["support_lower"], ex["support_upper"], color="0.85", label="support region")
    ax[i].plot(t, plan.uzmp_ref, color="C1", ls="--", label="Uzmp reference")
    ax[i].plot(t, plan.uzmp, color="C0", label="Uzmp (planned)")
    ax[i].plot(t, plan.x, color="C3", lw=2, label="CoM x")
    ax[i].set_ylabel("x (m)")
    ax[i].legend(fontsize=8, loc="best")
    ax[i].set_title(title or f"plan ({plan.method}, dt = {plan.dt_s} s)")
    if has_feet:
        i += 1
        ax[i].plot(t, ex["foot_1_x"], label="foot 1 x")
        ax[i].plot(t, ex["foot_2_x"], label="foot 2 x", ls="--")
        ax[i].plot(t, plan.x, color="C3", lw=1, alpha=0.6, label="CoM x")
        ax[i].set_ylabel("x (m)")
        ax[i].legend(fontsize=8)
        i += 1
        ax[i].plot(t, ex["foot_1_z"], label="foot 1 z")
        ax[i].plot(t, ex["foot_2_z"], label="foot 2 z", ls="--")
        ax[i].set_ylabel("z (m)")
        ax[i].legend(fontsize=8)
    if has_fluid:
        i += 1
        ax[i].plot(t, ex["v_fluid"], color="C2", label="fluid velocity at the trunk")
        ax[i].set_ylabel("v (m/s)")
        ax[i].legend(fontsize=8)
        i += 1
        ax[i].plot(t, ex["uzmp_aux"], label="Uzmp_aux (Eq 14)")
        ax[i].plot(t, ex["uzmp_aux_ref"], label="Uzmp_aux reference (window extreme)")
        ax[i].set_ylabel("m")
        ax[i].legend(fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[-1].set_xlabel("t (s)")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
