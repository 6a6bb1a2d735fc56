"""The command: what the controller sends to the plant, and its layout table.

Four valve commands in the order :data:`ACTUATOR_NAMES` (hips ``Q1, Q2``, legs ``L1, L2``),
each a spool position in [-1, 1] (1: fully open, pushing the rod out at the supply pressure);
on the free mount two more, the ankles' valve commands in the order :data:`ANKLE_NAMES` (in
[-1, 1], the same law as the cylinders': torque ``T_max (u - w / w_max)``); with thrusters
(``[thrust] enabled``) a thrust command per thruster, N, in the order of ``[robot.thrusters]``
(at most :data:`THRUST_SLOTS`).
:data:`COMMAND_LAYOUT` has room for all of them; a command of a robot without ankles or
thrusters carries zeros there (the network protocol says which are used by status bits).

:data:`SAFE_COMMAND` is the safe state of the valves every endpoint falls back to when its
partner is lost: all spools centred, no flow, each cylinder holding its rod (apart from the
valve's leakage; on the twin's linearized valve a damper, ``F = -P_s A v / v_max``). The
ankles' safe command is 0 as well (a damper) and the thrusters' 0 N (off): see
:func:`safe_command`.
"""

from __future__ import annotations

import numpy as np

from .layout import Field, FloatArray, Layout
from .message import Message, table

#: Actuator and joint order used everywhere (valve commands, encoders, logs).
ACTUATOR_NAMES: tuple[str, str, str, str] = ("Q1", "Q2", "L1", "L2")
#: the free mount's ankle actuators, after the four valves in a command
ANKLE_NAMES: tuple[str, str] = ("ankle1", "ankle2")
#: room for thrust commands in a command (the most thrusters ``[robot.thrusters]`` may list)
THRUST_SLOTS = 16
#: bound of a thrust command's magnitude, N (the bound of ``[robot.thrusters]`` max_forward_n
#: and max_reverse_n: the controller's commands are clamped to those)
THRUST_LIMIT_N = 1000.0


class Command(Message):
    """What the controller commands the plant to do in one period (see the module docstring)."""

    __slots__ = ()

    valve_command: Field[FloatArray] = Field(
        (4,), "f8", "1", -1.0, 1.0, "valve commands (spool positions) Q1, Q2, L1, L2",
        elements=tuple(f"valve_{n}" for n in ACTUATOR_NAMES),
    )  # fmt: skip
    ankle_command: Field[FloatArray] = Field(
        (2,), "f8", "1", -1.0, 1.0,
        "ankle valve commands (free mount; status ANKLES): spool positions, the cylinders' law; "
        "0 without ankles",
        elements=tuple(f"valve_{n}" for n in ANKLE_NAMES),
    )  # fmt: skip
    thrust_command: Field[FloatArray] = Field(
        (THRUST_SLOTS,), "f8", "N", -THRUST_LIMIT_N, THRUST_LIMIT_N,
        "thrust commands (status THRUST) in the order of [robot.thrusters]; 0 beyond the robot's thrusters, "
        "and all 0 without thrusters",
        elements=tuple(f"thrust_{i + 1}" for i in range(THRUST_SLOTS)),
    )  # fmt: skip

    def actuators(self, n_actuators: int) -> FloatArray:
        """The valve commands of the first ``n_actuators`` actuators in ctrl order (4: the
        cylinders; 6: and the ankles), a new array."""
        r = self.record[0]
        return np.concatenate([r["valve_command"], r["ankle_command"]])[:n_actuators]


#: the command's layout table
COMMAND_LAYOUT: Layout = table(Command, "command")

#: the safe state of the valves: every spool centred
SAFE_COMMAND: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


def safe_command(n_actuators: int = 4) -> FloatArray:
    """A new array holding the safe state of ``n_actuators`` actuators (4: :data:`SAFE_COMMAND`;
    6 on the free mount: the ankles at 0 too)."""
    return np.zeros(n_actuators)


__all__ = [
    "ACTUATOR_NAMES",
    "ANKLE_NAMES",
    "COMMAND_LAYOUT",
    "SAFE_COMMAND",
    "THRUST_LIMIT_N",
    "THRUST_SLOTS",
    "Command",
    "safe_command",
]
