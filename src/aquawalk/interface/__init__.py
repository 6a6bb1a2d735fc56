"""The seam between the controller and the plant: what crosses it, and its layout.

The walking controller (:mod:`aquawalk.control`) reads :class:`Readings` and returns a
:class:`Command` (the valves, and the ankles and thrusters where the robot has them), with its
:class:`Telemetry`; the MuJoCo twin
(:mod:`aquawalk.sim`), the network bridge (:mod:`aquawalk.bridge`) or a user's own robot loop
make the readings and apply the command. Those parts import this package and not each other.
:data:`LAYOUTS` is the one table of the seam: each message is one record of its layout's
structured dtype (what the compiled kernels read by field name), and the network protocol is
generated from the same tables (``docs/protocol.md``). :class:`LoopController` is what a run
loop drives.
"""

from __future__ import annotations

from .command import (
    ACTUATOR_NAMES,
    ANKLE_NAMES,
    COMMAND_LAYOUT,
    SAFE_COMMAND,
    THRUST_LIMIT_N,
    THRUST_SLOTS,
    Command,
    safe_command,
)
from .layout import Element, Field, Layout
from .loop import LoopController
from .message import Message
from .readings import READINGS_LAYOUT, Readings
from .telemetry import REFERENCE_COLUMNS, TELEMETRY_LAYOUT, Telemetry

#: every layout table of the seam, by message kind
#: (the wire's: the telemetry, :data:`TELEMETRY_LAYOUT`, stays with the controller and its log)
LAYOUTS: dict[str, Layout] = {"readings": READINGS_LAYOUT, "command": COMMAND_LAYOUT}

__all__ = [
    "ACTUATOR_NAMES",
    "ANKLE_NAMES",
    "COMMAND_LAYOUT",
    "LAYOUTS",
    "READINGS_LAYOUT",
    "REFERENCE_COLUMNS",
    "SAFE_COMMAND",
    "TELEMETRY_LAYOUT",
    "THRUST_LIMIT_N",
    "THRUST_SLOTS",
    "Command",
    "Element",
    "Field",
    "Layout",
    "LoopController",
    "Message",
    "Readings",
    "Telemetry",
    "safe_command",
]
