"""A walk at a chosen speed, with or without thrusters (``aquawalk walk --speed V --thrust on|off``).

The gait for a mean speed ``V`` (m/s) while stepping: every swing advances the centre of mass by
one ``step_length`` per step period ``single_support_s + double_support_s``, so

    step_length = V * STEP_PERIOD_S    (STEP_PERIOD_S = 0.6 s: 0.48 s swing, 0.12 s double support)

up to the longest step of ``[gait]`` (0.4 m, reached at 0.67 m/s); faster than that, the period
shortens instead, ``period = 0.4 m / V``, with the same 80/20 split. The first and the last swing
of a walk are half steps (``[gait]``), so a short walk's mean speed stays below ``V``.

Why 0.6 s: at 0.5 m/s a 1 s period needs 0.5 m steps (beyond ``[gait]``'s 0.4 m) and 0.8 s
with 0.4 m steps ran the rear leg out of reach without thrust (workspace stop at 2.3 s, before
any slide); 0.3 m steps every 0.6 s is the gait on which the feet, not the legs, fail first
(measured: a slide at 3.0 s without thrust). The swing foot then moves at up to about 1.4 m/s
relative to the hip, near the hip cylinders' no-load speed (2 rad/s at 0.7 m).
"""

from __future__ import annotations

import math

from ..errors import ParameterError
from ..params import Params

#: the step period (s) of a walk at a chosen speed, while the step length allows it
STEP_PERIOD_S = 0.6
#: share of the step period in double support
DOUBLE_SUPPORT_SHARE = 0.2
#: the fastest walking speed ``--speed`` accepts, m/s
MAX_WALK_SPEED_MPS = 2.0
#: the longest step ``--speed`` plans (the upper bound of ``gait.step_length``), m
MAX_STEP_M = 0.4


def speed_gait(params: Params, speed_mps: float) -> Params:
    """``params`` with ``[gait]`` stepping at ``speed_mps`` (m/s) while stepping (module docstring)."""
    if not (math.isfinite(speed_mps) and 0.0 < speed_mps <= MAX_WALK_SPEED_MPS):
        raise ParameterError("--speed", speed_mps, f"must be in (0, {MAX_WALK_SPEED_MPS:g}] m/s")
    step = min(speed_mps * STEP_PERIOD_S, MAX_STEP_M)
    period = step / speed_mps
    return params.with_overrides(
        gait={
            "step_length": step,
            "single_support_s": (1.0 - DOUBLE_SUPPORT_SHARE) * period,
            "double_support_s": DOUBLE_SUPPORT_SHARE * period,
        }
    )


def with_thrust(params: Params, on: bool) -> Params:
    """``params`` with ``[thrust] enabled = on``."""
    return params.with_overrides(thrust={"enabled": bool(on)})


def stepping_speed_mps(params: Params) -> float:
    """The gait's planned speed while stepping: ``step_length / (single + double support)``, m/s."""
    g = params.gait
    return g.step_length / (g.single_support_s + g.double_support_s)


def walk_options(params: Params, speed_mps: float | None, thrust: str | None) -> Params:
    """The walk's parameters for ``--speed`` (None: ``[gait]`` as given) and ``--thrust on|off``."""
    out = params if speed_mps is None else speed_gait(params, speed_mps)
    if thrust is not None:
        if thrust not in ("on", "off"):
            raise ParameterError("--thrust", thrust, "must be 'on' or 'off'")
        out = with_thrust(out, thrust == "on")
    return out


__all__ = ["STEP_PERIOD_S", "speed_gait", "stepping_speed_mps", "walk_options", "with_thrust"]
