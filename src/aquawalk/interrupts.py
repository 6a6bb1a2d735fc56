"""Where a signal stops the library's steps: at their ends, never inside them.

A signal handler that raises (the command line's, for SIGINT, SIGTERM and SIGHUP) raises wherever
the interpreter is when the signal arrives. Inside a step of the twin or the controller that is
often a place that swallows the exception: a compiled kernel's argument is typed through
``PyObject_HasAttr`` (numba's dispatcher), which clears any exception raised meanwhile, and the
water's callback runs under MuJoCo's C step. Measured: about one SIGTERM in twelve sent to
``aquawalk walk`` was lost that way, and the walk ran on to its end.

So :meth:`Simulator.step <aquawalk.sim.Simulator.step>` and :meth:`Controller.step
<aquawalk.control.Controller.step>` run inside :func:`step`: a handler that knows this module
hands its exception over (:func:`defer`) while a step runs (:func:`running`), and the exception is
raised when the step ends, with the simulation and the controller in a whole state. Python's own
SIGINT handler does not know this module: a script's Ctrl-C raises where it lands (and may be
lost the same way; a second one stops it).

Standard library only, nothing imported: the command line's handlers import it before anything
heavy is loaded.
"""

from __future__ import annotations

TYPE_CHECKING = False
if TYPE_CHECKING:
    from types import TracebackType

_depth = [0]
_deferred: list[BaseException] = []


class _Step:
    __slots__ = ()

    def __enter__(self) -> None:
        _depth[0] += 1

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        _depth[0] -= 1
        if _deferred and _depth[0] == 0 and err is None:
            raise_deferred()


_STEP = _Step()


def step() -> _Step:
    """The context of one step: an exception handed over inside it is raised at its end (when the
    block raised nothing else; otherwise at the end of the next step)."""
    return _STEP


def running() -> bool:
    """Whether a step runs (a handler then calls :func:`defer` instead of raising)."""
    return _depth[0] > 0


def defer(exc: BaseException) -> None:
    """Hand ``exc`` over, to be raised at the end of the running step (the first one kept)."""
    if not _deferred:
        _deferred.append(exc)


def raise_deferred() -> None:
    """Raise the exception handed over and not raised yet, if any."""
    if _deferred:
        exc = _deferred[0]
        _deferred.clear()
        raise exc


def clear() -> None:
    """Forget an exception handed over and not raised (a process that ends without raising it)."""
    _deferred.clear()


__all__ = ["clear", "defer", "raise_deferred", "running", "step"]
