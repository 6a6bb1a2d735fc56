"""Figures of the identification: free decay and C_m per trial (Figs 15-16), damping (Fig 18)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..figures import legend_outside, new_figure
from .damping_fit import DampingFit
from .free_decay import AddedMassResult
from .io import DecayRecord, ForceVelocityRecord

#: The paper's damping coefficients (Table 2, from Fig 18's CFD series), drawn for comparison.
PAPER_LINEAR_DAMPING = 18.6
PAPER_QUADRATIC_DAMPING = 134.4
#: the per-trial panel spans at least this fraction of the mean either side of it
SCALE_SPAN = 0.05
#: The paper's mean C_m over ten free-decay trials (Fig 16).
PAPER_ADDED_MASS_COEFFICIENT = 1.89


def plot_added_mass(result: AddedMassResult, records: Sequence[DecayRecord], trial: int = 0) -> Figure:
    """Left: one trial's record with its fit and envelope (Fig 15). Right: C_m (or m') per trial (Fig 16)."""
    rec = records[trial]
    tr = result.trials[trial]
    fit = tr.fit
    fig = new_figure(13, 4.6)
    ax1, ax2 = fig.subplots(1, 2, width_ratios=(1.6, 1.0))
    t = rec.t_s - rec.t_s[0]
    ax1.plot(t, 1e3 * (rec.y_m - fit.offset_m), ".", ms=2.5, color="0.45", label="measured y - c")
    tf = np.linspace(rec.t_s[0], rec.t_s[-1], 4000)
    ax1.plot(
        tf - rec.t_s[0], 1e3 * (fit.evaluate(tf) - fit.offset_m), color="C0", lw=1.2, label="fit (Eq 20)"
    )
    env = 1e3 * fit.envelope(tf)
    ax1.plot(tf - rec.t_s[0], env, "--", color="C3", lw=1.0, label="envelope A e^(-zeta w_n t)")
    ax1.plot(tf - rec.t_s[0], -env, "--", color="C3", lw=1.0)
    ax1.set_xlabel("time from the first sample (s)")
    ax1.set_ylabel("displacement about equilibrium (mm)")
    ax1.set_title(
        f"{Path(tr.file).name}: zeta = {fit.damping_ratio:.4f}, "
        f"w_d = {fit.damped_frequency_rad_s:.3f} rad/s, "
        f"R^2 = {fit.r_squared:.4f}",
        fontsize=10,
    )
    ax1.grid(True, alpha=0.3)
    legend_outside(ax1, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncols=3)
    n = np.arange(1, len(result.trials) + 1)
    coeffs = result.added_mass_coefficients
    if coeffs is not None:
        values = coeffs
        mean = result.mean_added_mass_coefficient
        std = result.std_added_mass_coefficient
        ax2.set_ylabel("added-mass coefficient C_m (Eq 19)")
        ax2.axhline(PAPER_ADDED_MASS_COEFFICIENT, color="C2", ls=":", label="paper, Fig 16: mean 1.89")
        label = "C_m"
    else:
        values = result.added_mass_kg
        mean = result.mean_added_mass_kg
        std = result.std_added_mass_kg
        ax2.set_ylabel("added mass m' (kg, Eq 23)")
        label = "m'"
    assert mean is not None
    ax2.plot(n, values, "o", color="C0", label=f"{label} per trial")
    ax2.axhline(mean, color="C1", label=f"mean {mean:.3g}")
    if std is not None and np.isfinite(std):
        ax2.axhspan(
            mean - std,
            mean + std,
            color="C1",
            alpha=0.15,
            label=f"± 1 std ({std:.2g}, {100 * std / mean:.2g} %)",
        )
    # the axis spans ±SCALE_SPAN of the mean (and the paper's line, the points): a scatter of a
    # fraction of a per cent looks as small as it is
    shown = [mean * (1 - SCALE_SPAN), mean * (1 + SCALE_SPAN), *map(float, values)]
    if coeffs is not None:
        shown.append(PAPER_ADDED_MASS_COEFFICIENT)
    pad = 0.05 * (max(shown) - min(shown))
    ax2.set_ylim(min(shown) - pad, max(shown) + pad)
    ax2.set_xlabel("trial")
    ax2.set_xticks(n)
    ax2.set_title(f"{len(result.trials)} trial(s)", fontsize=10)
    ax2.grid(True, alpha=0.3)
    legend_outside(ax2, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncols=2)
    return fig


def plot_damping(fit: DampingFit, record: ForceVelocityRecord) -> Figure:
    """Force against flow speed with the fitted X_u v + X_u|u| |v| v and the paper's curve (Fig 18)."""
    v = record.velocity_mps
    f = record.force_n
    fig = new_figure(10, 6.2)
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(3.0, 1.0))
    lim = float(np.max(np.abs(v)))
    vv = np.linspace(-lim, lim, 401) if np.any(v < 0) else np.linspace(0.0, lim, 401)
    ax1.plot(v, f, "o", ms=4, color="0.3", label="data")
    ax1.plot(
        vv,
        fit.predict(vv),
        color="C0",
        label=f"fit: X_u = {fit.linear_damping:.4g} N s/m, X_u|u| = {fit.quadratic_damping:.4g} N s^2/m^2",
    )
    paper = PAPER_LINEAR_DAMPING * vv + PAPER_QUADRATIC_DAMPING * np.abs(vv) * vv
    ax1.plot(vv, paper, ":", color="C3", label="paper (Table 2): 18.6, 134.4")
    ax1.set_ylabel("force along the flow (N)")
    ax1.set_title(f"Damping from force-velocity data (R^2 = {fit.r_squared:.5f})", fontsize=10)
    ax1.grid(True, alpha=0.3)
    legend_outside(ax1)
    ax2.plot(v, f - fit.predict(v), "o", ms=3.5, color="C0")
    ax2.axhline(0.0, color="0.5", lw=0.8)
    ax2.set_xlabel("flow speed v (m/s)")
    ax2.set_ylabel("residual (N)")
    ax2.grid(True, alpha=0.3)
    return fig
