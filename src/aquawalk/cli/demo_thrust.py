"""The demo's "thrusters" section (beyond the paper: its Section 5): walking past Eq 24's limit.

The same 0.5 m/s gait (``walk --speed 0.5``) with the thrusters off and on, a push of water of
-0.5 m/s for 1 s with them off and on, the thrust over a stride and the energy of each run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import ControllerConfig
from ..experiments.recover import run_recover
from ..experiments.runner import run_closed_loop
from ..experiments.speed import speed_gait, with_thrust
from ..experiments.walk import WalkResult, walking_gait
from ..hydro.thrust import ThrustPendulum
from .demo_context import DemoContext
from .progress import simulated_time_bar

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..experiments.runner import RunResult
    from ..params import Params

#: the demo's thrust walk: planned speed (m/s), gait length and simulated time (s)
WALK_SPEED_MPS = 0.5
WALK_GAIT_S = 20.0
WALK_RUN_S = 6.0
#: the push: peak fluid velocity (m/s), start and length (s), simulated time (s)
PUSH_MPS = -0.5
PUSH_START_S, PUSH_LENGTH_S, PUSH_RUN_S = 1.0, 1.0, 4.0


def _walk(params: Params, on: bool) -> WalkResult:
    p = with_thrust(speed_gait(params, WALK_SPEED_MPS), on)
    gait = walking_gait(p, WALK_GAIT_S)
    cfg = ControllerConfig()
    with simulated_time_bar(WALK_RUN_S, f"demo: thrust walk {'on' if on else 'off'}") as progress:
        run = run_closed_loop(p, p, gait, WALK_RUN_S, cfg, progress=progress)
    return WalkResult(run=run, gait=gait, config=cfg, params=p)


def _push_params(params: Params, on: bool) -> Params:
    return with_thrust(params, on).with_overrides(
        current={
            "pulse_start": [PUSH_START_S],
            "pulse_rise": [0.2],
            "pulse_duration": [PUSH_LENGTH_S],
            "pulse_peak_x": [PUSH_MPS],
            "pulse_peak_y": [0.0],
            "pulse_peak_z": [0.0],
        }
    )


def _fate(m: dict[str, Any]) -> str:
    if m["fell"]:
        return f"stopped ({m['fall_reason']}) after {m['duration_s']:.1f} s"
    return f"did not fail in {m['duration_s']:.0f} s"


def thrust_figure(run: RunResult, period_s: float, title: str) -> Figure:
    """Thrust (x, z) and the thrusters' electrical power over a run (a matplotlib Figure)."""
    from matplotlib.figure import Figure

    e = run.energy if run.energy is not None else np.zeros((0, 4))
    t = np.arange(e.shape[0]) * period_s
    fig = Figure(figsize=(9, 4.2))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(t, e[:, 0], label="T_x (forward > 0)")
    ax1.plot(t, e[:, 1], label="T_z (up > 0)")
    ax1.set_ylabel("thrust (N)")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    ax1.set_title(title)
    ax2.plot(t, e[:, 2], color="C3", label="thrusters, electrical")
    ax2.plot(t, e[:, 3], color="C2", label="cylinders, mechanical |F v|")
    ax2.set_ylabel("power (W)")
    ax2.set_xlabel("t (s)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    return fig


def thrust_step(ctx: DemoContext) -> None:
    params = ctx.params
    tp = ThrustPendulum.from_params(params)
    need = tp.min_thrust_for_walk(WALK_SPEED_MPS)
    walks = {on: _walk(params, on) for on in (False, True)}
    pushes: dict[bool, dict[str, Any]] = {}
    for on in (False, True):
        with simulated_time_bar(PUSH_RUN_S, f"demo: thrust push {'on' if on else 'off'}") as progress:
            pushes[on] = run_recover(
                _push_params(params, on), duration_s=PUSH_RUN_S, progress=progress
            ).to_json_dict()
    w = {on: walks[on].to_json_dict() for on in (False, True)}
    s = ctx.report.section("Thrusters: walking past the slip limit (the paper's Section 5)")
    s.paragraph(
        "Beyond the paper. Two thrusters on the trunk (one along x, one along z pressing down; 36 N "
        "forward, 29 N reverse, 0.15 s lag, power 0.93 |T|^1.5 W each), planned by the MPC with thrust "
        "inputs and the slip limit of Eq 24 with thrust as a constraint. The same gait of "
        f"{WALK_SPEED_MPS} m/s (0.3 m steps every 0.6 s, Eq 24's limit is "
        f"{tp.uip.slip_velocity_limit():.3f} m/s) runs with the thrusters off and on for "
        f"{WALK_RUN_S:.0f} s; then a push of {PUSH_MPS} m/s for {PUSH_LENGTH_S:.0f} s hits the standing "
        f"robot. The least thrust that holds {WALK_SPEED_MPS} m/s in the model: {need.magnitude_n:.1f} N "
        f"({need.x_n:.1f} N forward, {need.z_n:.1f} N vertical)."
    )
    rows = []
    for on in (False, True):
        m = w[on]
        rows.append(
            [
                "on" if on else "off",
                m["fell"],
                m["fall_reason"] or "",
                m["duration_s"],
                m["steady_stepping_speed_mps"],
                m["max_foot_slip_m"],
                m["max_thrust_n"],
                m["thrust_energy_j"],
                m["hydraulic_work_j"],
                m["cost_of_transport"],
            ]
        )
    s.add_table(
        f"The {WALK_SPEED_MPS} m/s gait, thrusters off and on (speed: the trunk's, over the full steps)",
        [
            "thrust",
            "fell",
            "reason",
            "time (s)",
            "trunk speed (m/s)",
            "largest slip (m)",
            "largest thrust (N)",
            "thrust energy (J)",
            "cylinder work (J)",
            "cost of transport",
        ],
        rows,
    )
    s.add_table(
        f"A push of {PUSH_MPS} m/s for {PUSH_LENGTH_S:.0f} s, standing",
        [
            "thrust",
            "fell",
            "reason",
            "time (s)",
            "largest slip (m)",
            "largest thrust (N)",
            "thrust energy (J)",
        ],
        [
            [
                "on" if on else "off",
                pushes[on]["fell"],
                pushes[on]["fall_reason"] or "",
                pushes[on]["duration_s"],
                pushes[on]["max_foot_slip_m"],
                pushes[on]["max_thrust_n"],
                pushes[on]["thrust_energy_j"],
            ]
            for on in (False, True)
        ],
    )
    m_on, m_off = w[True], w[False]
    speed = m_on["steady_stepping_speed_mps"]
    s.outcome(
        f"Without thrust the {WALK_SPEED_MPS} m/s gait {_fate(m_off)}; with thrust it {_fate(m_on)}, "
        f"its stance feet sliding at most {1000 * m_on['max_foot_slip_m']:.1f} mm, while the trunk moved "
        + (f"at {speed:.2f} m/s" if speed is not None else "at an unmeasured speed")
        + " over the full steps (the hip and leg cylinders at their no-load speeds limit the swing; "
        f"see docs/thrust.md). The push: without thrust it {_fate(pushes[False])}, with thrust it "
        f"{_fate(pushes[True])}."
    )
    period = params.control.period_s
    run_on = walks[True].run
    s.figure(
        thrust_figure(run_on, period, f"{WALK_SPEED_MPS} m/s gait with thrust"),
        "thrust/walk_thrust",
        "Thrust and power over the walk with thrust: T_x takes the drag beyond what friction holds, "
        "T_z (negative) presses the feet down to raise the friction limit.",
        look_for="thrust rises with each stride's speed peak and stays within the 36 N limit.",
    )
    ctx.summary["thrust"] = {"walk": w, "push": pushes, "min_thrust_for_walk_n": need.magnitude_n}
    ctx.report.add_summary(
        f"thrust walk at {WALK_SPEED_MPS} m/s: largest slip with thrust",
        m_on["max_foot_slip_m"],
        None,
        "m",
        f"without thrust: {m_off['max_foot_slip_m']:.3f} m ({m_off['fall_reason'] or 'no fall'})",
        section=s,
    )


__all__ = ["thrust_step"]
