"""Scenarios a sweep can run: a registry ``name -> function(case, params) -> outcome columns``.

The contract of a scenario function ``fn(case: Case, params: Params) -> dict``:

* it is a module-level function (picklable by reference: it runs in worker processes, locally
  or on a Dask cluster) and is deterministic given ``case`` (``case.seed`` seeds its noise);
* it returns exactly the keys of :data:`OUTCOME_COLUMNS` (``wall_time_s`` may be left out: the
  runner then measures it)::

      fell              bool         the robot fell (see the scenario for what that means)
      fall_reason       str | None   a short word (None when it did not fall)
      recovered_at_s    float | None time from the start of the push to recovery; None if never
      step_back_m       float        signed x displacement of the reaction step (m, 0 if none)
      max_uzmp_error_m  float        largest |Uzmp - reference| during the run (m)
      max_slip_m        float        largest stance-foot slide (m)
      wall_time_s       float        wall-clock time of the case (s)

* it may add the keys of :data:`OPTIONAL_OUTCOME_COLUMNS` (each a finite number or None);
* it raises an exception for a case it cannot run (an :class:`~aquawalk.errors.AquawalkError`
  where the cause is known); the runner turns that into an error row and goes on.

``"pendulum"`` is the reduced model of :mod:`aquawalk.sweep.pendulum`; ``"recover"`` calls
``aquawalk.experiments.recover.run_recover_case(case, params)``, the closed loop on the MuJoCo twin,
imported when a case runs; ``"walk"`` walks the ``walk --speed`` gait at the case's
``walk_speed_mps`` with its ``thrust`` (:mod:`aquawalk.experiments.walk_sweep`);
``"quadruped-current"`` stands or walks the built-in quadruped in a steady current of speed
``|peak_velocity_mps|`` toward ``current_heading_deg`` (:mod:`aquawalk.quadruped.current_case`;
the seed is its sensors' noise). The biped's scenarios refuse a heading other
than 0 (:func:`check_planar`).

A scenario may come with a rough cost (``seconds_per_case``: the runner sends cheap cases to the
workers in chunks of about :data:`~aquawalk.sweep.runner.CHUNK_TARGET_S` of work) and a ``check``
``(config) -> None`` that raises :class:`~aquawalk.errors.AquawalkError` when the sweep's
parameters must fail every case of some setting (run before the first case starts).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from ..errors import AquawalkError, ParameterError
from ..params import Params
from .case import Case
from .pendulum import check_pendulum_sweep, run_pendulum_case

ScenarioFn = Callable[[Case, Params], dict[str, Any]]
#: ``check(config)`` with a :class:`~aquawalk.sweep.config.SweepConfig`
CheckFn = Callable[[Any], None]

#: Outcome columns every scenario returns, in table order.
OUTCOME_COLUMNS: tuple[str, ...] = (
    "fell",
    "fall_reason",
    "recovered_at_s",
    "step_back_m",
    "max_uzmp_error_m",
    "max_slip_m",
    "wall_time_s",
)
#: Outcome columns a scenario may return (null in the rows of those that do not):
#: ``trunk_speed_mps``, the trunk's mean speed over a walk's full steps (m/s; the ``walk``
#: scenario); ``max_com_plan_error_m``, the largest distance of the trunk's real CoM from the
#: plan's CoM reference over the run (m; the ``recover`` scenario)
OPTIONAL_OUTCOME_COLUMNS: tuple[str, ...] = ("trunk_speed_mps", "max_com_plan_error_m")


def check_planar(config: Any, scenario: str) -> None:
    """The biped's scenarios push along x only: ``current_heading_deg`` must be [0.0]."""
    headings = list(getattr(config, "current_heading_deg", (0.0,)))
    if headings != [0.0]:
        raise ParameterError(
            "sweep.current_heading_deg",
            headings,
            f"must be [0.0] for scenario '{scenario}' (the biped is planar, its pushes along x); "
            "a current from a heading is scenario 'quadruped-current'",
        )


def run_recover(case: Case, params: Params) -> dict[str, Any]:
    """The ``recover`` scenario: one push through the closed loop on the MuJoCo twin.

    Imported when a case runs, so that a sweep of the pendulum does not load MuJoCo.
    """
    from ..experiments.recover import run_recover_case

    return run_recover_case(case, params)


def check_recover(config: Any) -> None:
    """The ``recover`` scenario's checks of a sweep (see
    :func:`aquawalk.experiments.recover.check_recover_sweep`)."""
    from ..experiments.recover import check_recover_sweep

    check_planar(config, "recover")
    check_recover_sweep(config)


def run_walk(case: Case, params: Params) -> dict[str, Any]:
    """The ``walk`` scenario: one walk of the ``walk --speed`` gait at the case's ``walk_speed_mps``
    with its ``thrust`` (:mod:`aquawalk.experiments.walk_sweep`), imported when a case runs."""
    from ..experiments.walk_sweep import run_walk_case

    return run_walk_case(case, params)


def check_walk(config: Any) -> None:
    """The ``walk`` scenario's checks (:func:`aquawalk.experiments.walk_sweep.check_walk_sweep`)."""
    from ..experiments.walk_sweep import check_walk_sweep

    check_planar(config, "walk")
    check_walk_sweep(config)


def check_pendulum(config: Any) -> None:
    """The ``pendulum`` scenario's checks (:func:`aquawalk.sweep.pendulum.check_pendulum_sweep`)."""
    check_planar(config, "pendulum")
    check_pendulum_sweep(config)


def run_quadruped_current(case: Case, params: Params) -> dict[str, Any]:
    """The ``quadruped-current`` scenario: the built-in quadruped in a steady current toward the
    case's ``current_heading_deg`` (:mod:`aquawalk.quadruped.current_case`), imported when a case
    runs; the case's seed is its sensors' noise (:mod:`aquawalk.quadruped.sensing`)."""
    from ..quadruped.current_case import run_quadruped_current_case

    return run_quadruped_current_case(case, params)


def check_quadruped_current(config: Any) -> None:
    """The ``quadruped-current`` scenario's checks
    (:func:`aquawalk.quadruped.current_case.check_quadruped_current_sweep`)."""
    from ..quadruped.current_case import check_quadruped_current_sweep

    check_quadruped_current_sweep(config)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A registered scenario: its function, rough cost per case (s) and optional sweep check."""

    fn: ScenarioFn
    seconds_per_case: float = 1.0
    check: CheckFn | None = None


_REGISTRY: dict[str, Scenario] = {
    "recover": Scenario(run_recover, seconds_per_case=1.0, check=check_recover),
    "pendulum": Scenario(run_pendulum_case, seconds_per_case=0.001, check=check_pendulum),
    "walk": Scenario(run_walk, seconds_per_case=10.0, check=check_walk),
    "quadruped-current": Scenario(
        run_quadruped_current, seconds_per_case=10.0, check=check_quadruped_current
    ),
}


def register_scenario(
    name: str, fn: ScenarioFn, *, seconds_per_case: float = 1.0, check: CheckFn | None = None
) -> None:
    """Add (or replace) a scenario under ``name``; ``fn`` must be a module-level function.

    ``seconds_per_case``: a rough cost of one case (sets how many cases a worker gets at once);
    ``check``: raises for a sweep whose parameters must fail (see the module docstring).
    """
    _REGISTRY[name] = Scenario(fn, seconds_per_case=float(seconds_per_case), check=check)


def scenario_names() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def get_scenario(name: str) -> ScenarioFn:
    """The scenario function registered under ``name``."""
    return scenario_info(name).fn


def scenario_info(name: str) -> Scenario:
    """Everything registered under ``name``."""
    try:
        return _REGISTRY[name]
    except KeyError:
        known = ", ".join(repr(n) for n in _REGISTRY)
        raise AquawalkError(f"unknown scenario {name!r} (known: {known})") from None
