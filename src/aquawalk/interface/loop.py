"""What a run loop needs of a controller: :class:`LoopController`.

The in-process :class:`~aquawalk.control.controller.WalkingController` is one; the network
bridge's stand-in for a remote controller (:mod:`aquawalk.hil`) is another. The twin, the
bridge or a real robot's loop drive either the same way: ``reset`` once, then ``step`` every
``period`` seconds with the newest readings, applying the command it returns.
"""

from __future__ import annotations

from typing import Protocol

from .command import Command
from .readings import Readings
from .telemetry import Telemetry


class LoopController(Protocol):
    """A controller a run loop can drive (see the module docstring)."""

    #: control period, s
    period: float
    #: the controller's references and estimates of the last step (NaN where unknown)
    telemetry: Telemetry
    #: False when :attr:`telemetry` is not known (a remote controller does not send it), so that a
    #: loop does not take its NaN for a diverged run
    references_known: bool

    def reset(self, readings: Readings, com_x: float = 0.0) -> None: ...

    def step(self, readings: Readings) -> Command:
        """The command for ``readings``: valves, ankles and thrust together."""
        ...


__all__ = ["LoopController"]
