"""Sensors beyond the prototype's: the upstream flow sensor (strategy ``upstream``).

``[sensor.upstream]``: a Doppler current profiler on the trunk looking upstream (along +x, against
the paper's pushes along -x), reading the flow at ``distance`` ahead of the robot ``rate`` times a
second with white noise ``noise``; each reading reaches the controller ``latency`` after it was
measured. How the push travels to the robot (``[current] advection_speed``) is in
``docs/simulation.md``.
"""

from __future__ import annotations

import dataclasses

from .base import Section, spec


@dataclasses.dataclass(frozen=True)
class UpstreamSensorParams(Section):
    """The upstream flow sensor (a Doppler current profiler); see the module docstring."""

    SECTION = "sensor.upstream"

    distance: float = spec(
        1.0, unit="m", doc="distance upstream of the robot at which the flow is read", low=0.05, high=20.0
    )
    noise: float = spec(
        0.01, unit="m/s", doc="white noise of a reading (standard deviation)", low=0.0, high=0.5
    )
    rate: float = spec(10.0, unit="1/s", doc="readings per second", low=0.1, high=250.0)
    latency: float = spec(
        0.1, unit="s", doc="delay from a measurement to its arrival at the controller", low=0.0, high=5.0
    )


@dataclasses.dataclass(frozen=True)
class ExtraSensorParams(Section):
    """Sensors the prototype does not carry (``[sensor]``)."""

    SECTION = "sensor"

    upstream: UpstreamSensorParams = spec(UpstreamSensorParams(), doc="upstream flow sensor")  # noqa: RUF009
