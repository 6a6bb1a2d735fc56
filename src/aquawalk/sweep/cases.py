"""The cases of a sweep: the Cartesian grid of its axes, each a :class:`~aquawalk.sweep.case.Case`
with a stable ``case_id``."""

from __future__ import annotations

import itertools

from .case import INPUT_COLUMNS, Case
from .config import SweepConfig

__all__ = ["INPUT_COLUMNS", "Case", "build_cases"]


def build_cases(config: SweepConfig) -> list[Case]:
    """Every case of the grid, in a fixed order (push, duration, scales, reaction, seed)."""
    digest = config.params_digest
    grid = itertools.product(
        config.peak_velocity_mps,
        config.duration_s,
        config.added_mass_scale,
        config.damping_scale,
        config.buoyancy_scale,
        config.reaction,
        config.mount,
        config.planner_model,
        range(config.seeds),
        config.strategy,
    )
    return [
        Case(
            scenario=config.scenario,
            peak_velocity_mps=peak,
            duration_s=dur,
            added_mass_scale=ms,
            damping_scale=ds,
            buoyancy_scale=bs,
            reaction=reaction,
            mount=mount,
            planner_model=model,
            seed=seed,
            duration_after_s=config.duration_after_s,
            params_digest=digest,
            strategy=strategy,
            push_start_s=config.push_start_s,
        )
        for peak, dur, ms, ds, bs, reaction, mount, model, seed, strategy in grid
    ]
