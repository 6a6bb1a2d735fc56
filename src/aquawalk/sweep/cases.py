"""The cases of a sweep: the Cartesian grid of its axes, each a :class:`~aquawalk.sweep.case.Case`
with a stable ``case_id``."""

from __future__ import annotations

import itertools

from .case import INPUT_COLUMNS, Case
from .config import SweepConfig

__all__ = ["INPUT_COLUMNS", "Case", "build_cases"]


def build_cases(config: SweepConfig) -> list[Case]:
    """Every case of the grid, in a fixed order (push, duration, scales, reaction, mount, planner model,
    seed, strategy, walk speed, thrust, current heading)."""
    digest = config.params_digest
    # two products (typed: itertools.product's overloads stop at 10 axes), in the same order
    head = itertools.product(
        config.peak_velocity_mps,
        config.duration_s,
        config.added_mass_scale,
        config.damping_scale,
        config.buoyancy_scale,
        config.reaction,
    )
    tail = list(
        itertools.product(
            config.mount,
            config.planner_model,
            range(config.seeds),
            config.strategy,
            config.walk_speed_mps,
            config.thrust,
            config.current_heading_deg,
        )
    )
    grid = ((*h, *t) for h in head for t in tail)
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
            walk_speed_mps=speed,
            thrust=thrust,
            push_start_s=config.push_start_s,
            current_heading_deg=heading,
        )
        for peak, dur, ms, ds, bs, reaction, mount, model, seed, strategy, speed, thrust, heading in grid
    ]
