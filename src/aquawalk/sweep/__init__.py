"""Monte Carlo sweeps of pushes and model errors, on a local process pool or a Dask cluster.

``aquawalk sweep --config SWEEP.toml --out DIR`` is the command, and ``aquawalk.sweep(config,
out=DIR)`` the same in one call: this package is callable, as :func:`aquawalk.api.sweep`. The
parts are :func:`load_sweep_config` -> :func:`build_cases` -> :func:`run_sweep` with an engine
(:class:`LocalPoolEngine` or :class:`DaskEngine`). Scenario functions follow the contract in
:mod:`aquawalk.sweep.scenarios`.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any


class _CallablePackage(types.ModuleType):
    """This package, callable: ``aquawalk.sweep(...)`` is :func:`aquawalk.api.sweep` (the package
    and the function share the name ``aquawalk.sweep``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from ..api import sweep

        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage

if TYPE_CHECKING:
    from .cases import INPUT_COLUMNS, Case, build_cases
    from .config import DEFAULTS, SweepConfig, config_from_mapping, load_sweep_config
    from .engines import DaskEngine, Engine, LocalPoolEngine, default_workers
    from .pendulum import PushTrajectory, run_pendulum_case, simulate_push
    from .rowfile import COLUMNS, ROW_SCHEMA
    from .runner import StopRequest, SweepRun, check_outcome, execute_case, run_sweep
    from .scenarios import OUTCOME_COLUMNS, ScenarioFn, get_scenario, register_scenario, scenario_names
    from .store import RowStore
    from .summary import envelope, plot_envelope, plot_robustness, summarize, write_summary

#: where each name of the API lives: imported at its first use, so that a sweep's worker process,
#: which needs the case runner only, does not import the summary's plotting or the row store
_WHERE = {
    **dict.fromkeys(("INPUT_COLUMNS", "Case", "build_cases"), ".cases"),
    **dict.fromkeys(("DEFAULTS", "SweepConfig", "config_from_mapping", "load_sweep_config"), ".config"),
    **dict.fromkeys(("DaskEngine", "Engine", "LocalPoolEngine", "default_workers"), ".engines"),
    **dict.fromkeys(("PushTrajectory", "run_pendulum_case", "simulate_push"), ".pendulum"),
    **dict.fromkeys(("StopRequest", "SweepRun", "check_outcome", "execute_case", "run_sweep"), ".runner"),
    **dict.fromkeys(
        ("OUTCOME_COLUMNS", "ScenarioFn", "get_scenario", "register_scenario", "scenario_names"), ".scenarios"
    ),
    **dict.fromkeys(("COLUMNS", "ROW_SCHEMA"), ".rowfile"),
    "RowStore": ".store",
    **dict.fromkeys(
        ("envelope", "plot_envelope", "plot_robustness", "summarize", "write_summary"), ".summary"
    ),
}


def __getattr__(name: str) -> Any:
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(where, __name__), name)
    globals()[name] = value
    return value


__all__ = [
    "COLUMNS",
    "DEFAULTS",
    "INPUT_COLUMNS",
    "OUTCOME_COLUMNS",
    "ROW_SCHEMA",
    "Case",
    "DaskEngine",
    "Engine",
    "LocalPoolEngine",
    "PushTrajectory",
    "RowStore",
    "ScenarioFn",
    "StopRequest",
    "SweepConfig",
    "SweepRun",
    "build_cases",
    "check_outcome",
    "config_from_mapping",
    "default_workers",
    "envelope",
    "execute_case",
    "get_scenario",
    "load_sweep_config",
    "plot_envelope",
    "plot_robustness",
    "register_scenario",
    "run_pendulum_case",
    "run_sweep",
    "scenario_names",
    "simulate_push",
    "summarize",
    "write_summary",
]
