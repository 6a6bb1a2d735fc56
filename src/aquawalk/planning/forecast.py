"""The flow over the MPC's horizon: held, forecast from an upstream sensor, or the true future flow.

A forecast fills a window of the world flow along x (m/s) at the planner's samples
``t + i dt``, ``i = 0 .. Np`` (the layout of the Uzmp reference window):

- :class:`HeldFlow`: the sensed flow now, held over the horizon (flow-mpc, footstep-mpc);
- :class:`UpstreamForecast`: the readings of the upstream flow sensor (``[sensor.upstream]``,
  :mod:`aquawalk.sim.upstream`) shifted by the advection time ``distance / c``: the push is a
  frozen pattern travelling with the water, ``v(x, t) = v_push(t - (x_sensor - x) / c)``, so the
  flow at the robot at ``tau`` is what the sensor read at ``tau - distance / c``. Where the
  horizon reaches past the latest reading, that reading is held; where it asks for water that
  passed the sensor before its first reading (the first ``distance / c`` of a run), the flow
  sensed at the robot now is held (before, the first reading was: a push already between the
  sensor and the robot at the start was never seen, one read at the start was placed too early);
- :class:`OracleFlow`: the true current of ``[current]`` (an upper bound: no real sensor).
"""

from __future__ import annotations

import abc
import math
from typing import Any

import numpy as np

from ..params import CurrentParams, Params
from .planner import FloatArray


class FlowForecast(abc.ABC):
    """The world flow along x over the horizon (m/s)."""

    def __init__(self, length: int) -> None:
        self.length = length

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Forget past readings."""

    def observe(self, t: float, v_world_x: float, readings: Any) -> None:  # noqa: B027 - optional hook
        """Take this period's readings (``readings``: the controller's sensor readings)."""

    @abc.abstractmethod
    def window(self, t: float, out: FloatArray) -> FloatArray:
        """The flow at ``t + i dt`` for ``i < length`` into ``out`` (m/s)."""


class HeldFlow(FlowForecast):
    """The sensed world flow, held over the horizon."""

    def __init__(self, length: int) -> None:
        super().__init__(length)
        self._v = 0.0

    def reset(self) -> None:
        self._v = 0.0

    def observe(self, t: float, v_world_x: float, readings: Any) -> None:
        self._v = v_world_x

    def window(self, t: float, out: FloatArray) -> FloatArray:
        out[:] = self._v
        return out


class OracleFlow(FlowForecast):
    """The true current of ``[current]`` at the horizon's samples (the controller is told the truth)."""

    def __init__(self, current: CurrentParams, length: int, dt: float) -> None:
        super().__init__(length)
        from ..sim.current import CurrentField

        self.field = CurrentField(current)
        self._dt = dt

    def window(self, t: float, out: FloatArray) -> FloatArray:
        at, dt = self.field.at, self._dt
        for i in range(self.length):
            out[i] = at(t + i * dt)[0]
        return out


class UpstreamForecast(FlowForecast):
    """The upstream sensor's readings, advected to the robot (see the module docstring).

    Readings arrive as ``(upstream_time, upstream_velocity)`` on the controller's readings: the
    time the sample was measured (s) and its value (m/s, world x). Up to ``capacity`` are kept.
    """

    def __init__(self, params: Params, length: int, dt: float, capacity: int = 256) -> None:
        super().__init__(length)
        u = params.sensor.upstream
        self.lead_s = u.distance / params.current.advection_speed
        self._dt = dt
        self._t = np.full(capacity, -math.inf)
        self._v = np.zeros(capacity)
        self._n = 0
        self._last_t = -math.inf
        #: the world flow sensed at the robot (m/s): the horizon's flow before the first reading
        self._local = 0.0
        self._offsets = np.arange(length) * dt - self.lead_s
        self._query = np.zeros(length)

    def reset(self) -> None:
        self._n = 0
        self._last_t = -math.inf
        self._local = 0.0

    def observe(self, t: float, v_world_x: float, readings: Any) -> None:
        self._local = v_world_x
        tm = float(readings.upstream_time)
        if not (tm >= 0.0 and tm > self._last_t):  # none yet (-1), or no new sample
            return
        cap = self._t.size
        if self._n == cap:  # drop the oldest half
            half = cap // 2
            self._t[:half] = self._t[half:]
            self._v[:half] = self._v[half:]
            self._n = half
        self._t[self._n] = tm
        self._v[self._n] = float(readings.upstream_velocity)
        self._n += 1
        self._last_t = tm

    def window(self, t: float, out: FloatArray) -> FloatArray:
        if self._n == 0:
            out[:] = self._local
            return out
        np.add(self._offsets, t, out=self._query)
        n = self._n
        out[:] = np.interp(self._query, self._t[:n], self._v[:n], left=self._local)
        return out
