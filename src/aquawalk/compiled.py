"""Compiled kernels: plain Python functions that numba compiles on their first call.

A kernel is an ordinary Python function over floats, ints and NumPy arrays, decorated with
:func:`kernel`. Its first call in a process compiles it with ``numba.njit`` (``cache=True``: the
machine code is kept in the user's cache, see below, so later processes load it instead of
compiling) and every call after runs the machine code. The Python function stays the one source of truth:

- ``fn.py_func`` is the plain Python function, the oracle the tests compare the machine code with;
- ``NUMBA_DISABLE_JIT=1`` in the environment runs every kernel as plain Python (for a debugger);
- :func:`compile_seconds` reports how long the compilations (or cache loads) of this process took.

A compile costs seconds per kernel (the closed loop's take tens of seconds on two cores), a cache
load a fraction of one. The first kernel of a process that is not in the cache says so on
stderr, once (:data:`COMPILE_NOTICE`); ``aquawalk compile`` (run by ``make setup``) compiles the
closed loop's kernels ahead. A kernel counts as cached when a marker written next to numba's
cache after its compile is there (:func:`_marker`): numba's cache keys on the source file's path
and the versions of Python and numba, and so does the marker.

A kernel may call helpers marked :func:`jitable` (plain Python functions, compiled into the
kernel that calls them). numba checks a cached kernel against its own source file only; here
each kernel is cached in a folder named by the digest of its own module and of every module
defining a helper it calls, directly or through other helpers (numba's ``NUMBA_CACHE_DIR``
setting, per kernel), so that editing a helper recompiles the kernels that use it and only
those. State crosses into a kernel as named records (:mod:`aquawalk.records`) and NumPy arrays
(MuJoCo's own buffers among them), never as raw addresses.

numba is imported on the first call of a kernel, not when aquawalk is imported, so commands that
never run a kernel do not pay its import.
"""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Callable
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

_compile_s: dict[str, float] = {}
_helpers: list[Callable[..., Any]] = []
_registered: set[int] = set()
#: every kernel defined in the modules imported so far (their plain Python functions)
_kernels: list[Callable[..., Any]] = []
#: ``module.qualname`` of each kernel made ready in this process: True compiled, False from the cache
_ready: dict[str, bool] = {}
_announced: list[bool] = []

#: the line on stderr before the first compile of a process
COMPILE_NOTICE = (
    "aquawalk: compiling the numba kernels (the first run of this version here; tens of seconds, "
    "once: later runs load them from the cache; `aquawalk compile` does it ahead)"
)


def _marker(fn: Callable[..., Any]) -> str:
    """The file that says ``fn`` was compiled into the cache for this source file, Python and numba."""
    import hashlib
    import inspect
    import os
    import sys

    import numba

    key = f"{inspect.getsourcefile(fn)}|{sys.version_info[:2]}|{numba.__version__}"
    name = f"{fn.__module__}.{fn.__qualname__}-{hashlib.sha256(key.encode()).hexdigest()[:12]}.compiled"
    return os.path.join(_cache_dir(fn), name)


def _announce() -> None:
    """Print :data:`COMPILE_NOTICE` on stderr, the first time in this process."""
    if _announced:
        return
    _announced.append(True)
    import sys

    from tqdm import tqdm

    tqdm.write(COMPILE_NOTICE, file=sys.stderr)  # above a progress bar being drawn, if any


def jitable(fn: F) -> F:
    """Mark ``fn`` as a helper a kernel may call: plain Python when called from Python, compiled
    into the calling kernel's machine code."""
    _helpers.append(fn)
    return fn


def _cache_dir(fn: Callable[..., Any]) -> str:
    """Where ``fn``'s machine code is cached: a folder named by the digest of the source files of
    ``fn``'s module and of the modules defining the helpers it uses (numba checks a cached
    kernel against its own file only), under the user's cache (``NUMBA_CACHE_DIR`` if set, else
    ``$XDG_CACHE_HOME/aquawalk/numba`` or ``~/.cache/aquawalk/numba``). Editing a helper thus
    recompiles exactly the kernels that use it."""
    import hashlib
    import inspect
    import os

    files = {inspect.getsourcefile(fn)} | {inspect.getsourcefile(h) for h in _used_helpers(fn)}
    digest = hashlib.sha256()
    for path in sorted(f for f in files if f):
        with open(path, "rb") as fh:
            digest.update(fh.read())
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "aquawalk",
        "numba",
    )
    return os.path.join(base, digest.hexdigest()[:16])


def _njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba's own deprecation notes never reach the user's stderr
        import numba
        from numba.extending import register_jitable

        for h in _helpers:
            if id(h) not in _registered:
                register_jitable(h)
                _registered.add(id(h))
        # numba.config.CACHE_DIR (NUMBA_CACHE_DIR) is read when a dispatcher sets up its cache
        config: Any = numba.config
        saved = config.CACHE_DIR
        config.CACHE_DIR = _cache_dir(fn)
        try:
            jit = numba.njit(cache=True, nogil=True, fastmath=False)(fn)
        finally:
            config.CACHE_DIR = saved
        return cast(Callable[..., Any], jit)


def _global_names(code: Any) -> set[str]:
    """The global names ``code`` and the code objects nested in it (comprehensions) refer to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if hasattr(const, "co_names"):
            names |= _global_names(const)
    return names


def _used_helpers(fn: Callable[..., Any]) -> list[Callable[..., Any]]:
    """The helpers ``fn`` calls by name, directly or through other helpers."""
    known = {id(h) for h in _helpers}
    used: dict[int, Callable[..., Any]] = {}
    stack = [fn]
    while stack:
        f = stack.pop()
        scope = getattr(f, "__globals__", {})
        for name in _global_names(f.__code__):
            obj = scope.get(name)
            if obj is not None and id(obj) in known and id(obj) not in used:
                used[id(obj)] = obj
                stack.append(obj)
    return list(used.values())


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba on its first call (see the module docstring)."""
    compiled: list[Callable[..., Any]] = []

    @functools.wraps(fn)
    def call(*args: Any) -> Any:
        if not compiled:
            prepare(*args)  # the first call compiles (or loads the cache) for these types
        return compiled[0](*args)

    def prepare(*args: Any) -> None:
        """Compile (or load from the cache) the machine code for the types of ``args`` now,
        without running it: for a loop whose first period must not wait (a watchdog)."""
        if compiled:
            return
        import os

        import numba

        t0 = time.perf_counter()
        jit: Any = _njit(fn)
        typeof: Any = numba.typeof
        if hasattr(jit, "compile"):  # not with NUMBA_DISABLE_JIT=1 (then a plain function)
            marker = _marker(fn)
            cached = os.path.exists(marker)
            if not cached:
                _announce()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                jit.compile(tuple(typeof(a) for a in args))
            _ready[_name(fn)] = not cached
            if not cached:
                try:
                    os.makedirs(os.path.dirname(marker), exist_ok=True)
                    with open(marker, "w", encoding="utf-8"):
                        pass
                except OSError:  # a cache that cannot be written: numba compiles every time
                    pass
        _compile_s[fn.__qualname__] = time.perf_counter() - t0
        compiled.append(jit)

    def machine() -> Callable[..., Any]:
        """The compiled dispatcher once :func:`prepare` or a first call has made it (a call
        straight to it skips this wrapper's check), else this wrapper."""
        return compiled[0] if compiled else call

    call.py_func = fn  # type: ignore[attr-defined]
    call.prepare = prepare  # type: ignore[attr-defined]
    call.machine = machine  # type: ignore[attr-defined]
    _kernels.append(fn)
    return cast(F, call)


def _name(fn: Callable[..., Any]) -> str:
    return f"{fn.__module__}.{fn.__qualname__}"


def kernel_names() -> list[str]:
    """``module.qualname`` of every kernel defined in the modules imported so far."""
    return [_name(fn) for fn in _kernels]


def kernels_ready() -> dict[str, bool]:
    """``module.qualname`` of each kernel compiled or loaded in this process: True if it was
    compiled (it was not in the cache), False if loaded from the cache."""
    return dict(_ready)


def ready(fn: Callable[..., Any], *args: Any, compiled: bool = True) -> Callable[..., Any]:
    """The kernel ``fn`` ready to run: compiled (or loaded) now for the types of ``args`` and its
    machine code returned (a first call must not wait), or, ``compiled = False``, its source run as
    plain Python (:func:`as_python`)."""
    if not compiled:
        return as_python(fn)
    k: Any = fn
    k.prepare(*args)
    return cast(Callable[..., Any], k.machine())


def jit_disabled() -> bool:
    """True when ``NUMBA_DISABLE_JIT`` asks every kernel to run as plain Python."""
    import os

    return os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")


def as_python(fn: Callable[..., Any]) -> Callable[..., Any]:
    """The kernel ``fn``'s source run as plain Python with IEEE arithmetic (NaN and infinities,
    no NumPy floating-point errors), as its machine code runs: for ``[control] compiled = false``."""
    import numpy as np

    source = getattr(fn, "py_func", fn)

    def call(*args: Any) -> Any:
        with np.errstate(all="ignore"):
            return source(*args)

    return call


def compile_seconds() -> dict[str, float]:
    """Seconds each kernel's compile (or cache load) took in this process, at its first call or
    ``prepare``."""
    return dict(_compile_s)
