"""Ablation of the paper's central claim: does the planner need the full Uzmp (Eq 8)?

Walk and recover with the planner believing ``full`` (the Uzmp: buoyancy, added mass, linear and
quadratic damping), ``damping-only`` (Kojio et al.: the terrestrial ZMP plus quadratic damping;
no added mass, no buoyancy) and ``terrestrial`` (Kajita's cart-table ZMP), and recover with the
reaction step on and off; and, beyond the paper, recover with the sensed flow's Uzmp shift fed
forward into the planner's reference (``ControllerConfig.fluid_feedforward``). The plant is always
the full twin. Whatever the simulation shows is
reported; nothing is assumed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from ..control.controller import ControllerConfig
from ..params import Params
from ..planning.planner import PLANNER_MODELS
from .metrics import cop_inside_support_fraction, uzmp_inside_support_fraction, uzmp_rms_error
from .recover import max_uzmp_error, run_recover
from .runner import LoopRun
from .walk import run_walk


@dataclasses.dataclass(frozen=True)
class AblationRow:
    """One run of the ablation (SI units)."""

    experiment: str
    planner_model: str
    reaction: bool
    fell: bool
    fall_reason: str | None
    uzmp_rms_error_m: float
    max_uzmp_error_m: float
    uzmp_inside_support_fraction: float
    max_foot_slip_m: float
    recovery_times_s: tuple[float | None, ...]
    distance_m: float | None
    #: the run was stopped by a signal (the ablation stops after it)
    interrupted: bool = False
    #: ``[robot] mount`` of the twin, and the share of loaded samples whose measured centre of
    #: pressure lies inside the loaded soles (:func:`~.metrics.cop_inside_support_fraction`)
    mount: str = "boom"
    cop_inside_support_fraction: float = float("nan")

    def to_json_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["recovery_times_s"] = list(self.recovery_times_s)
        return d


def _row(
    experiment: str,
    model: str,
    reaction: bool,
    run: LoopRun,
    recovery_times_s: tuple[float | None, ...] = (),
    distance_m: float | None = None,
) -> AblationRow:
    log = run.log
    return AblationRow(
        experiment=experiment,
        planner_model=model,
        reaction=reaction,
        fell=run.fell,
        fall_reason=run.fall_reason,
        uzmp_rms_error_m=uzmp_rms_error(log),
        max_uzmp_error_m=max_uzmp_error(log),
        uzmp_inside_support_fraction=uzmp_inside_support_fraction(log),
        max_foot_slip_m=run.max_foot_slip_m,
        recovery_times_s=recovery_times_s,
        distance_m=distance_m,
        interrupted=run.interrupted,
        mount=run.mount,
        cop_inside_support_fraction=cop_inside_support_fraction(log),
    )


#: number of closed-loop runs of :func:`run_ablation`: a walk per model, then five recoveries
ABLATION_RUNS = len(PLANNER_MODELS) + len(PLANNER_MODELS) + 2


def run_ablation(
    params: Params,
    *,
    walk_duration_s: float = 20.0,
    recover_duration_s: float = 12.0,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> list[AblationRow]:
    """Walk with each planner model; recover with each, without the reaction, and with feed-forward.

    ``progress``, if given, is called with the simulated time (s) summed over the runs so far.
    A run stopped by Ctrl-C (or another signal) ends the ablation: the rows so far are returned,
    the last one with ``interrupted`` set."""
    rows: list[AblationRow] = []
    done = 0.0

    def tick(base: float) -> Callable[[float], None] | None:
        return None if progress is None else (lambda t: progress(base + t))

    for model in PLANNER_MODELS:
        w = run_walk(
            params,
            duration_s=walk_duration_s,
            config=ControllerConfig(planner_model=model),
            seed=seed,
            progress=tick(done),
        )
        done += walk_duration_s
        x = w.run.log["x"]
        rows.append(_row("walk", model, True, w.run, distance_m=float(x[-1] - x[0]) if x.size else None))
        if w.run.interrupted:
            return rows
    cases = [(m, True, False) for m in PLANNER_MODELS] + [("full", False, False), ("full", True, True)]
    for model, reaction, feedforward in cases:
        cfg = ControllerConfig(planner_model=model, reaction=reaction, fluid_feedforward=feedforward)
        r = run_recover(params, duration_s=recover_duration_s, config=cfg, seed=seed, progress=tick(done))
        done += recover_duration_s
        name = "recover + fluid feed-forward" if feedforward else "recover"
        rows.append(_row(name, model, reaction, r.run, tuple(d.recovered_at_s for d in r.disturbances)))
        if r.run.interrupted:
            break
    return rows
