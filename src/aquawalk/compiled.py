"""Compiled kernels: plain Python functions that numba compiles on their first call.

A kernel is an ordinary Python function over floats, ints and NumPy arrays, decorated with
:func:`kernel`. Its first call in a process compiles it with ``numba.njit`` (``cache=True``: the
machine code is kept in the package's ``__pycache__``, or in numba's user cache when that is not
writable, so later processes load it instead of compiling) and every call after runs the machine
code. The Python function stays the one source of truth:

- ``fn.py_func`` is the plain Python function, the oracle the tests compare the machine code with;
- ``NUMBA_DISABLE_JIT=1`` in the environment runs every kernel as plain Python (for a debugger);
- :func:`compile_seconds` reports how long the compilations (or cache loads) of this process took.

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


def _njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba's own deprecation notes never reach the user's stderr
        import numba

        return cast(Callable[..., Any], numba.njit(cache=True, nogil=True, fastmath=False)(fn))


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba on its first call (see the module docstring)."""
    compiled: list[Callable[..., Any]] = []

    @functools.wraps(fn)
    def call(*args: Any) -> Any:
        if not compiled:
            t0 = time.perf_counter()
            jit = _njit(fn)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out = jit(*args)  # the first call compiles (or loads the cache) for these types
            _compile_s[fn.__qualname__] = time.perf_counter() - t0
            compiled.append(jit)
            return out
        return compiled[0](*args)

    call.py_func = fn  # type: ignore[attr-defined]
    return cast(F, call)


def compile_seconds() -> dict[str, float]:
    """Seconds each kernel's first call took in this process (compiling or loading its cache)."""
    return dict(_compile_s)
