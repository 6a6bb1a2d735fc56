"""Ground truth of the twin, for logging and evaluation (never for the controller)."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class Truth:
    """Ground truth for logging and evaluation (never for the controller), SI units, world frame.

    ``trunk_*`` (2,) are (x, z) of the trunk's centre of mass; ``joint_*`` (4,) are
    ``Q1, Q2, L1, L2``; ``foot_position`` (2, 2) is the sole (ankle point) ``[foot, (x, z)]``;
    ``contact_force`` (2, 2) the floor's force on each foot ``[foot, (fx, fz)]``, N;
    ``current_*`` (3,) the fluid velocity/acceleration; ``actuator_force`` (4,) the cylinder
    forces, N; ``valve_spool`` (4,) the spool states in [-1, 1]; ``trunk_fluid_force`` (2,) the
    hydrodynamic force on the trunk alone, N; ``sensor_deflection`` (3,) the Fig 11 sphere, m.
    """

    t: float
    trunk_position: FloatArray
    trunk_velocity: FloatArray
    trunk_acceleration: FloatArray
    joint_position: FloatArray
    joint_velocity: FloatArray
    foot_position: FloatArray
    contact_force: FloatArray
    current_velocity: FloatArray
    current_acceleration: FloatArray
    actuator_force: FloatArray
    valve_spool: FloatArray
    trunk_fluid_force: FloatArray
    sensor_deflection: FloatArray
    mechanical_energy_j: float
