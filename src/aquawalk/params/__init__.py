"""Parameters of aquawalk: frozen dataclasses in SI units, validated by pydantic, loaded from TOML.

``load_params(path)`` merges a (possibly partial) TOML file over the defaults, which are the
paper's Table 2; unknown keys are rejected by name and every value is range-checked.
``json_schema()`` describes a parameter file for editors.

To add a section: write a :class:`~aquawalk.params.base.Section` subclass decorated with
:func:`~aquawalk.params.base.section` in its own module and add it as a field of :class:`Params`
below (``dataclasses.field(default_factory=...)``) or of another section (``spec(...)``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Self

from .base import Section, Spec, adapter, section, spec
from .bridge import BridgeParams
from .control import ControlParams, OutcomeParams
from .current import CurrentParams
from .hydro import BodyParams, FluidParams
from .identification import IdentificationParams
from .planner import FootstepParams, GaitParams, MpcParams, PreviewParams, ReactionParams
from .quadruped import (
    QuadrupedActuatorParams,
    QuadrupedGaitParams,
    QuadrupedLegParams,
    QuadrupedParams,
    QuadrupedSensorParams,
)
from .robot import ActuatorParams, BoomParams, LegParams, RobotParams, SensorParams
from .sensor import ExtraSensorParams, UpstreamSensorParams
from .thrust import ThrustersParams, ThrustParams
from .tomlio import read_toml, to_toml

__all__ = [
    "ActuatorParams",
    "BodyParams",
    "BoomParams",
    "BridgeParams",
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
    "QuadrupedActuatorParams",
    "QuadrupedGaitParams",
    "QuadrupedLegParams",
    "QuadrupedParams",
    "QuadrupedSensorParams",
    "ReactionParams",
    "RobotParams",
    "Section",
    "SensorParams",
    "Spec",
    "ThrustParams",
    "ThrustersParams",
    "UpstreamSensorParams",
    "changed_fields",
    "defaults_toml",
    "json_schema",
    "load_params",
    "read_toml",
    "section",
    "spec",
]


@section
class Params(Section):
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
    bridge: BridgeParams = dataclasses.field(default_factory=BridgeParams)
    quadruped: QuadrupedParams = dataclasses.field(default_factory=QuadrupedParams)

    def with_overrides(self, **sections: Mapping[str, Any]) -> Self:
        """A copy with some keys changed, e.g. ``p.with_overrides(body={"mass": 3.0})``."""
        return self.from_mapping(sections, self)

    def value(self, name: str) -> Any:
        """The value of the dotted key ``name`` (``"robot.leg.mass"``)."""
        out: Any = self
        for part in name.split("."):
            out = getattr(out, part)
        return out

    def to_toml(self) -> str:
        """The full parameter set as commented TOML, readable back by :func:`load_params`."""
        return to_toml(self, "aquawalk parameters (SI units). Defaults: the paper's Table 2.")


def changed_fields(params: Params, names: Sequence[str]) -> list[str]:
    """Those of the dotted keys ``names`` whose value in ``params`` differs from the default."""
    defaults = Params()
    return [name for name in names if params.value(name) != defaults.value(name)]


def load_params(path: str | Path | None = None) -> Params:
    """Load parameters from a TOML file merged over the defaults (``None``: the defaults)."""
    if path is None:
        return Params()
    return Params.from_mapping(read_toml(path, "parameter file"))


def defaults_toml() -> str:
    """The default parameters as a commented TOML document."""
    return Params().to_toml()


def json_schema() -> dict[str, Any]:
    """A JSON Schema of a parameter file (every key optional; its default, unit and range shown)."""
    schema: dict[str, Any] = adapter(Params).json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "aquawalk parameter file"
    return schema
