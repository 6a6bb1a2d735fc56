"""The water current around the robot: uniform in space, given in time.

A constant velocity plus any number of pulses, each the push of water by a plate (the paper's
Section 3.2 and Fig 24: up to -0.15 m/s, then -0.2 m/s along x). Pulse ``k`` starts at
``pulse_start[k]``, rises over ``pulse_rise[k]`` on a half cosine to its peak velocity
``(pulse_peak_x[k], pulse_peak_y[k], pulse_peak_z[k])``, holds, and falls on a half cosine over
the same rise time so that it ends at ``pulse_start[k] + pulse_duration[k]``. The lists are
parallel (one entry per pulse) and may be empty. World axes: x forward, y left, z up.
"""

from __future__ import annotations

from ..errors import ParameterError
from .base import Section, section, spec


@section
class CurrentParams(Section):
    """Uniform current: constant part plus plate-push pulses (see the module docstring)."""

    SECTION = "current"

    velocity: tuple[float, ...] = spec(
        (0.0, 0.0, 0.0), unit="m/s", doc="constant current velocity (x, y, z)", length=3, low=-5.0, high=5.0
    )
    pulse_start: tuple[float, ...] = spec((), unit="s", doc="start time of each pulse", low=0.0, high=8.64e4)
    pulse_rise: tuple[float, ...] = spec(
        (), unit="s", doc="rise (and fall) time of each pulse", low=0.0, high=3600.0
    )
    pulse_duration: tuple[float, ...] = spec(
        (), unit="s", doc="total duration of each pulse", low=0.0, high=8.64e4
    )
    pulse_peak_x: tuple[float, ...] = spec(
        (), unit="m/s", doc="peak velocity of each pulse along x", low=-5.0, high=5.0
    )
    pulse_peak_y: tuple[float, ...] = spec(
        (), unit="m/s", doc="peak velocity of each pulse along y", low=-5.0, high=5.0
    )
    pulse_peak_z: tuple[float, ...] = spec(
        (), unit="m/s", doc="peak velocity of each pulse along z", low=-5.0, high=5.0
    )
    advection_speed: float = spec(
        0.5,
        unit="m/s",
        doc="speed c at which a push travels with the water (frozen pattern; upstream lead distance / c)",
        low=0.01,
        high=10.0,
    )

    @property
    def n_pulses(self) -> int:
        return len(self.pulse_start)

    @property
    def pulses(self) -> list[tuple[float, float, float, float, float, float]]:
        """Each pulse as ``(start s, rise s, duration s, peak_x, peak_y, peak_z m/s)``, the rows
        the model's current field holds (:func:`aquawalk.water.mjcf.current_floats`)."""
        return [
            (self.pulse_start[k], self.pulse_rise[k], self.pulse_duration[k],
             self.pulse_peak_x[k], self.pulse_peak_y[k], self.pulse_peak_z[k])
            for k in range(self.n_pulses)
        ]  # fmt: skip

    def check(self) -> None:
        n = len(self.pulse_start)
        for name in ("pulse_rise", "pulse_duration", "pulse_peak_x", "pulse_peak_y", "pulse_peak_z"):
            value = getattr(self, name)
            if len(value) != n:
                raise ParameterError(
                    f"current.{name}",
                    list(value),
                    f"must have one entry per pulse ({n}, as current.pulse_start)",
                )
        for k in range(n):
            if self.pulse_duration[k] < 2.0 * self.pulse_rise[k]:
                raise ParameterError(
                    f"current.pulse_duration[{k}]",
                    self.pulse_duration[k],
                    f"must be >= 2 * current.pulse_rise[{k}] ({2.0 * self.pulse_rise[k]:g})",
                )
