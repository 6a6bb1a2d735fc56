"""The current: uniform in space, given in time (constant part plus plate-push pulses).

The law is :func:`aquawalk.water.law.current_at` (Fig 24's half-cosine pulses), the one the
water inside MuJoCo's step evaluates at every physics step; :class:`CurrentField` evaluates the
same law from Python (its compiled form) for the sensors that sample the current and for the
experimenter's log.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..compiled import as_python, kernel
from ..params import CurrentParams
from ..water.law import PULSE, current_at

FloatArray = NDArray[np.float64]


@kernel
def evaluate_current(constant: FloatArray, pulses: NDArray[np.void], t: float, out: FloatArray) -> None:
    """:func:`~aquawalk.water.law.current_at` as a kernel of its own."""
    current_at(constant, pulses, t, out)


def push_rise_s(duration_s: float) -> float:
    """The rise (and fall) time of a sweep's push of ``duration_s`` (s): 0.3 s, or half the push
    (the sweeps' ``recover`` cases and the push ceiling, :mod:`aquawalk.balance.ceiling`)."""
    return min(0.3, 0.5 * duration_s)


def pulse_records(params: CurrentParams) -> NDArray[np.void]:
    """The pulses of ``params`` as :data:`~aquawalk.water.law.PULSE` records."""
    pulses = np.zeros(params.n_pulses, dtype=PULSE)
    for k in range(params.n_pulses):
        pulses[k]["start"], pulses[k]["rise"] = params.pulse_start[k], params.pulse_rise[k]
        pulses[k]["duration"] = params.pulse_duration[k]
        pulses[k]["peak"] = (params.pulse_peak_x[k], params.pulse_peak_y[k], params.pulse_peak_z[k])
    return pulses


class CurrentField:
    """Fluid velocity ``v(t)`` (m/s, world x, y, z) and its time derivative (m/s^2).

    ``compiled = False``: the law's Python source (the same source)."""

    def __init__(self, params: CurrentParams, compiled: bool = True) -> None:
        self.params = params
        self.constant = np.array(params.velocity, dtype=float)
        self.pulses = pulse_records(params)
        self.is_constant = params.n_pulses == 0
        self._out = np.zeros(6)
        self._fn = evaluate_current if compiled else as_python(evaluate_current)

    def at(self, t: float) -> tuple[float, float, float, float, float, float]:
        """``(vx, vy, vz, ax, ay, az)`` at time ``t`` s as plain floats (m/s, m/s^2)."""
        self._fn(self.constant, self.pulses, float(t), self._out)
        vx, vy, vz, ax, ay, az = self._out.tolist()
        return vx, vy, vz, ax, ay, az

    def evaluate(self, t: float, velocity_out: FloatArray, acceleration_out: FloatArray) -> None:
        """Write ``v(t)`` and ``dv/dt(t)`` into the given (3,) arrays."""
        self._fn(self.constant, self.pulses, float(t), self._out)
        velocity_out[:] = self._out[:3]
        acceleration_out[:] = self._out[3:]

    def velocity(self, t: float) -> FloatArray:
        """Fluid velocity at time ``t`` s, shape (3,), m/s."""
        return np.array(self.at(t)[:3])

    def acceleration(self, t: float) -> FloatArray:
        """Fluid acceleration at time ``t`` s, shape (3,), m/s^2."""
        return np.array(self.at(t)[3:])


def paper_pushes(params: CurrentParams | None = None) -> CurrentParams:
    """The two plate pushes of Section 3.2 (Fig 24): -0.15 m/s at 0 s, -0.2 m/s at 5 s, along x.

    The paper gives the peaks and times only; rise 0.3 s and duration 1.5 s are our choice.
    """
    import dataclasses

    base = params if params is not None else CurrentParams()
    return dataclasses.replace(
        base,
        pulse_start=(0.0, 5.0),
        pulse_rise=(0.3, 0.3),
        pulse_duration=(1.5, 1.5),
        pulse_peak_x=(-0.15, -0.2),
        pulse_peak_y=(0.0, 0.0),
        pulse_peak_z=(0.0, 0.0),
    )
