"""The seam between the controller and the plant: what crosses it, and its layout.

The walking controller (:mod:`aquawalk.control`) reads :class:`Readings` and returns a command
(the valves; the ankles and thrusters where the robot has them); the MuJoCo twin
(:mod:`aquawalk.sim`), the network bridge (:mod:`aquawalk.bridge`) or a user's own robot loop
make the readings and apply the command. Those parts import this package and not each other.
:data:`LAYOUTS` is the one table of the seam, from which the network protocol is generated
(``docs/protocol.md``).
"""

from __future__ import annotations

from .command import (
    ACTUATOR_NAMES,
    ANKLE_NAMES,
    COMMAND_LAYOUT,
    SAFE_COMMAND,
    THRUST_LIMIT_N,
    THRUST_SLOTS,
    safe_command,
)
from .layout import Element, Field, Layout
from .readings import READINGS_LAYOUT, Readings

#: every layout table of the seam, by message kind
LAYOUTS: dict[str, Layout] = {"readings": READINGS_LAYOUT, "command": COMMAND_LAYOUT}

__all__ = [
    "ACTUATOR_NAMES",
    "ANKLE_NAMES",
    "COMMAND_LAYOUT",
    "LAYOUTS",
    "READINGS_LAYOUT",
    "SAFE_COMMAND",
    "THRUST_LIMIT_N",
    "THRUST_SLOTS",
    "Element",
    "Field",
    "Layout",
    "Readings",
    "safe_command",
]
