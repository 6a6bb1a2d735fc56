"""The one exception hierarchy of aquawalk.

Every error a user can cause by input (a parameter, a file, a command-line value) is an
:class:`AquawalkError`; argument errors also subclass :class:`ValueError`, so that callers
who only know the standard library can still catch them. The command-line interface turns
any :class:`AquawalkError` into a one-line message on stderr and exit code 2.
"""

from __future__ import annotations

# nothing at run time: the command line imports this module before its signal handlers are in
TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any


class AquawalkError(Exception):
    """Base class of every error raised on purpose by aquawalk."""


class ParameterError(AquawalkError, ValueError):
    """A parameter is missing, unknown, of the wrong type or out of its valid range.

    The message names the parameter (``section.key``), its value and the valid range.
    """

    def __init__(self, name: str, value: Any, valid: str) -> None:
        self.name = name
        self.value = value
        self.valid = valid
        super().__init__(f"{name} = {value!r}: {valid}")


class DataError(AquawalkError, ValueError):
    """An input data file (CSV, log) is malformed: missing column, NaN, bad time axis."""

    def __init__(self, source: str, problem: str) -> None:
        self.source = source
        self.problem = problem
        super().__init__(f"{source}: {problem}")


class SolverError(AquawalkError):
    """A numerical solver failed; ``evidence`` holds what it was given and returned."""

    def __init__(self, message: str, evidence: dict[str, Any] | None = None) -> None:
        self.evidence = dict(evidence or {})
        super().__init__(message)


class SimulationError(AquawalkError):
    """The simulation diverged or produced NaN; ``state`` holds the state that caused it."""

    def __init__(self, message: str, time_s: float, state: dict[str, Any] | None = None) -> None:
        self.time_s = time_s
        self.state = dict(state or {})
        super().__init__(f"t = {time_s:.4f} s: {message}")


class WorkspaceError(AquawalkError, ValueError):
    """A leg was asked to reach a point outside its workspace (length or angle range)."""

    def __init__(self, leg: str, target: tuple[float, float], problem: str) -> None:
        self.leg = leg
        self.target = target
        super().__init__(
            f"leg {leg}: sole target (dx, dz) = ({target[0]:.4f}, {target[1]:.4f}) m from the hip: {problem}"
        )
