"""``aquawalk plan``: the walking pattern (CoM from the Uzmp reference), with a reaction step."""

from __future__ import annotations

import argparse
from typing import Any

from .common import (
    add_figure_format_argument,
    add_overwrite_argument,
    add_params_argument,
    dumps,
    ensure_out_dir,
    params_from_args,
)
from .experiments import PLANNER_METHODS


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("plan", help="plan the CoM for the default gait, a Uzmp reference or a push of water")
    add_params_argument(p)
    p.add_argument(
        "--method", choices=PLANNER_METHODS, default="mpc", help="pattern generator (default: mpc)"
    )
    p.add_argument("--zmp-ref", metavar="CSV", help="columns t,uzmp_ref (s, m) sampled at the method's dt")
    p.add_argument(
        "--fluid-velocity-csv",
        metavar="CSV",
        help="columns t,v (s, m/s): fluid velocity along x at the trunk",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (plan.csv, plan.png)")
    add_overwrite_argument(p)
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    add_figure_format_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # the planners' imports (SciPy, matplotlib) when the command runs, not when any command starts
    from ..planning.factory import method_dt
    from ..planning.pipeline import plan_reaction, plan_reference, plan_walk
    from ..planning.plot import plot_plan
    from ..planning.series import read_series

    params = params_from_args(args)
    dt = method_dt(params, args.method)
    ref = read_series(args.zmp_ref, ("t", "uzmp_ref"), dt=dt) if args.zmp_ref else None
    fluid = read_series(args.fluid_velocity_csv, ("t", "v")) if args.fluid_velocity_csv else None
    out = ensure_out_dir(args.out, overwrite=args.overwrite)
    disturbances: list[dict[str, Any]] | None = None
    if fluid is not None:
        base = (ref["t"], ref["uzmp_ref"]) if ref is not None else None
        plan, reaction = plan_reaction(params, fluid["t"], fluid["v"], args.method, reference=base)
        disturbances = [d.to_json_dict() for d in reaction.disturbances]
    elif ref is not None:
        plan = plan_reference(params, ref["t"], ref["uzmp_ref"], args.method)
    else:
        plan = plan_walk(params, args.method)
    _check_finite(plan)
    plan.to_csv(out / "plan.csv")
    from ..figures import save_figure

    figure = save_figure(plot_plan(plan), out / "plan", args.figure_format)
    summary: dict[str, Any] = dict(plan.summary())
    if disturbances is not None:
        summary["disturbances"] = disturbances
    if args.json:
        print(dumps(summary))
    else:
        print(f"plan: {out / 'plan.csv'} ({plan.n_samples} samples, {args.method}); figure: {figure}")
    return 0


def _check_finite(plan: Any) -> None:
    """A plan with a NaN or an infinity is an error, never a file (the inputs are bounded, so
    this does not happen with them; it guards the planner itself)."""
    import numpy as np

    from ..errors import SolverError

    for name, values in plan.columns().items():
        if name.startswith("support_") or name.startswith("foot_"):
            continue  # undefined (NaN) where no foot is on the floor, by design
        bad = np.flatnonzero(~np.isfinite(np.asarray(values, dtype=float)))
        if bad.size:
            t0 = float(plan.t[bad[0]])
            raise SolverError(
                f"the {plan.method} plan is not finite: {name} from t = {t0:g} s; the inputs drive the "
                "planner out of its range"
            )
