"""The upstream flow sensor (beyond the prototype): a Doppler current profiler looking upstream.

The twin's current is uniform in space and given in time at the robot, ``v_robot(t)``
(:mod:`aquawalk.sim.current`). For this sensor a push is a *frozen pattern* carried by the water
at the advection speed ``c`` (``[current] advection_speed``), travelling along -x (the paper's
pushes come from +x): at a point ``x`` upstream of the robot,

    v(x, t) = v_push(t - (x_sensor - x) / c)

with ``v_push`` the flow passing the sensor at ``x_sensor = x_robot + distance``; at the robot
(``x = x_robot``) this is ``v_robot(t) = v_push(t - distance / c)``, i.e. the sensor reads
``v_push(t) = v_robot(t + distance / c)``: the flow that reaches the robot ``distance / c``
seconds later. (A lasting current is part of the pattern as well.)

The sensor (``[sensor.upstream]``) samples every ``1 / rate`` seconds with white Gaussian noise
``noise`` (seeded) along x; a sample measured at ``t_m`` reaches the controller at
``t_m + latency``. :meth:`UpstreamFlowSensor.latest` is the newest sample available at ``t``.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Params
from .current import CurrentField


class UpstreamFlowSensor:
    """The Doppler profiler: ``latest(t)`` -> ``(t_measured, v_mps)`` (see the module docstring)."""

    def __init__(self, params: Params, current: CurrentField, rng: np.random.Generator) -> None:
        u = params.sensor.upstream
        self.distance_m = u.distance
        self.noise_mps = u.noise
        self.period_s = 1.0 / u.rate
        self.latency_s = u.latency
        self.advection_speed_mps = params.current.advection_speed
        #: how long before the robot the sensor sees a push, s
        self.lead_s = u.distance / params.current.advection_speed
        self.current = current
        self.rng = rng
        self.reset()

    def reset(self) -> None:
        self._k = -1
        self._t = -1.0
        self._v = 0.0

    def flow_at_sensor(self, t: float) -> float:
        """The true flow along x at the sensor's measuring point at ``t`` (m/s)."""
        return self.current.at(t + self.lead_s)[0]

    def latest(self, t: float) -> tuple[float, float]:
        """The newest sample that has reached the controller at ``t``: (measured at, value), s and m/s.

        Before the first sample has arrived: ``(-1.0, 0.0)`` (sample times are >= 0).
        """
        k = math.floor((t - self.latency_s) / self.period_s + 1e-9)
        if k > self._k and k >= 0:
            self._k = k
            self._t = k * self.period_s
            self._v = self.flow_at_sensor(self._t) + self.noise_mps * float(self.rng.standard_normal())
        return self._t, self._v
