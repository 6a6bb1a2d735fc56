"""Closed-form analysis of the underwater pendulum: walking-speed limits and gains.

Everything here follows from :class:`~aquawalk.hydro.uip.UnderwaterPendulum`; this module
gathers the numbers that ``aquawalk analyze`` prints and the demo report shows, and draws the
analysis figure.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .hydro import UnderwaterPendulum
from .params import Params

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Numbers the paper reports for comparison (section and figure given with each).
PAPER_VALUES: dict[str, tuple[float, str]] = {
    "slip_velocity_limit_mps": (0.3, "Section 4, from Eq 24 (rounded)"),
    "uzmp_aux_m_at_-0.15": (-0.05, "Fig 25, first push peaking at -0.15 m/s"),
    "uzmp_aux_m_at_-0.2": (-0.1, "Fig 25, second push averaging -0.2 m/s"),
    "walking_speed_mps": (0.02, "Section 3.1 and 4"),
}


@dataclasses.dataclass(frozen=True)
class Analysis:
    """The analysis of one parameter set (SI units; see each field's name)."""

    slip_velocity_limit_mps: float
    uzmp_velocity_gain_s: float
    uzmp_acceleration_gain_s2: float
    uzmp_linearization_offset_m: float
    effective_gravity_mps2: float
    pendulum_rate_per_s: float
    froude_walk_limit_mps: float
    uzmp_nonminimum_phase_zero_per_s: float
    net_weight_n: float
    apparent_mass_kg: float
    fluid_velocity_mps: float | None
    uzmp_aux_m: float | None

    def to_json_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}


def analyze(params: Params, fluid_velocity_mps: float | None = None) -> Analysis:
    """Evaluate Eq 9, 14 and 24, the effective gravity and the underwater Froude limit."""
    uip = UnderwaterPendulum.from_params(params)
    lin = uip.linearize(params.mpc.linearization_speed)
    zeros = uip.uzmp_zeros(params.mpc.linearization_speed)
    positive = zeros[zeros > 0]
    aux = None if fluid_velocity_mps is None else float(uip.uzmp_aux(fluid_velocity_mps))
    return Analysis(
        slip_velocity_limit_mps=uip.slip_velocity_limit(),
        uzmp_velocity_gain_s=lin.velocity_gain_s,
        uzmp_acceleration_gain_s2=lin.acceleration_gain_s2,
        uzmp_linearization_offset_m=lin.offset_m,
        effective_gravity_mps2=uip.effective_gravity_mps2,
        pendulum_rate_per_s=uip.pendulum_rate_per_s,
        froude_walk_limit_mps=uip.froude_walk_limit(),
        uzmp_nonminimum_phase_zero_per_s=float(positive[0]) if positive.size else math.inf,
        net_weight_n=uip.net_weight_n,
        apparent_mass_kg=uip.apparent_mass_kg,
        fluid_velocity_mps=fluid_velocity_mps,
        uzmp_aux_m=aux,
    )


def plot_analysis(params: Params) -> Figure:
    """Figure: Eq 14 over fluid velocity (with Fig 25's values) and Eq 24's slip limit."""
    from .figures import legend_outside, new_figure

    uip = UnderwaterPendulum.from_params(params)
    v = np.linspace(-0.35, 0.35, 301)
    fig = new_figure(12, 4.4)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(v, uip.uzmp_aux(v), label="Eq 14 (this model)")
    ax1.plot([-0.15, -0.2], [-0.05, -0.1], "o", color="C3", label="paper, Fig 25")
    ax1.plot(
        [-0.15, -0.2], uip.uzmp_aux(np.array([-0.15, -0.2])), "s", color="C0", mfc="none", label="Eq 14 there"
    )
    ax1.set_xlabel("fluid velocity v (m/s)")
    ax1.set_ylabel("Uzmp_aux (m)")
    ax1.set_title("Auxiliary Uzmp for a push of water")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8, loc="upper left")
    s = np.linspace(0.0, 0.5, 201)
    ax2.plot(s, uip.damping(s), label="damping X_u v + X_u|u| v^2")
    ax2.axhline(uip.friction * uip.net_weight_n, color="C1", ls="--", label="friction mu m g lambda")
    lim = uip.slip_velocity_limit()
    if math.isfinite(lim):
        ax2.axvline(lim, color="C2", ls=":", label=f"slip limit {lim:.3f} m/s (Eq 24)")
    ax2.axvline(0.3, color="C3", ls=":", alpha=0.6, label="paper: 0.3 m/s")
    ax2.set_xlabel("CoM speed (m/s)")
    ax2.set_ylabel("force (N)")
    ax2.set_title("Slip limit (Eq 24)")
    ax2.grid(True, alpha=0.3)
    legend_outside(ax2)
    return fig
