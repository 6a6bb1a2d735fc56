"""Parameters with one push of water (shared by the closed-loop tests)."""

from __future__ import annotations

import dataclasses

from aquawalk.params import Params


def one_push(
    peak_mps: float, start_s: float = 0.5, duration_s: float = 1.5, params: Params | None = None
) -> Params:
    """``params`` (default: the defaults) with one push along x: ``peak_mps`` (m/s) from ``start_s``
    (s) for ``duration_s`` (s), rising over 0.3 s."""
    p = params if params is not None else Params()
    return dataclasses.replace(
        p,
        current=dataclasses.replace(
            p.current,
            pulse_start=(start_s,),
            pulse_rise=(0.3,),
            pulse_duration=(duration_s,),
            pulse_peak_x=(peak_mps,),
            pulse_peak_y=(0.0,),
            pulse_peak_z=(0.0,),
        ),
    )
