"""The valve command: what the controller sends to the plant, and its layout table.

Four valve commands in the order :data:`ACTUATOR_NAMES` (hips ``Q1, Q2``, legs ``L1, L2``),
each a spool position in [-1, 1] (1: fully open, pushing the rod out at the supply pressure).
:data:`SAFE_COMMAND` is the safe state every endpoint falls back to when its partner is lost:
all spools centred, no flow, each cylinder holding its rod (apart from the valve's leakage;
on the twin's linearized valve a damper, ``F = -P_s A v / v_max``).
"""

from __future__ import annotations

import numpy as np

from .layout import Field, FloatArray, Layout

#: Actuator and joint order used everywhere (valve commands, encoders, logs).
ACTUATOR_NAMES: tuple[str, str, str, str] = ("Q1", "Q2", "L1", "L2")

#: the valve command's layout table
COMMAND_LAYOUT: Layout = Layout(
    "command",
    (
        Field(
            (4,),
            "f8",
            "1",
            -1.0,
            1.0,
            "valve commands (spool positions) Q1, Q2, L1, L2",
            elements=tuple(f"valve_{n}" for n in ACTUATOR_NAMES),
            name="valve_command",
        ),
    ),
)

#: the safe state: every spool centred
SAFE_COMMAND: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


def safe_command() -> FloatArray:
    """A new array holding :data:`SAFE_COMMAND`."""
    return np.array(SAFE_COMMAND)


__all__ = ["ACTUATOR_NAMES", "COMMAND_LAYOUT", "SAFE_COMMAND", "safe_command"]
