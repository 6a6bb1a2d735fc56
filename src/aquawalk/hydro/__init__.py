"""Hydrodynamic models: the Underwater Inverted Pendulum and the underwater ZMP."""

from .uip import (
    LinearUzmp,
    StateSpace,
    UipTrajectory,
    UnderwaterPendulum,
    current_velocity,
    damping_force,
    discretize_zoh,
    heading_unit,
    horizontal_damping_force,
)

__all__ = [
    "LinearUzmp",
    "StateSpace",
    "UipTrajectory",
    "UnderwaterPendulum",
    "current_velocity",
    "damping_force",
    "discretize_zoh",
    "heading_unit",
    "horizontal_damping_force",
]
