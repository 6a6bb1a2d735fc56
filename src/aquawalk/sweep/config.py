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
    walk_speed_mps = [0.0]                # the "walk" scenario's gait speed, m/s (0: standing)
    thrust = [false]                      # [thrust] enabled (default: the parameters' own)
    current_heading_deg = [0.0]           # heading the current flows toward, deg (0: +x, 90: +y;
                                          # scenario "quadruped-current")
    seeds = 1                             # repetitions with different sensor-noise seeds
    duration_after_s = 8.0                # simulated time after the push ends, s
    push_start_s = 1.0                    # when the push reaches the robot (scenario recover), s

Each axis is a non-empty list of distinct values within the range of its field in
:class:`SweepTable` (validated by pydantic, as the parameter files are); ``seeds`` is an integer
in [1, 1000] and ``duration_after_s`` a number in [0, 600]. A controller may believe in no added
mass or no damping (scale 0), never in no buoyancy. Anything else (an unknown key, an empty
axis, a value of the wrong type or out of range) is rejected with a
:class:`~aquawalk.errors.ParameterError` naming ``sweep.KEY``; an unreadable file or invalid
TOML with a :class:`~aquawalk.errors.DataError`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..experiments.speed import MAX_WALK_SPEED_MPS
from ..params import Params, load_params, read_toml
from ..params.base import Section, section, spec

MAX_SEEDS = 1000
MAX_DURATION_AFTER_S = 600.0
#: Largest grid a sweep file may describe.
MAX_CASES = 100_000

#: The axes of the grid, in the order of the case table's columns.
AXES: tuple[str, ...] = (
    "peak_velocity_mps",
    "duration_s",
    "added_mass_scale",
    "damping_scale",
    "buoyancy_scale",
    "reaction",
    "strategy",
    "mount",
    "planner_model",
    "walk_speed_mps",
    "thrust",
    "current_heading_deg",
)
#: Axes added after sweeps were stored, with their default: left out of ``sweep.json`` at it, so
#: that those sweeps resume (their case ids leave them out too, :data:`~aquawalk.sweep.case.LATER_INPUTS`).
LATER_AXES: dict[str, tuple[Any, ...]] = {"current_heading_deg": (0.0,)}

#: Valid values of the string axes other than ``strategy``.
STR_AXES: dict[str, tuple[str, ...]] = {
    "mount": ("boom", "free"),
    "planner_model": ("full", "damping-only", "terrestrial", "whole"),
}


@section
class SweepTable(Section):
    """The ``[sweep]`` table as written in a sweep file (see the module docstring).

    The bounds are those beyond which no case is meaningful: a push of 5 m/s is 15 times the slip
    limit of Eq 24, and runs of hours would be allocated by mistake.
    """

    SECTION = "sweep"

    scenario: str = spec(
        "recover",
        doc="what each case runs: 'recover' (closed loop), 'pendulum' (reduced model) or a registered name",
    )
    params: str | None = spec(None, doc="parameter file, relative to the sweep file (none: the defaults)")
    peak_velocity_mps: tuple[float, ...] = spec(
        (-0.05, -0.1, -0.15, -0.2, -0.3),
        unit="m/s",
        doc="peak fluid velocity of the push",
        low=-5.0,
        high=5.0,
    )
    duration_s: tuple[float, ...] = spec(
        (0.5, 1.0, 2.0), unit="s", doc="duration of the push", low=0.0, low_open=True, high=600.0
    )
    added_mass_scale: tuple[float, ...] = spec(
        (1.0,), doc="controller's believed m' / true m' (0: it believes in no added mass)", low=0.0, high=10.0
    )
    damping_scale: tuple[float, ...] = spec(
        (1.0,), doc="controller's believed X_u, X_u|u| / true ones (0: no damping)", low=0.0, high=10.0
    )
    buoyancy_scale: tuple[float, ...] = spec(
        (1.0,), doc="controller's believed lambda / true lambda", low=0.0, low_open=True, high=10.0
    )
    reaction: tuple[bool, ...] = spec((True,), doc="reaction step (Eq 14) on or off")
    strategy: tuple[str, ...] = spec(("paper",), doc="balance strategies (aquawalk.control.strategies)")
    mount: tuple[str, ...] = spec(
        (), doc="mounts of the twin, 'boom' and/or 'free' (empty: the parameters' [robot] mount)"
    )
    planner_model: tuple[str, ...] = spec(
        ("full",), doc="the planner's model: 'full', 'damping-only' and/or 'terrestrial'"
    )
    walk_speed_mps: tuple[float, ...] = spec(
        (0.0,),
        unit="m/s",
        doc="mean speed of the walk --speed V gait ('walk' scenario; 0: standing, the other scenarios)",
        low=0.0,
        high=MAX_WALK_SPEED_MPS,
    )
    thrust: tuple[bool, ...] = spec(
        (), doc="[thrust] enabled: false and/or true (empty: the parameters' [thrust] enabled)"
    )
    current_heading_deg: tuple[float, ...] = spec(
        (0.0,),
        unit="deg",
        doc="heading the current flows toward, from +x (the walking direction; 90: +y), scenario "
        "'quadruped-current' (0: the other scenarios)",
        low=-360.0,
        high=360.0,
    )
    seeds: int = spec(1, doc="repetitions with different sensor-noise seeds", low=1, high=MAX_SEEDS)
    duration_after_s: float = spec(
        8.0, unit="s", doc="simulated time after the push ends", low=0.0, high=MAX_DURATION_AFTER_S
    )
    push_start_s: float = spec(
        1.0,
        unit="s",
        doc="when the push reaches the robot, from the start of the run (scenario 'recover'; later than "
        "the upstream sensor's lead distance / c, so that the sensor sees the whole push)",
        low=0.0,
        high=60.0,
    )

    def check(self) -> None:
        from .scenarios import scenario_names  # the registry imports this module

        if self.scenario not in scenario_names():
            raise ParameterError(
                "sweep.scenario", self.scenario, "must be one of " + ", ".join(map(repr, scenario_names()))
            )
        from ..control.strategies import STRATEGIES

        for i, name in enumerate(self.strategy):
            if name not in STRATEGIES:
                raise ParameterError(
                    f"sweep.strategy[{i}]", name, "must be one of " + ", ".join(map(repr, STRATEGIES))
                )
        for axis, valid in STR_AXES.items():
            for i, name in enumerate(getattr(self, axis)):
                if name not in valid:
                    raise ParameterError(
                        f"sweep.{axis}[{i}]", name, "must be one of " + ", ".join(map(repr, valid))
                    )
        if self.params == "":
            raise ParameterError("sweep.params", self.params, "must be the path of a TOML parameter file")
        n_cases = self.seeds
        for name in AXES:
            values = getattr(self, name)
            if name in ("mount", "thrust") and not values:
                continue  # the parameters' mount or [thrust] enabled: one value
            if not values:
                raise ParameterError(
                    f"sweep.{name}", [], "must be a non-empty list (an empty axis has no case)"
                )
            if len(set(values)) != len(values):
                raise ParameterError(f"sweep.{name}", list(values), "values must be distinct")
            n_cases *= len(values)
        if n_cases > MAX_CASES:
            raise ParameterError("sweep", n_cases, f"the grid has {n_cases} cases; at most {MAX_CASES}")


@section
class SweepFile(Section):
    """A sweep file: one ``[sweep]`` table."""

    sweep: SweepTable = dataclasses.field(default_factory=SweepTable)


#: Default value of every key of ``[sweep]`` (the example grid of the sweep specification).
DEFAULTS: dict[str, Any] = {
    f.name: list(f.default) if isinstance(f.default, tuple) else f.default
    for f in dataclasses.fields(SweepTable)
}

KNOWN_KEYS: tuple[str, ...] = tuple(DEFAULTS)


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
    walk_speed_mps: tuple[float, ...] = (0.0,)
    thrust: tuple[bool, ...] = (False,)
    current_heading_deg: tuple[float, ...] = (0.0,)
    seeds: int = 1
    duration_after_s: float = 8.0
    push_start_s: float = 1.0
    params: Params = dataclasses.field(default_factory=Params)
    params_path: str | None = None

    @property
    def n_cases(self) -> int:
        """Number of cases of the grid (product of the axis lengths times ``seeds``)."""
        n = self.seeds
        for name in AXES:
            n *= len(getattr(self, name))
        return n

    @property
    def params_digest(self) -> str:
        """A short hash of the full parameter set, stored with every case (with the push's start
        when it is not the default 1 s, so that the default's case ids are those of before)."""
        data: dict[str, Any] = self.params.to_dict()
        if self.push_start_s != 1.0:
            data = {**data, "sweep_push_start_s": self.push_start_s}
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        """The sweep as plain JSON types (axes, scenario, parameter digest and values)."""
        out: dict[str, Any] = {"scenario": self.scenario}
        for name in AXES:
            if LATER_AXES.get(name) == getattr(self, name):
                continue  # (absent at the default: sweeps stored before the axis resume)
            out[name] = list(getattr(self, name))
        out["seeds"] = self.seeds
        out["duration_after_s"] = self.duration_after_s
        if self.push_start_s != 1.0:  # (absent at the default: sweeps stored before it resume)
            out["push_start_s"] = self.push_start_s
        out["params_path"] = self.params_path
        out["params_digest"] = self.params_digest
        out["params"] = self.params.to_dict()
        return out


def config_from_mapping(data: Mapping[str, Any], base_dir: str | Path | None = None) -> SweepConfig:
    """Check a parsed sweep document ``{"sweep": {...}}``.

    A relative ``params`` path starts at ``base_dir`` (the sweep file's folder).
    """
    for key in data:
        if key != "sweep":
            raise ParameterError(key, data[key], "unknown table (a sweep file has one table, [sweep])")
    table = SweepFile.from_mapping(data).sweep

    params = Params()
    resolved: str | None = None
    if table.params is not None:
        path = Path(table.params)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        resolved = str(path)
        params = load_params(path)

    lam = params.body.buoyancy_factor
    for i, scale in enumerate(table.buoyancy_scale):
        if lam * scale > 1.0:  # a believed 1 - rho/rho_body above 1 is impossible
            raise ParameterError(
                f"sweep.buoyancy_scale[{i}]",
                scale,
                f"must be <= {1.0 / lam:.4g}: the believed buoyancy factor (true {lam:g}) cannot exceed 1",
            )
    axes = {name: getattr(table, name) for name in AXES}
    if not axes["mount"]:
        axes["mount"] = (params.robot.mount,)
    if not axes["thrust"]:
        axes["thrust"] = (params.thrust.enabled,)
    return SweepConfig(
        scenario=table.scenario,
        seeds=table.seeds,
        duration_after_s=table.duration_after_s,
        push_start_s=table.push_start_s,
        params=params,
        params_path=resolved,
        **axes,
    )


def load_sweep_config(path: str | Path) -> SweepConfig:
    """Read and check a sweep file (TOML with one ``[sweep]`` table, every key optional)."""
    return config_from_mapping(read_toml(path, "sweep file"), base_dir=Path(path).parent)
