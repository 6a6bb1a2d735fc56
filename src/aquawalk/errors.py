"""The one exception hierarchy of aquawalk.

Every error a user can cause by input (a parameter, a file, a command-line value) is an
:class:`AquawalkError`; argument errors also subclass :class:`ValueError`, so that callers
who only know the standard library can still catch them. The command-line interface turns
any :class:`AquawalkError` into a one-line message on stderr and exit code 2.
"""

from __future__ import annotations

# nothing at run time: the command line imports this module before its signal handlers are in
# (reprlib, for messages, is imported when the first message is made)
TYPE_CHECKING = False
if TYPE_CHECKING:
    import reprlib
    from typing import Any

#: Longest echo of a bad value in a message, in characters.
MAX_VALUE_TEXT = 80

_value_repr: reprlib.Repr | None = None


def _make_value_repr() -> reprlib.Repr:
    import reprlib

    class ValueRepr(reprlib.Repr):
        """``repr`` for messages: plain numbers (no ``np.float64(...)``), short, bounded in depth."""

        def __init__(self) -> None:
            super().__init__()
            self.maxlevel = 3
            self.maxlist = self.maxtuple = self.maxdict = self.maxset = 8
            self.maxstring = 60
            self.maxlong = 40
            self.maxother = 60

        def repr1(self, x: Any, level: int) -> str:
            if type(x).__module__ == "numpy":
                if getattr(x, "ndim", None) == 0 and hasattr(x, "item"):
                    x = x.item()  # a NumPy scalar: the Python number it holds
                elif hasattr(x, "ravel"):
                    x = x.ravel()[: self.maxlist + 1].tolist()  # an array: its first entries
            return super().repr1(x, level)

        def repr_int(self, x: int, level: int) -> str:
            if abs(x) < 10**self.maxlong:
                return repr(x)
            sign = "a negative" if x < 0 else "an"
            if x.bit_length() < 12_000:  # str() refuses integers of more than 4300 digits
                return f"{sign} integer of {len(str(abs(x)))} digits"
            return f"{sign} integer of about {int(x.bit_length() * 0.30103) + 1} digits"

    return ValueRepr()


def show_value(value: Any) -> str:
    """The value as a message shows it: plain numbers, at most :data:`MAX_VALUE_TEXT` characters."""
    global _value_repr
    if _value_repr is None:
        _value_repr = _make_value_repr()
    try:
        text = _value_repr.repr(value)
    except Exception:  # a value whose repr fails must not hide the message
        text = f"<{type(value).__name__}>"
    if len(text) > MAX_VALUE_TEXT:
        text = text[: MAX_VALUE_TEXT - 3] + "..."
    return text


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
        super().__init__(f"{name} = {show_value(value)}: {valid}")


class DataError(AquawalkError, ValueError):
    """An input data file (CSV, log) is malformed: missing column, NaN, bad time axis."""

    def __init__(self, source: str, problem: str) -> None:
        self.source = source
        self.problem = problem
        super().__init__(f"{source}: {problem}")


class RunFolderError(AquawalkError):
    """An output folder (``--out``) holds another run's outputs, and ``--overwrite`` was not given."""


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
