"""The demo's "thrusters" section (beyond the paper: its Section 5): walking past Eq 24's limit.

The ``walk --speed V`` gaits of :data:`WALK_SPEEDS_MPS` with the thrusters off and on (the speed
reached, the fastest gait without a fall, the energy of each run), the thrust over a stride of the
0.5 m/s walk, a push of water of -0.5 m/s for 1 s with them off and on, and Eq 24's slip limit
against two walks the legs follow on a floor of friction :data:`BRACKET_FRICTION`.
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

    from ..experiments.runner import LoopRun
    from ..hydro.thrust import MinimumThrust
    from ..params import Params
    from ..report import Section

#: the demo's thrust walk: planned speed (m/s), gait length and simulated time (s)
WALK_SPEED_MPS = 0.5
#: the gaits walked with the thrusters off and on, m/s (the last is WALK_SPEED_MPS)
WALK_SPEEDS_MPS = (0.3, 0.4, WALK_SPEED_MPS)
#: Eq 24 against the closed loop: a floor of this friction (limit 0.188 m/s) and a gait either side
BRACKET_FRICTION = 0.3
BRACKET_SPEEDS_MPS = (0.12, 0.25)
BRACKET_RUN_S = 6.0
WALK_GAIT_S = 20.0
WALK_RUN_S = 6.0
#: the push: peak fluid velocity (m/s), start and length (s), simulated time (s)
PUSH_MPS = -0.5
PUSH_START_S, PUSH_LENGTH_S, PUSH_RUN_S = 1.0, 1.0, 4.0


def _walk(params: Params, on: bool, speed: float = WALK_SPEED_MPS, run_s: float = WALK_RUN_S) -> WalkResult:
    p = with_thrust(speed_gait(params, speed), on)
    gait = walking_gait(p, WALK_GAIT_S)
    cfg = ControllerConfig()
    label = f"demo: {speed:g} m/s walk, thrust {'on' if on else 'off'}"
    with simulated_time_bar(run_s, label) as progress:
        run = run_closed_loop(p, p, gait, run_s, cfg, progress=progress)
    return WalkResult(run=run, gait=gait, config=cfg, params=p)


def _stride(result: WalkResult) -> tuple[float, float] | None:
    """The last full stride (two swings, the first half step left out) the run reached: (start, end), s."""
    lifts = [st.t_lift_s for st in result.gait.steps[1:] if st.t_lift_s <= result.run.duration_s]
    if len(lifts) < 3:
        return None
    return lifts[-3], lifts[-1]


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


def _short_fate(m: dict[str, Any]) -> str:
    """``"walked 6 s"`` or ``"slip, 2.3 s"``: a run's outcome for a table cell."""
    if m["fell"]:
        return f"{m['fall_reason']}, {m['duration_s']:.1f} s"
    return f"walked {m['duration_s']:.0f} s"


def _fate(m: dict[str, Any]) -> str:
    if m["fell"]:
        return f"stopped ({m['fall_reason']}) after {m['duration_s']:.1f} s"
    return f"did not fail in {m['duration_s']:.0f} s"


def thrust_figure(
    run: LoopRun, period_s: float, title: str, window: tuple[float, float] | None = None
) -> Figure:
    """Thrust (x, z) and the thrusters' electrical power over a run, or over ``window`` (s)."""
    from matplotlib.figure import Figure

    e = run.energy if run.energy is not None else np.zeros((0, 4))
    t = np.arange(e.shape[0]) * period_s
    if window is not None:
        keep = (t >= window[0]) & (t <= window[1])
        e, t = e[keep], t[keep]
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


def _fastest(w: dict[tuple[float, bool], dict[str, Any]], on: bool) -> float | None:
    """The fastest gait of :data:`WALK_SPEEDS_MPS` such that it and every slower one did not fall."""
    best = None
    for v in WALK_SPEEDS_MPS:
        if w[(v, on)]["fell"]:
            break
        best = v
    return best


def _bracket(params: Params) -> dict[str, Any]:
    """Eq 24 against two walks on a floor of friction :data:`BRACKET_FRICTION`, thrust off (and on
    for the fast one): the formula's limit, and each walk's outcome."""
    base = params.with_overrides(body={"friction": BRACKET_FRICTION})
    limit = ThrustPendulum.from_params(base).uip.slip_velocity_limit()
    runs = [(v, False, _walk(base, False, v, BRACKET_RUN_S)) for v in BRACKET_SPEEDS_MPS]
    runs.append((BRACKET_SPEEDS_MPS[-1], True, _walk(base, True, BRACKET_SPEEDS_MPS[-1], BRACKET_RUN_S)))
    return {
        "friction": BRACKET_FRICTION,
        "slip_velocity_limit_mps": limit,
        "walks": [{"speed_mps": v, "thrust": on, **r.to_json_dict()} for v, on, r in runs],
    }


def thrust_step(ctx: DemoContext) -> None:
    """The "thrusters" section: the walks of :data:`WALK_SPEEDS_MPS` and the push with the thrusters
    off and on, Eq 24 against two walks, their tables, outcome and figures, and the summary."""
    params = ctx.params
    tp = ThrustPendulum.from_params(params)
    need = tp.min_thrust_for_walk(WALK_SPEED_MPS)
    walks, pushes, bracket = _run_thrust(params)
    wall = {key: r.to_json_dict() for key, r in walks.items()}
    w = {on: wall[(WALK_SPEED_MPS, on)] for on in (False, True)}
    s = ctx.report.section("Thrusters: walking past the slip limit (the paper's Section 5)")
    _thrust_intro(s, params, tp, need)
    _walks_table(s, wall)
    fastest = {on: _fastest(wall, on) for on in (False, True)}
    _push_table(s, pushes)
    _bracket_table(s, bracket)
    _thrust_outcome(s, w, fastest, pushes, bracket)
    _thrust_figures(s, params, walks[(WALK_SPEED_MPS, True)])
    _thrust_summary(ctx, s, w, wall, fastest, pushes, bracket, need)


def _run_thrust(
    params: Params,
) -> tuple[dict[tuple[float, bool], WalkResult], dict[bool, dict[str, Any]], dict[str, Any]]:
    """The runs of the section: the walks by (gait speed in m/s, thrust on), the push's JSON summary
    by thrust on, and Eq 24 against two walks (:func:`_bracket`)."""
    walks = {(v, on): _walk(params, on, v) for v in WALK_SPEEDS_MPS for on in (False, True)}
    pushes: dict[bool, dict[str, Any]] = {}
    for on in (False, True):
        with simulated_time_bar(PUSH_RUN_S, f"demo: thrust push {'on' if on else 'off'}") as progress:
            pushes[on] = run_recover(
                _push_params(params, on), duration_s=PUSH_RUN_S, progress=progress
            ).to_json_dict()
    bracket = _bracket(params)
    return walks, pushes, bracket


def _thrust_intro(s: Section, params: Params, tp: ThrustPendulum, need: MinimumThrust) -> None:
    """What the section runs: the thrusters, the gaits, the push, and the least thrust (N) that
    holds :data:`WALK_SPEED_MPS` in the model (``need``)."""
    s.paragraph(
        "Beyond the paper. Two thrusters on the trunk (one along x, one along z pressing down; 36 N "
        "forward, 29 N reverse, 0.15 s lag, power 0.93 |T|^1.5 W each), planned by the MPC with thrust "
        "inputs and the slip limit of Eq 24 with thrust as a constraint. The gaits of "
        + ", ".join(f"{v:g}" for v in WALK_SPEEDS_MPS)
        + f" m/s (`walk --speed V`: steps every 0.6 s; Eq 24's limit is "
        f"{tp.uip.slip_velocity_limit():.3f} m/s) run with the thrusters off and on for "
        f"{WALK_RUN_S:.0f} s on the {params.robot.mount} mount; then a push of {PUSH_MPS} m/s for "
        f"{PUSH_LENGTH_S:.0f} s hits the standing robot. The least thrust that holds {WALK_SPEED_MPS} m/s "
        f"in the model: {need.magnitude_n:.1f} N ({need.x_n:.1f} N forward, {need.z_n:.1f} N vertical)."
    )


def _walks_table(s: Section, wall: dict[tuple[float, bool], dict[str, Any]]) -> None:
    """The table of the walks, thrusters off and on: outcome, speed reached (m/s), slip (m), thrust
    (N), energy (J) and cost of transport (``wall``: each walk's JSON summary)."""
    rows = []
    for (v, on), m in wall.items():
        rows.append(
            [
                v,
                "on" if on else "off",
                _short_fate(m),
                m["steady_stepping_speed_mps"],
                m["max_foot_slip_m"],
                m["max_thrust_n"],
                m["thrust_energy_j"],
                m["hydraulic_work_j"],
                m["cost_of_transport"],
            ]
        )
    s.add_table(
        "The --speed gaits, thrusters off and on: speed reached (the trunk's, over the full steps) and "
        "energy (cost of transport: thrust energy + cylinder work per metre per newton of net weight)",
        [
            "gait (m/s)",
            "thrust",
            "outcome",
            "trunk speed (m/s)",
            "largest slip (m)",
            "largest thrust (N)",
            "thrust energy (J)",
            "cylinder work (J)",
            "cost of transport",
        ],
        rows,
    )


def _push_table(s: Section, pushes: dict[bool, dict[str, Any]]) -> None:
    """The table of the push on the standing robot, thrusters off and on: fall, time (s), slip (m),
    thrust (N) and thrust energy (J)."""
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


def _bracket_table(s: Section, bracket: dict[str, Any]) -> None:
    """The table of Eq 24's limit (m/s) against the two walks either side of it."""
    s.add_table(
        f"Eq 24 against the closed loop: on a floor of friction {BRACKET_FRICTION} its limit is "
        f"{bracket['slip_velocity_limit_mps']:.3f} m/s; gaits either side, {BRACKET_RUN_S:.0f} s",
        ["gait (m/s)", "thrust", "outcome", "trunk speed (m/s)", "largest slip (m)"],
        [
            [
                b["speed_mps"],
                "on" if b["thrust"] else "off",
                _short_fate(b),
                b["steady_stepping_speed_mps"],
                b["max_foot_slip_m"],
            ]
            for b in bracket["walks"]
        ],
    )


def _thrust_outcome(
    s: Section,
    w: dict[bool, dict[str, Any]],
    fastest: dict[bool, float | None],
    pushes: dict[bool, dict[str, Any]],
    bracket: dict[str, Any],
) -> None:
    """The section's outcome in words: the :data:`WALK_SPEED_MPS` walk without and with thrust (``w``),
    the fastest gait without a fall (m/s), the push and Eq 24's walks."""
    m_on, m_off = w[True], w[False]
    speed = m_on["steady_stepping_speed_mps"]

    def _fast(v: float | None) -> str:
        return "none of them" if v is None else f"{v:g} m/s"

    s.outcome(
        f"Without thrust the {WALK_SPEED_MPS} m/s gait {_fate(m_off)}; with thrust it {_fate(m_on)}, "
        f"its feet sliding at most {1000 * m_on['max_foot_slip_m']:.1f} mm, while the trunk moved "
        + (f"at {speed:.2f} m/s" if speed is not None else "at an unmeasured speed")
        + " over the full steps (the hip and leg cylinders at their no-load speeds limit the swing; "
        f"see docs/thrust.md). Fastest gait without a fall in {WALK_RUN_S:.0f} s: "
        f"{_fast(fastest[False])} without thrust, {_fast(fastest[True])} with. The push: without thrust "
        f"it {_fate(pushes[False])}, with thrust it {_fate(pushes[True])}. Eq 24 on the floor of "
        f"friction {BRACKET_FRICTION}: the {BRACKET_SPEEDS_MPS[0]:g} m/s walk {_fate(bracket['walks'][0])}, "
        f"the {BRACKET_SPEEDS_MPS[1]:g} m/s walk {_fate(bracket['walks'][1])} without thrust and "
        f"{_fate(bracket['walks'][2])} with it."
    )


def _thrust_figures(s: Section, params: Params, result_on: WalkResult) -> None:
    """Thrust and power over the :data:`WALK_SPEED_MPS` walk with thrust, and over one of its strides
    when the run reached one."""
    period = params.control.period_s
    run_on = result_on.run
    s.figure(
        thrust_figure(run_on, period, f"{WALK_SPEED_MPS} m/s gait with thrust"),
        "thrust/walk_thrust",
        "Thrust and power over the walk with thrust: T_x takes the drag beyond what friction holds, "
        "T_z (negative) presses the feet down to raise the friction limit.",
        look_for="thrust rises with each stride's speed peak and stays within the 36 N limit.",
    )
    stride = _stride(result_on)
    if stride is not None:
        s.figure(
            thrust_figure(run_on, period, f"one stride of the {WALK_SPEED_MPS} m/s gait with thrust", stride),
            "thrust/stride_thrust",
            f"Thrust and power over one stride (two swings, {stride[0]:.2f}-{stride[1]:.2f} s) of the walk "
            "with thrust.",
            look_for="how the thrust follows the swings: the largest thrust where the trunk is fastest.",
        )


def _thrust_summary(
    ctx: DemoContext,
    s: Section,
    w: dict[bool, dict[str, Any]],
    wall: dict[tuple[float, bool], dict[str, Any]],
    fastest: dict[bool, float | None],
    pushes: dict[bool, dict[str, Any]],
    bracket: dict[str, Any],
    need: MinimumThrust,
) -> None:
    """The section's numbers in the demo's summary, and its row of the report's summary (the largest
    slip with thrust, m)."""
    m_on, m_off = w[True], w[False]
    ctx.summary["thrust"] = {
        "walk": w,
        "walks": [{"speed_mps": v, "thrust": on, **m} for (v, on), m in wall.items()],
        "fastest_walk_without_fall_mps": {"false": fastest[False], "true": fastest[True]},
        "push": pushes,
        "bracket": bracket,
        "min_thrust_for_walk_n": need.magnitude_n,
    }
    ctx.report.add_summary(
        f"thrust walk at {WALK_SPEED_MPS} m/s: largest slip with thrust",
        m_on["max_foot_slip_m"],
        None,
        "m",
        f"without thrust: {m_off['max_foot_slip_m']:.3g} m ({m_off['fall_reason'] or 'no fall'}); "
        "the paper proposes thrusters (Section 5) but tests none",
        section=s,
        verdict="beyond the paper",
        doc="docs/physics.md",
        doc_section="The pendulum with thrusters (beyond the paper: its Section 5)",
    )


__all__ = ["thrust_step"]
