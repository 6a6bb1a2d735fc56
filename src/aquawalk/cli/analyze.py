"""``aquawalk analyze``: slip limit (Eq 24), Uzmp gains (Eq 9), Froude limit, Uzmp_aux (Eq 14)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..analysis import analyze
from ..errors import ParameterError
from ..hydro.thrust import thrust_analysis
from .common import add_params_argument, add_robot_argument, dumps, params_from_args

#: the largest current ``analyze`` evaluates Eq 14 for, m/s (a fast tidal stream is 2-3 m/s)
MAX_FLUID_VELOCITY_MPS = 10.0
#: the largest thrust component (N) and walking speed (m/s) ``analyze`` evaluates
MAX_THRUST_N = 1.0e4
MAX_WALK_SPEED_MPS = 10.0

_ROWS = (
    ("slip_velocity_limit_mps", "slip velocity limit (Eq 24)", "m/s"),
    ("uzmp_velocity_gain_s", "Uzmp velocity gain (Eq 9)", "s"),
    ("uzmp_acceleration_gain_s2", "Uzmp acceleration gain (Eq 9)", "s^2"),
    ("uzmp_linearization_offset_m", "affine term of the linearization", "m"),
    ("effective_gravity_mps2", "effective gravity g lambda m/(m+m')", "m/s^2"),
    ("pendulum_rate_per_s", "pendulum rate sqrt(g_eff/z)", "1/s"),
    ("froude_walk_limit_mps", "walk limit at underwater Froude 0.5", "m/s"),
    ("uzmp_nonminimum_phase_zero_per_s", "unstable zero of x -> Uzmp", "1/s"),
    ("net_weight_n", "net weight m g lambda (Eq 3)", "N"),
    ("apparent_mass_kg", "apparent mass m + m'", "kg"),
    ("uzmp_aux_m", "Uzmp_aux for the fluid velocity (Eq 14)", "m"),
)
_THRUST_ROWS = (
    ("slip_velocity_limit_with_thrust_mps", "slip velocity limit with the thrust (Eq 24 + T)", "m/s"),
    ("min_thrust_for_walk_n", "least thrust for the walk speed, magnitude", "N"),
    ("min_thrust_for_walk_x_n", "least thrust for the walk speed, x", "N"),
    ("min_thrust_for_walk_z_n", "least thrust for the walk speed, z (down < 0)", "N"),
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("analyze", help="closed-form analysis of the underwater pendulum")
    add_params_argument(p)
    p.add_argument("--fluid-velocity", type=float, metavar="V", help="fluid velocity along x (m/s) for Eq 14")
    p.add_argument(
        "--thrust-x", type=float, metavar="N", help="thrust along x (N, forward > 0) for the slip limit"
    )
    p.add_argument(
        "--thrust-z", type=float, metavar="N", help="thrust along z (N, up > 0: pressing down is < 0)"
    )
    p.add_argument(
        "--walk-speed", type=float, metavar="V", help="walking speed (m/s) for the least thrust that holds it"
    )
    p.add_argument(
        "--push-ceiling",
        action="store_true",
        help="also the strongest push of water the free-standing robot could survive "
        "(0.5, 1, 1.5, 2 s and steady; ankle only, one step, one step at the hardware's limits, slip); "
        "--robot quadruped: the strongest steady current from each heading (slip, tip)",
    )
    add_robot_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    v = args.fluid_velocity
    if v is not None and not (math.isfinite(v) and abs(v) <= MAX_FLUID_VELOCITY_MPS):
        raise ParameterError(
            "--fluid-velocity", v, f"must be in [-{MAX_FLUID_VELOCITY_MPS:g}, {MAX_FLUID_VELOCITY_MPS:g}] m/s"
        )
    for flag, value, bound in (
        ("--thrust-x", args.thrust_x, MAX_THRUST_N),
        ("--thrust-z", args.thrust_z, MAX_THRUST_N),
        ("--walk-speed", args.walk_speed, MAX_WALK_SPEED_MPS),
    ):
        if value is not None and not (math.isfinite(value) and abs(value) <= bound):
            unit = "m/s" if flag == "--walk-speed" else "N"
            raise ParameterError(flag, value, f"must be in [-{bound:g}, {bound:g}] {unit}")
    if params.robot.model == "quadruped":
        return _quadruped(args, params, v)
    result = analyze(params, v).to_json_dict()
    if args.thrust_z is not None and args.thrust_z >= result["net_weight_n"]:
        raise ParameterError(
            "--thrust-z", args.thrust_z, f"must be < the net weight m g lambda ({result['net_weight_n']:g} N)"
        )
    extra = thrust_analysis(params, args.thrust_x, args.thrust_z, args.walk_speed)
    result.update(extra)
    if args.push_ceiling:
        from ..balance.ceiling import push_ceiling

        result.update(push_ceiling(params))
    if args.json:
        print(dumps(result))
        return 0
    rows = _ROWS + tuple(row for row in _THRUST_ROWS if row[0] in extra)
    _print_rows(result, rows)
    if args.push_ceiling:
        _print_ceiling(result)
    return 0


def _print_rows(result: dict[str, Any], rows: tuple[tuple[str, str, str], ...]) -> None:
    """``label  value unit`` per row (``rows``: key, label, unit), the labels aligned."""
    width = max(len(label) for _, label, _ in rows)
    for key, label, unit in rows:
        value = result[key]
        text = "—" if value is None else f"{value:.6g}"
        print(f"{label:<{width}}  {text:>12} {unit}")


def _print_ceiling(result: dict[str, object]) -> None:
    """The push ceiling as two small tables (m/s), one per push direction."""
    model: Any = result["push_ceiling_model"]
    print()
    print(
        f"push ceiling (docs/physics.md): the strongest push survived, m/s; today's step "
        f"{model['step_m']:.3g} m landing {model['step_land_s']:.3g} s after the push starts, the "
        f"hardware's up to {model['hardware_reach_m']:.3g} m at the hip's {model['hip_rate_rad_s']:.3g} rad/s"
    )
    directions = (
        ("push_ceiling", "from ahead (backward)"),
        ("push_ceiling_forward", "from behind (forward)"),
    )
    for key, title in directions:
        print(f"  {title:<24} {'ankle only':>10} {'one step':>9} {'hardware':>9} {'slip':>7}")
        rows: Any = result[key]
        for row in rows:
            d = "steady" if row["duration_s"] is None else f"{row['duration_s']:g} s"
            print(
                f"  {d:<24} {row['ankle_only_mps']:>10.3f} {row['one_step_mps']:>9.3f} "
                f"{row['one_step_hardware_mps']:>9.3f} {row['slip_mps']:>7.3f}"
            )


def _quadruped(args: argparse.Namespace, params: Any, v: float | None) -> int:
    """``analyze --robot quadruped``: the whole quadruped's pendulum (docs/quadruped.md, Ceilings)."""
    from ..quadruped.ceiling import current_ceilings, standing_pendulum

    for flag, value in (
        ("--thrust-x", args.thrust_x),
        ("--thrust-z", args.thrust_z),
        ("--walk-speed", args.walk_speed),
    ):
        if value is not None:
            raise ParameterError(flag, value, "not available with --robot quadruped (it has no thrusters)")
    uip = standing_pendulum(params).pendulum
    result: dict[str, Any] = {
        "robot": "quadruped",
        "net_weight_n": uip.net_weight_n,
        "apparent_mass_x_kg": float(uip.apparent_mass_xy[0]),
        "apparent_mass_y_kg": float(uip.apparent_mass_xy[1]),
        "com_height_m": uip.com_height,
        "slip_velocity_limit_mps": uip.slip_velocity_limit_heading(0.0),
        "slip_velocity_limit_y_mps": uip.slip_velocity_limit_heading(90.0),
        "uzmp_aux_m": None if v is None else float(uip.uzmp_aux_xy((v, 0.0))[0]),
    }
    if args.push_ceiling:
        result.update(current_ceilings(params))
    if args.json:
        print(dumps(result))
        return 0
    rows = (
        ("net_weight_n", "net weight (whole robot)", "N"),
        ("apparent_mass_x_kg", "apparent mass along x", "kg"),
        ("apparent_mass_y_kg", "apparent mass along y", "kg"),
        ("com_height_m", "CoM height, standing", "m"),
        ("slip_velocity_limit_mps", "slip limit along x (Eq 24, 3-D)", "m/s"),
        ("slip_velocity_limit_y_mps", "slip limit along y (Eq 24, 3-D)", "m/s"),
        ("uzmp_aux_m", "Uzmp_aux for the fluid velocity along x (Eq 14)", "m"),
    )
    _print_rows(result, rows)
    if args.push_ceiling:
        print()
        print(
            "strongest steady current held standing on four feet, m/s (docs/quadruped.md, Ceilings): "
            "toward the heading (0 deg: +x)"
        )
        print(f"  {'heading':>8} {'slip':>7} {'slip at margin':>15} {'tip':>7} {'tip, lean':>10}")
        for row in result["push_ceiling"]:
            print(
                f"  {row['heading_deg']:>6g} ° {row['slip_mps']:>7.3f} "
                f"{row['slip_at_friction_margin_mps']:>15.3f} {row['tip_mps']:>7.3f} "
                f"{row['tip_lean_mps']:>10.3f}"
            )
    return 0
