"""SIGINT, SIGTERM and SIGHUP, handled the same way by every command.

:func:`install` is the first thing ``aquawalk``'s ``main`` does (this module imports only the
standard library, so nothing heavy is loaded before the handler is in). A signal raises
:class:`Interrupted`, a :class:`KeyboardInterrupt`, so that the library's closed-loop runner,
which keeps the log of an interrupted run, treats all three signals as it treats Ctrl-C; the
command then writes what was computed (its ``summary.json`` first, with ``"interrupted": true``)
and ``main`` exits with 128 + the signal's number (130, 143, 129) and one line on stderr.

Inside a step of the twin or the controller (:mod:`aquawalk.interrupts`: places there swallow an
exception, numba's typing of a kernel's arguments for one) the handler hands its exception to the
step, which raises it at its end.

Where Python cannot propagate the handler's exception (it ran inside a weakref callback or a
``__del__``, which happens when a signal lands in the middle of an import), Python reports it to
``sys.unraisablehook`` and goes on: the hook installed here delivers the signal again (from a
short-lived thread), so that it raises where the command can see it instead of being lost.

The handler raises once, then records a second signal (raised by :func:`rearm`, which a
command calls when it has caught the first one and starts writing, or by a third signal), so
that a second signal cannot land in the middle of the code that saves what the first one
stopped; once :func:`hold` is called (the process reports and exits) signals are only recorded. Inside
:func:`deferred` (the writing of ``summary.json``, a log) a signal is recorded and raised when
the block ends.

A signal can land inside an import of a compiled module (MuJoCo's bindings, NumPy), whose
loader turns the handler's exception into its own (``ImportError: initialization failed``):
:func:`interruption` finds the :class:`Interrupted` in an exception's chain, so that the command
ends as interrupted, in one line.

Until the last instruction: the process's own ``main`` calls :func:`guard_exit` first and
:func:`settle` with its exit code last. From :func:`settle` on a signal is only recorded, and
one received after the command had chosen its exit code, up to the end of the interpreter's
exit handlers, still ends the process with 128 + its number and one line (the handler of
:func:`guard_exit`, the last exit handler to run, ends the process itself: Python's own
finalization would put the signals' default actions back, and a signal then would end the
process without a word).
"""

from __future__ import annotations

# only the standard library's smallest modules at run time: this module is imported before the
# handlers are in
import atexit
import os
import signal
import sys

from .. import interrupts

TYPE_CHECKING = False
if TYPE_CHECKING:
    from collections.abc import Callable
    from types import FrameType, TracebackType
    from typing import Any

#: the signals every command handles
HANDLED: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """The process received SIGINT, SIGTERM or SIGHUP (``signum``)."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(self.name)

    @property
    def name(self) -> str:
        return signal_name(self.signum)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class _State:
    def __init__(self) -> None:
        self.received: list[int] = []
        self.armed = True
        self.held = False
        self.depth = 0
        self.pending: int | None = None
        #: the process's exit code chosen by :func:`settle`, and the signals it had seen then
        self.exit_code: int | None = None
        self.settled = 0


_state = _State()


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _handler(signum: int, _frame: FrameType | None) -> None:
    _state.received.append(signum)
    if _state.held or _state.depth > 0:
        if _state.pending is None:
            _state.pending = signum
        return
    if not _state.armed and _state.pending is None:
        _state.pending = signum  # the first one is being handled: record this one ...
        return
    _state.armed = False  # ... and stop at the next (a loop of runs that does not look at the first)
    _state.pending = None
    if interrupts.running():  # inside a step of the twin or the controller: raised at its end
        interrupts.defer(Interrupted(signum))
        return
    raise Interrupted(signum)


def install() -> Callable[[], None]:
    """Handle :data:`HANDLED` from now on; return a function that puts the old handlers back.

    A signal that was ignored when the process started (``nohup`` ignores SIGHUP, a shell's
    background job SIGINT) stays ignored.
    """
    global _state
    _state = _State()
    old: dict[int, Any] = {}
    for s in HANDLED:
        try:
            if signal.getsignal(s) == signal.SIG_IGN:
                continue  # ignored by whoever started us (nohup, a background job): keep it so
            old[s] = signal.signal(s, _handler)
        except (ValueError, OSError):  # not the main thread, or a platform without the signal
            continue

    old_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        exc = info.exc_value
        if isinstance(exc, Interrupted) and not _state.held:
            # raised where it could not propagate: undo its record and deliver the signal again,
            # from another thread (here, its handler would run inside this hook and be lost again)
            import threading

            if _state.received:
                _state.received.pop()
            _state.armed = True
            # the delivery may come while this hook still runs (starting a thread waits): its
            # handler then records it (depth) and the hook delivers it once more
            _state.depth += 1
            try:
                while True:
                    _state.pending = None
                    threading.Timer(0.005, signal.raise_signal, (exc.signum,)).start()
                    if _state.pending is None:
                        break
                    if _state.received:
                        _state.received.pop()
            finally:
                _state.depth -= 1
            return
        old_hook(info)

    sys.unraisablehook = unraisable

    def restore() -> None:
        for s, h in old.items():
            try:
                signal.signal(s, h)
            except (ValueError, OSError, TypeError):
                pass
        sys.unraisablehook = old_hook

    return restore


def received() -> int | None:
    """The first signal received since :func:`install`, or None."""
    return _state.received[0] if _state.received else None


def exit_code(default: int = 130) -> int:
    """128 + the first signal received (``default`` when the interruption came from elsewhere)."""
    s = received()
    return default if s is None else 128 + s


def rearm() -> None:
    """Let the next signal raise again (after the first one was caught and is being handled);
    one that arrived in the meantime raises now. Call it where stopping is safe."""
    if _state.held:
        return
    _state.armed = True
    if _state.depth == 0 and _state.pending is not None:
        signum = _state.pending
        _state.pending = None
        _state.armed = False
        raise Interrupted(signum)


def hold() -> None:
    """Record signals from now on, never raise (while the process reports and exits)."""
    _state.armed = False
    _state.held = True


class _Deferred:
    def __enter__(self) -> None:
        _state.depth += 1

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        _state.depth -= 1
        if _state.depth == 0 and _state.pending is not None and _state.armed and err is None:
            signum = _state.pending
            _state.pending = None
            _state.armed = False
            raise Interrupted(signum)


def deferred() -> _Deferred:
    """Hold a signal that arrives inside the block until its end (a file being written)."""
    return _Deferred()


def pending() -> int | None:
    """A signal recorded inside :func:`deferred` and not raised yet, or None (a loop inside the
    block polls it to stop at a point of its choosing)."""
    return _state.pending


def interruption(err: BaseException) -> Interrupted | None:
    """The :class:`Interrupted` that ``err`` is, or that caused it (its ``__cause__`` or
    ``__context__``, at any depth), or None."""
    seen: set[int] = set()
    cur: BaseException | None = err
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, Interrupted):
            return cur
        seen.add(id(cur))
        cur = cur.__cause__ or cur.__context__
    return None


def _is_signal_code(code: int) -> bool:
    return any(code == 128 + int(s) for s in HANDLED)


def _say(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def settle(code: int) -> int:
    """The process's exit code, once its command has ended with ``code``: from now on signals are
    only recorded, and one received that the command did not report makes it 128 + that signal,
    with one line on stderr. See the module docstring."""
    hold()
    if _state.received and not _is_signal_code(code):
        signum = _state.received[0]
        _say(f"aquawalk: interrupted ({signal_name(signum)}) as the command ended; its results are kept")
        code = 128 + signum
    _state.exit_code = code
    _state.settled = len(_state.received)
    return code


def _last_word() -> None:
    code = _state.exit_code
    if code is None:  # the process did not reach :func:`settle` (a traceback): Python's own exit
        return
    hold()
    handled = {int(s) for s in HANDLED}
    if hasattr(signal, "pthread_sigmask"):  # from here one stays pending, seen below
        signal.pthread_sigmask(signal.SIG_BLOCK, handled)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    late = _state.received[_state.settled :]
    if hasattr(signal, "sigpending"):
        late += sorted(int(s) for s in signal.sigpending() if int(s) in handled)
    if late and not _is_signal_code(code):
        _say(f"aquawalk: interrupted ({signal_name(late[0])}) as the process exited; its results are kept")
        code = 128 + late[0]
    os._exit(code)


def guard_exit() -> None:
    """Register the handler that ends the process after every other exit handler (see the module
    docstring); call it first, before any library registers its own."""
    atexit.register(_last_word)
