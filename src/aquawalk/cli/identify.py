"""``aquawalk identify``: added mass (free decay), damping (force-velocity), Table 1, the rig.

Sub-commands::

    aquawalk identify added-mass FILE.csv [FILE.csv ...] --spring-stiffness K --mass M
                                 [--volume V] [--density RHO] [--json] [--out DIR]
    aquawalk identify damping FILE.csv [--json] [--out DIR]
    aquawalk identify added-mass-table [--params FILE] [--json]
    aquawalk identify rig --out DIR [--trials N] [--seed S] [--params FILE] [--json]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..figures import save_figure
from .common import (
    add_figure_format_argument,
    add_overwrite_argument,
    add_params_argument,
    dumps,
    ensure_out_dir,
    params_from_args,
    seed_argument,
    write_json,
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("identify", help="identify added mass and damping (free decay, force-velocity, rig)")
    isub = p.add_subparsers(dest="identify_command", required=True, metavar="SUBCOMMAND")

    am = isub.add_parser("added-mass", help="added mass from free-decay trials (Eq 19-23, Figs 15-16)")
    am.add_argument("files", nargs="+", metavar="FILE.csv", help="one trial per file, columns t,y (s, m)")
    am.add_argument(
        "--spring-stiffness", type=float, required=True, metavar="K", help="spring stiffness (N/m)"
    )
    am.add_argument(
        "--mass", type=float, required=True, metavar="M", help="mass on the spring, m of Eq 23 (kg)"
    )
    am.add_argument("--volume", type=float, metavar="V", help="displaced volume (m^3), for C_m (Eq 19)")
    am.add_argument(
        "--density",
        type=float,
        default=1000.0,
        metavar="RHO",
        help="water density, kg/m^3 (default: %(default)g)",
    )
    am.add_argument("--json", action="store_true", help="print one JSON object")
    am.add_argument("--out", metavar="DIR", help="write added_mass.png and added_mass_trials.csv here")
    add_overwrite_argument(am)
    add_figure_format_argument(am)
    am.set_defaults(func=run_added_mass)

    dm = isub.add_parser("damping", help="X_u and X_u|u| from force-velocity data (Fig 18)")
    dm.add_argument("file", metavar="FILE.csv", help="columns v,force (m/s, N), force along the flow")
    dm.add_argument("--json", action="store_true", help="print one JSON object")
    dm.add_argument("--out", metavar="DIR", help="write damping.png and damping_fit.csv here")
    add_overwrite_argument(dm)
    add_figure_format_argument(dm)
    dm.set_defaults(func=run_damping)

    tb = isub.add_parser("added-mass-table", help="Table 1: mass and added mass per body, with C_m checks")
    add_params_argument(tb)
    tb.add_argument("--json", action="store_true", help="print one JSON object")
    tb.set_defaults(func=run_table)

    rg = isub.add_parser("rig", help="simulate the Fig 14 rig and a towing sweep, identify them back")
    add_params_argument(rg)
    rg.add_argument("--out", required=True, metavar="DIR", help="folder for the trial CSVs, figures, summary")
    add_overwrite_argument(rg)
    rg.add_argument(
        "--trials",
        type=int,
        default=10,
        metavar="N",
        help="number of free-decay trials (default: %(default)s)",
    )
    rg.add_argument(
        "--seed", type=seed_argument, default=0, metavar="S", help="random seed, >= 0 (default: %(default)s)"
    )
    rg.add_argument("--json", action="store_true", help="print the round-trip summary as JSON")
    add_figure_format_argument(rg)
    rg.set_defaults(func=run_rig_command)


#: practical ranges of the rig's constants (far beyond any rig, and small enough for the fit)
RIG_RANGES: dict[str, tuple[float, float, str]] = {
    "--spring-stiffness": (1e-3, 1e9, "N/m"),
    "--mass": (1e-6, 1e6, "kg"),
    "--volume": (1e-9, 1e3, "m^3"),
    "--density": (1.0, 2e4, "kg/m^3"),
}


def _positive(name: str, value: float | None, unit: str) -> None:
    lo, hi, _ = RIG_RANGES[name]
    if value is not None and not (math.isfinite(value) and lo <= value <= hi):
        raise ParameterError(name, value, f"must be in [{lo:g}, {hi:g}] {unit}")


def run_added_mass(args: argparse.Namespace) -> int:
    from ..identify import identify_added_mass, plot_added_mass, read_decay_csv

    _positive("--spring-stiffness", args.spring_stiffness, "N/m")
    _positive("--mass", args.mass, "kg")
    _positive("--volume", args.volume, "m^3")
    _positive("--density", args.density, "kg/m^3")
    records = [read_decay_csv(f) for f in args.files]
    result = identify_added_mass(records, args.spring_stiffness, args.mass, args.volume, args.density)
    if args.out is not None:
        out = ensure_out_dir(args.out, overwrite=args.overwrite)
        save_figure(plot_added_mass(result, records), out / "added_mass", args.figure_format)
        result.to_csv(out / "added_mass_trials.csv")
    if args.json:
        print(dumps(result.to_json_dict()))
        return 0
    print(
        f"{'file':<28} {'zeta':>8} {'w_d rad/s':>10} {'w_n rad/s':>10} "
        f"{'m_prime kg':>11} {'C_m':>7} {'R^2':>8}"
    )
    for tr in result.trials:
        cm = "—" if tr.added_mass_coefficient is None else f"{tr.added_mass_coefficient:.4f}"
        f = tr.fit
        print(
            f"{Path(tr.file).name:<28} {f.damping_ratio:8.5f} {f.damped_frequency_rad_s:10.5f} "
            f"{f.natural_frequency_rad_s:10.5f} {tr.added_mass_kg:11.5f} {cm:>7} {f.r_squared:8.5f}"
        )
    print(f"mean m' = {result.mean_added_mass_kg:.5g} kg, std {_fmt(result.std_added_mass_kg)} kg")
    if result.mean_added_mass_coefficient is not None:
        print(
            f"mean C_m = {result.mean_added_mass_coefficient:.5g}, "
            f"std {_fmt(result.std_added_mass_coefficient)}"
        )
    return 0


def run_damping(args: argparse.Namespace) -> int:
    from ..identify import fit_damping, plot_damping, read_force_velocity_csv

    record = read_force_velocity_csv(args.file)
    fit = fit_damping(record)
    if args.out is not None:
        out = ensure_out_dir(args.out, overwrite=args.overwrite)
        save_figure(plot_damping(fit, record), out / "damping", args.figure_format)
        fit.to_csv(out / "damping_fit.csv")
    if args.json:
        print(dumps(fit.to_json_dict()))
        return 0
    lo, hi = fit.linear_damping_ci
    print(f"X_u     = {fit.linear_damping:.5g} N s/m      (95 % interval {lo:.5g} .. {hi:.5g})")
    lo, hi = fit.quadratic_damping_ci
    print(f"X_u|u|  = {fit.quadratic_damping:.5g} N s^2/m^2  (95 % interval {lo:.5g} .. {hi:.5g})")
    print(f"R^2     = {fit.r_squared:.6f} over {fit.n_points} points")
    return 0


def run_table(args: argparse.Namespace) -> int:
    from ..identify import added_mass_table, robot_bodies

    params = params_from_args(args)
    table = added_mass_table(params)
    if args.json:
        print(dumps(table.to_json_dict()))
        return 0
    print(f"{'body':<6} {'m kg':>7} {'m_prime kg':>11} {'m+m_prime kg':>13} {'C_m':>7} {'geometric C_m':>14}")
    for b in table.bodies:
        print(
            f"{b.name:<6} {b.mass_kg:7.3f} {b.added_mass_kg:11.3f} {b.total_kg:13.3f} "
            f"{b.added_mass_coefficient:7.3f} {b.geometric_estimate:14.3f}"
        )
    print(f"{'sum':<6} {'':>7} {'':>11} {table.total_kg:13.3f}")
    for b in robot_bodies(params):
        print(f"  {b.name}: {b.geometric_method}")
    return 0


def run_rig_command(args: argparse.Namespace) -> int:
    from ..identify import plot_added_mass, plot_damping, read_decay_csv, read_force_velocity_csv, run_rig

    if not 1 <= args.trials <= 1000:
        raise ParameterError("--trials", args.trials, "must be an integer in [1, 1000]")
    params = params_from_args(args)
    out = ensure_out_dir(args.out, overwrite=args.overwrite)
    rt = run_rig(out, args.trials, args.seed, params)
    records = [read_decay_csv(f) for f in rt.trial_files]
    fmt = args.figure_format
    save_figure(plot_added_mass(rt.added_mass, records), out / "added_mass", fmt)
    save_figure(plot_damping(rt.damping, read_force_velocity_csv(rt.towing_file)), out / "damping", fmt)
    rt.added_mass.to_csv(out / "added_mass_trials.csv")
    rt.damping.to_csv(out / "damping_fit.csv")
    summary: dict[str, Any] = rt.to_json_dict()
    write_json(out / "rig_summary.json", summary)
    if args.json:
        print(dumps(summary))
        return 0
    print(
        f"added mass: true {summary['true_added_mass_kg']:.5g} kg, "
        f"identified {summary['mean_added_mass_kg']:.5g} kg "
        f"(error {1e3 * summary['added_mass_error_kg']:+.3g} g, "
        f"{100 * summary['added_mass_relative_error']:+.3g} %)"
    )
    print(
        f"damping ratio: true {summary['true_damping_ratio']:.5g}, "
        f"identified {summary['mean_damping_ratio']:.5g}; "
        f"w_d: true {summary['true_damped_frequency_rad_s']:.5g}, "
        f"identified {summary['mean_damped_frequency_rad_s']:.5g} rad/s"
    )
    print(
        f"X_u: true {summary['true_linear_damping']:.5g}, identified {summary['linear_damping']:.5g} N s/m; "
        f"X_u|u|: true {summary['true_quadratic_damping']:.5g}, "
        f"identified {summary['quadratic_damping']:.5g} N s^2/m^2"
    )
    print(f"files and figures: {out}")
    return 0


def _fmt(x: float | None) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.3g}"
