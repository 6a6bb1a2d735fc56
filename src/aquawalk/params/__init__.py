"""Parameters of aquawalk: frozen dataclasses in SI units, loaded from TOML.

``load_params(path)`` merges a (possibly partial) TOML file over the defaults, which are the
paper's Table 2; unknown keys are rejected by name and every value is range-checked.

To add a section: write a :class:`~aquawalk.params.base.Section` subclass in its own module
and add it as a field of :class:`Params` below.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

from ..errors import DataError, ParameterError
from .base import Section, Spec, spec
from .control import ControlParams, OutcomeParams
from .current import CurrentParams
from .hydro import BodyParams, FluidParams
from .identification import IdentificationParams
from .planner import FootstepParams, GaitParams, MpcParams, PreviewParams, ReactionParams
from .robot import ActuatorParams, BoomParams, LegParams, RobotParams, SensorParams
from .sensor import ExtraSensorParams, UpstreamSensorParams
from .thrust import ThrustersParams, ThrustParams

__all__ = [
    "ActuatorParams",
    "BodyParams",
    "BoomParams",
    "ControlParams",
    "CurrentParams",
    "ExtraSensorParams",
    "FluidParams",
    "FootstepParams",
    "GaitParams",
    "IdentificationParams",
    "LegParams",
    "MpcParams",
    "OutcomeParams",
    "Params",
    "PreviewParams",
    "ReactionParams",
    "RobotParams",
    "Section",
    "SensorParams",
    "Spec",
    "ThrustParams",
    "ThrustersParams",
    "UpstreamSensorParams",
    "defaults_toml",
    "load_params",
    "read_toml",
    "spec",
]


@dataclasses.dataclass(frozen=True)
class Params:
    """Every parameter of aquawalk, one section per subsystem."""

    fluid: FluidParams = dataclasses.field(default_factory=FluidParams)
    body: BodyParams = dataclasses.field(default_factory=BodyParams)
    mpc: MpcParams = dataclasses.field(default_factory=MpcParams)
    preview: PreviewParams = dataclasses.field(default_factory=PreviewParams)
    robot: RobotParams = dataclasses.field(default_factory=RobotParams)
    current: CurrentParams = dataclasses.field(default_factory=CurrentParams)
    gait: GaitParams = dataclasses.field(default_factory=GaitParams)
    reaction: ReactionParams = dataclasses.field(default_factory=ReactionParams)
    footstep: FootstepParams = dataclasses.field(default_factory=FootstepParams)
    sensor: ExtraSensorParams = dataclasses.field(default_factory=ExtraSensorParams)
    control: ControlParams = dataclasses.field(default_factory=ControlParams)
    outcome: OutcomeParams = dataclasses.field(default_factory=OutcomeParams)
    identification: IdentificationParams = dataclasses.field(default_factory=IdentificationParams)
    thrust: ThrustParams = dataclasses.field(default_factory=ThrustParams)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if not isinstance(getattr(self, f.name), Section):
                raise ParameterError(f.name, getattr(self, f.name), "must be a parameter section")

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], base: Self | None = None) -> Self:
        """Merge a nested mapping (a parsed TOML document) over ``base`` (default: defaults)."""
        base = base if base is not None else cls()
        sections = {f.name for f in dataclasses.fields(cls)}
        changes: dict[str, Any] = {}
        for key, value in data.items():
            if key not in sections:
                known = ", ".join(sorted(sections))
                raise ParameterError(key, value, f"unknown section (known sections: {known})")
            if not isinstance(value, Mapping):
                raise ParameterError(key, value, "must be a table")
            current: Section = getattr(base, key)
            changes[key] = type(current).from_mapping(value, current)
        return dataclasses.replace(base, **changes)

    def with_overrides(self, **sections: Mapping[str, Any]) -> Self:
        """A copy with some keys changed, e.g. ``p.with_overrides(body={"mass": 3.0})``."""
        return self.from_mapping(sections, self)

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name).to_dict() for f in dataclasses.fields(self)}

    def to_toml(self) -> str:
        """The full parameter set as commented TOML, readable back by :func:`load_params`."""
        lines = ["# aquawalk parameters (SI units). Defaults: the paper's Table 2.", ""]
        for f in dataclasses.fields(self):
            lines.extend(getattr(self, f.name).toml_lines())
            lines.append("")
        return "\n".join(lines)


def read_toml(path: str | Path, kind: str) -> dict[str, Any]:
    """Parse the TOML file ``path``; ``kind`` ("parameter file", "sweep file") names it in errors.

    Every failure (missing, unreadable, not UTF-8, not TOML) is a :class:`DataError` naming the file.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise DataError(str(p), f"cannot read {kind} ({err.strerror})") from err
    except UnicodeDecodeError as err:
        raise DataError(str(p), f"not a UTF-8 text file (a {kind} is TOML text)") from err
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise DataError(str(p), f"invalid TOML: {err}") from err


def load_params(path: str | Path | None = None) -> Params:
    """Load parameters from a TOML file merged over the defaults (``None``: the defaults)."""
    if path is None:
        return Params()
    return Params.from_mapping(read_toml(path, "parameter file"))


def defaults_toml() -> str:
    """The default parameters as a commented TOML document."""
    return Params().to_toml()
