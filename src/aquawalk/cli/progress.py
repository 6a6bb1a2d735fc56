"""Progress bars of the long commands (tqdm), on stderr, and silent when stderr is not a terminal.

stdout stays for the results (``--json`` prints exactly one JSON object there); a bar never
appears in a pipe, a log file or a test's captured output.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

from tqdm import tqdm


def enabled() -> bool:
    """Bars are drawn only on a terminal."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced or closed stderr
        return False


def progress_bar(total: float, desc: str, unit: str = "it", **kwargs: Any) -> tqdm[Any]:
    """A bar of ``total`` units on stderr, labelled ``aquawalk DESC``; a no-op off a terminal."""
    return tqdm(
        total=total,
        desc=f"aquawalk {desc}",
        unit=unit,
        file=sys.stderr,
        disable=not enabled(),
        leave=False,
        dynamic_ncols=True,
        **kwargs,
    )


@contextlib.contextmanager
def simulated_time_bar(duration_s: float, desc: str) -> Iterator[Callable[[float], None]]:
    """A bar over ``duration_s`` of simulated time; yields the callback ``update(t_s)`` that a
    closed-loop run calls with its simulated time."""
    with progress_bar(
        round(duration_s, 3),
        desc,
        unit="s",
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]",
    ) as bar:

        def update(t_s: float) -> None:
            bar.n = min(round(t_s, 3), duration_s)
            bar.refresh()

        yield update


__all__ = ["enabled", "progress_bar", "simulated_time_bar"]
