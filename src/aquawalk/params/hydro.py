"""The fluid and the trunk (hip) used by the Uzmp model; defaults from the paper's Table 2."""

from __future__ import annotations

from .base import Section, section, spec


@section
class FluidParams(Section):
    """The water the robot walks in."""

    SECTION = "fluid"

    density: float = spec(
        1000.0,
        unit="kg/m^3",
        doc="fluid density rho (a liquid: the twin is under water)",
        low=100.0,
        high=2.0e4,
    )
    gravity: float = spec(9.8, unit="m/s^2", doc="gravitational acceleration g", low=0.1, high=100.0)


@section
class BodyParams(Section):
    """The trunk (hip) of the robot as the Underwater Inverted Pendulum sees it (Table 2).

    ``linear_damping`` and ``quadratic_damping`` are magnitudes (>= 0): the drag force on a body
    moving at velocity u relative to still water is ``-(X_u + X_u|u| |u|) u`` (see
    :mod:`aquawalk.hydro.uip` for the sign convention).
    """

    SECTION = "body"

    mass: float = spec(4.0, unit="kg", doc="trunk mass m", low=0.01, high=1.0e4)
    added_mass: float = spec(4.2, unit="kg", doc="added (hydrodynamic) mass m' along x", low=0.0, high=1.0e4)
    com_height: float = spec(0.7, unit="m", doc="centre-of-mass height z", low=0.05, high=10.0)
    buoyancy_factor: float = spec(
        0.7,
        doc="lambda = 1 - rho/rho_body; net weight is m g lambda (about 0: neutrally buoyant)",
        low=1e-6,
        high=1.0,
    )
    linear_damping: float = spec(
        18.6, unit="N s/m", doc="linear damping X_u (a magnitude)", low=0.0, high=1.0e5
    )
    quadratic_damping: float = spec(
        134.4, unit="N s^2/m^2", doc="quadratic damping X_u|u| (a magnitude)", low=0.0, high=1.0e5
    )
    friction: float = spec(0.8, doc="static friction coefficient mu of the ground", low=0.01, high=10.0)
