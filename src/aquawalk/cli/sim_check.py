"""``aquawalk sim-check``: physics checks of the generated MuJoCo model (see aquawalk.sim.checks).

Exit code 0 when every quantity is within 2 % of its expectation, the energy gain is within
numerical noise and MuJoCo raised no warning; 1 otherwise (the numbers are printed either way).
"""

from __future__ import annotations

import argparse

from ..sim.checks import SimCheck, run_checks
from .common import add_mount_argument, add_params_argument, dumps, params_from_args

RELATIVE_TOLERANCE = 0.02
ENERGY_TOLERANCE_J = 1e-6

_PAIRS = (
    ("net_weight_n", "expected_net_weight_n", "net weight on the floor", "N"),
    ("tow_drag_n", "expected_tow_drag_n", "tow drag at 0.1 m/s", "N"),
    ("apparent_mass_x_kg", "expected_apparent_mass_x_kg", "apparent mass along x", "kg"),
)


def failures(result: SimCheck) -> list[str]:
    """What is out of tolerance, one line each (empty: all checks pass)."""
    out = []
    for key, expected_key, label, unit in _PAIRS:
        value, expected = getattr(result, key), getattr(result, expected_key)
        if abs(value - expected) > RELATIVE_TOLERANCE * abs(expected):
            out.append(f"{label}: {value:.6g} {unit}, expected {expected:.6g} {unit} (more than 2 % off)")
    if not result.max_energy_gain_j <= ENERGY_TOLERANCE_J:
        out.append(f"energy gain {result.max_energy_gain_j:.3g} J above {ENERGY_TOLERANCE_J:g} J")
    out.extend(f"MuJoCo warning: {w}" for w in result.warnings)
    return out


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "sim-check", help="physics checks of the MuJoCo model (weight, drag, added mass, energy)"
    )
    add_params_argument(p)
    add_mount_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    result = run_checks(params)
    bad = failures(result)
    if args.json:
        print(dumps(result.to_json_dict() | {"mount": params.robot.mount}))
        return 1 if bad else 0
    for key, expected_key, label, unit in _PAIRS:
        value, expected = getattr(result, key), getattr(result, expected_key)
        rel = 100.0 * (value / expected - 1.0) if expected else float("nan")
        print(f"{label:<26} {value:>12.6g} {unit:<3} expected {expected:.6g}  ({rel:+.3f} %)")
    print(f"{'max energy gain':<26} {result.max_energy_gain_j:>12.3g} J")
    print(f"{'MuJoCo warnings':<26} {len(result.warnings):>12d}")
    for line in bad:
        print(f"FAIL: {line}")
    return 1 if bad else 0
