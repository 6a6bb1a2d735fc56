"""The ``[sweep]`` table of a sweep file: the axes of a Cartesian grid of pushes and model errors.

Every key is optional; the defaults are those of :data:`DEFAULTS`::

    [sweep]
    scenario = "recover"                  # "recover" (closed loop) or "pendulum" (reduced model),
                                          # or any name added with scenarios.register_scenario
    params = "robot.toml"                 # optional parameter file, relative to the sweep file
    peak_velocity_mps = [-0.05, -0.1, -0.15, -0.2, -0.3]   # peak fluid velocity of the push, m/s
    duration_s = [0.5, 1.0, 2.0]          # duration of the push, s
    added_mass_scale = [1.0]              # controller's believed m' / true m'
    damping_scale = [1.0]                 # controller's believed X_u, X_u|u| / true ones
    buoyancy_scale = [1.0]                # controller's believed lambda / true lambda
    reaction = [true]                     # reaction step (Eq 14) on or off
    strategy = ["paper"]                  # balance strategies (aquawalk.control.strategies)
    mount = ["boom"]                      # "boom" and/or "free" (default: the parameters' mount)
    planner_model = ["full"]              # "full", "damping-only", "terrestrial"
    seeds = 1                             # repetitions with different sensor-noise seeds
    duration_after_s = 8.0                # simulated time after the push ends, s

Each axis is a non-empty list of distinct values; ``seeds`` is an integer >= 1 and
``duration_after_s`` a number >= 0. Anything else (an unknown key, an empty axis, a value of
the wrong type or out of range) is rejected with a :class:`~aquawalk.errors.ParameterError`
naming ``sweep.KEY``; an unreadable file or invalid TOML with a :class:`~aquawalk.errors.DataError`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..params import Params, load_params, read_toml

#: Float axes of the grid with their valid ranges ``(low, low_open)``; ``None``: any finite value.
FLOAT_AXES: dict[str, tuple[float, bool] | None] = {
    "peak_velocity_mps": None,
    "duration_s": (0.0, True),
    "added_mass_scale": (0.0, True),
    "damping_scale": (0.0, True),
    "buoyancy_scale": (0.0, True),
}

#: String axes of the grid with their valid values.
STR_AXES: dict[str, tuple[str, ...]] = {
    "mount": ("boom", "free"),
    "planner_model": ("full", "damping-only", "terrestrial"),
}

#: Default value of every key of ``[sweep]`` (the example grid of the sweep specification).
DEFAULTS: dict[str, Any] = {
    "scenario": "recover",
    "params": None,
    "peak_velocity_mps": [-0.05, -0.1, -0.15, -0.2, -0.3],
    "duration_s": [0.5, 1.0, 2.0],
    "added_mass_scale": [1.0],
    "damping_scale": [1.0],
    "buoyancy_scale": [1.0],
    "reaction": [True],
    "strategy": ["paper"],
    "mount": None,
    "planner_model": ["full"],
    "seeds": 1,
    "duration_after_s": 8.0,
}

KNOWN_KEYS: tuple[str, ...] = tuple(DEFAULTS)

#: Largest magnitude of each float axis: beyond these no case is meaningful (a push of 5 m/s is
#: 15 times the slip limit of Eq 24), and runs of hours would be allocated by mistake.
AXIS_MAGNITUDE_LIMIT: dict[str, float] = {
    "peak_velocity_mps": 5.0,
    "duration_s": 600.0,
    "added_mass_scale": 10.0,
    "damping_scale": 10.0,
    "buoyancy_scale": 10.0,
}
MAX_SEEDS = 1000
MAX_DURATION_AFTER_S = 600.0
#: Largest grid a sweep file may describe.
MAX_CASES = 100_000


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    """A checked sweep: the grid axes, the scenario and the parameters every case runs with."""

    scenario: str = "recover"
    peak_velocity_mps: tuple[float, ...] = (-0.05, -0.1, -0.15, -0.2, -0.3)
    duration_s: tuple[float, ...] = (0.5, 1.0, 2.0)
    added_mass_scale: tuple[float, ...] = (1.0,)
    damping_scale: tuple[float, ...] = (1.0,)
    buoyancy_scale: tuple[float, ...] = (1.0,)
    reaction: tuple[bool, ...] = (True,)
    strategy: tuple[str, ...] = ("paper",)
    mount: tuple[str, ...] = ("boom",)
    planner_model: tuple[str, ...] = ("full",)
    seeds: int = 1
    duration_after_s: float = 8.0
    params: Params = dataclasses.field(default_factory=Params)
    params_path: str | None = None

    @property
    def n_cases(self) -> int:
        """Number of cases of the grid (product of the axis lengths times ``seeds``)."""
        n = self.seeds
        for name in (*FLOAT_AXES, "reaction", "strategy", *STR_AXES):
            n *= len(getattr(self, name))
        return n

    @property
    def params_digest(self) -> str:
        """A short hash of the full parameter set, stored with every case."""
        text = json.dumps(self.params.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        """The sweep as plain JSON types (axes, scenario, parameter digest and values)."""
        out: dict[str, Any] = {"scenario": self.scenario}
        for name in (*FLOAT_AXES, "reaction", "strategy", *STR_AXES):
            out[name] = list(getattr(self, name))
        out["seeds"] = self.seeds
        out["duration_after_s"] = self.duration_after_s
        out["params_path"] = self.params_path
        out["params_digest"] = self.params_digest
        out["params"] = self.params.to_dict()
        return out


def _float_axis(key: str, value: Any) -> tuple[float, ...]:
    rng = FLOAT_AXES[key]
    valid = "must be a non-empty list of distinct numbers" + (
        "" if rng is None else f" {'>' if rng[1] else '>='} {rng[0]:g}"
    )
    if not isinstance(value, list):
        raise ParameterError(f"sweep.{key}", value, valid)
    if not value:
        raise ParameterError(f"sweep.{key}", value, "must be a non-empty list (an empty axis has no case)")
    out: list[float] = []
    for i, item in enumerate(value):
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise ParameterError(f"sweep.{key}[{i}]", item, "must be a number")
        x = float(item)
        if not math.isfinite(x):
            raise ParameterError(f"sweep.{key}[{i}]", item, "must be finite")
        if rng is not None and (x < rng[0] or (rng[1] and x == rng[0])):
            raise ParameterError(f"sweep.{key}[{i}]", item, valid)
        limit = AXIS_MAGNITUDE_LIMIT[key]
        if abs(x) > limit:
            raise ParameterError(f"sweep.{key}[{i}]", item, f"must be at most {limit:g} in magnitude")
        out.append(x)
    if len(set(out)) != len(out):
        raise ParameterError(f"sweep.{key}", value, "values must be distinct")
    return tuple(out)


def _bool_axis(key: str, value: Any) -> tuple[bool, ...]:
    if not isinstance(value, list):
        raise ParameterError(f"sweep.{key}", value, "must be a non-empty list of true/false")
    if not value:
        raise ParameterError(f"sweep.{key}", value, "must be a non-empty list (an empty axis has no case)")
    for i, item in enumerate(value):
        if not isinstance(item, bool):
            raise ParameterError(f"sweep.{key}[{i}]", item, "must be true or false")
    if len(set(value)) != len(value):
        raise ParameterError(f"sweep.{key}", value, "values must be distinct")
    return tuple(value)


def _str_axis(key: str, value: Any) -> tuple[str, ...]:
    valid = STR_AXES[key]
    if not isinstance(value, list) or not value:
        raise ParameterError(
            f"sweep.{key}", value, "must be a non-empty list of " + ", ".join(map(repr, valid))
        )
    for i, item in enumerate(value):
        if item not in valid:
            raise ParameterError(f"sweep.{key}[{i}]", item, "must be one of " + ", ".join(map(repr, valid)))
    if len(set(value)) != len(value):
        raise ParameterError(f"sweep.{key}", value, "values must be distinct")
    return tuple(value)


def _strategy_axis(value: Any) -> tuple[str, ...]:
    from ..control.strategies import STRATEGIES

    valid = "must be a non-empty list of distinct names from " + ", ".join(map(repr, STRATEGIES))
    if not isinstance(value, list) or not value:
        raise ParameterError("sweep.strategy", value, valid)
    for i, item in enumerate(value):
        if item not in STRATEGIES:
            raise ParameterError(
                f"sweep.strategy[{i}]", item, "must be one of " + ", ".join(map(repr, STRATEGIES))
            )
    if len(set(value)) != len(value):
        raise ParameterError("sweep.strategy", value, "values must be distinct")
    return tuple(value)


def config_from_mapping(data: Mapping[str, Any], base_dir: str | Path | None = None) -> SweepConfig:
    """Check a parsed sweep document ``{"sweep": {...}}``.

    A relative ``params`` path starts at ``base_dir`` (the sweep file's folder).
    """
    for key in data:
        if key != "sweep":
            raise ParameterError(key, data[key], "unknown table (a sweep file has one table, [sweep])")
    table = data.get("sweep", {})
    if not isinstance(table, Mapping):
        raise ParameterError("sweep", table, "must be a table")
    for key, value in table.items():
        if key not in DEFAULTS:
            raise ParameterError(f"sweep.{key}", value, f"unknown key (known keys: {', '.join(KNOWN_KEYS)})")
    merged = {**DEFAULTS, **table}

    from .scenarios import scenario_names  # the registry imports this module

    scenario = merged["scenario"]
    if not isinstance(scenario, str) or scenario not in scenario_names():
        raise ParameterError(
            "sweep.scenario", scenario, "must be one of " + ", ".join(map(repr, scenario_names()))
        )

    seeds = merged["seeds"]
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= MAX_SEEDS:
        raise ParameterError("sweep.seeds", seeds, f"must be an integer in [1, {MAX_SEEDS}]")

    after = merged["duration_after_s"]
    if (
        isinstance(after, bool)
        or not isinstance(after, (int, float))
        or not math.isfinite(after)
        or not 0 <= after <= MAX_DURATION_AFTER_S
    ):
        raise ParameterError(
            "sweep.duration_after_s", after, f"must be a number in [0, {MAX_DURATION_AFTER_S:g}] (s)"
        )

    params_path = merged["params"]
    params = Params()
    resolved: str | None = None
    if params_path is not None:
        if not isinstance(params_path, str) or not params_path:
            raise ParameterError("sweep.params", params_path, "must be the path of a TOML parameter file")
        path = Path(params_path)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        resolved = str(path)
        params = load_params(path)

    axes: dict[str, Any] = {key: _float_axis(key, merged[key]) for key in FLOAT_AXES}
    lam = params.body.buoyancy_factor
    for i, scale in enumerate(axes["buoyancy_scale"]):
        if lam * scale > 1.0:  # a believed 1 - rho/rho_body above 1 is impossible
            raise ParameterError(
                f"sweep.buoyancy_scale[{i}]",
                scale,
                f"must be <= {1.0 / lam:.4g}: the believed buoyancy factor (true {lam:g}) cannot exceed 1",
            )
    strs = {
        "mount": _str_axis("mount", [params.robot.mount] if merged["mount"] is None else merged["mount"]),
        "planner_model": _str_axis("planner_model", merged["planner_model"]),
    }
    n_cases = seeds * len(strs["mount"]) * len(strs["planner_model"])
    strategies = _strategy_axis(merged["strategy"])
    n_cases *= len(strategies)
    for key in (*FLOAT_AXES, "reaction"):
        n_cases *= len(axes[key]) if key in axes else len(merged["reaction"])
    if n_cases > MAX_CASES:
        raise ParameterError("sweep", n_cases, f"the grid has {n_cases} cases; at most {MAX_CASES}")
    return SweepConfig(
        scenario=scenario,
        reaction=_bool_axis("reaction", merged["reaction"]),
        strategy=strategies,
        seeds=seeds,
        duration_after_s=float(after),
        params=params,
        params_path=resolved,
        mount=strs["mount"],
        planner_model=strs["planner_model"],
        **axes,
    )


def load_sweep_config(path: str | Path) -> SweepConfig:
    """Read and check a sweep file (TOML with one ``[sweep]`` table, every key optional)."""
    return config_from_mapping(read_toml(path, "sweep file"), base_dir=Path(path).parent)


def axis_values(config: SweepConfig) -> dict[str, Sequence[Any]]:
    """The axes of the grid in their fixed order (the order of the case table's columns)."""
    return {name: getattr(config, name) for name in (*FLOAT_AXES, "reaction", "strategy", *STR_AXES)}
