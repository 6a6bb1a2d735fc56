"""Energy of a closed-loop run: thrusters' electrical energy, the cylinders' work, cost of transport.

From :attr:`RunResult.energy` (one row per controller period, :data:`ENERGY_COLUMNS`):

- ``thrust_energy_j``: the thrusters' electrical energy, the integral of ``sum_i k_i |T_i|^p``
  (``[robot.thrusters]`` power curve) over the run, J;
- ``hydraulic_work_j``: the cylinders' mechanical work, the integral of ``sum_j |F_j v_j|``
  (force times rod speed, both signs counted: a valve-controlled cylinder spends flow braking
  too), J; the pump's and valves' losses are not modelled;
- ``cost_of_transport``: ``(thrust_energy_j + hydraulic_work_j) / (W d)``, with the whole robot's
  net weight ``W`` (trunk, boom and legs, ``m g lambda`` each) and the distance walked ``d``;
  dimensionless (``None`` when the robot did not move forward);
- ``max_thrust_n``: the largest magnitude of the total thrust ``(T_x, T_z)``, N.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..params import Params
from ..robot import net_weight_n
from .runner import ENERGY_COLUMNS, RunResult

#: below this distance (m) a cost of transport is not reported
MIN_DISTANCE_M = 1e-3


def energy_summary(run: RunResult, params: Params) -> dict[str, Any]:
    """``thrust_energy_j``, ``hydraulic_work_j``, ``cost_of_transport``, ``max_thrust_n`` of a run."""
    e = run.energy if run.energy is not None else np.zeros((0, len(ENERGY_COLUMNS)))
    dt = params.control.period_s
    thrust_j = float(e[:, 2].sum() * dt)
    hyd_j = float(e[:, 3].sum() * dt)
    max_thrust = float(np.max(np.hypot(e[:, 0], e[:, 1]))) if e.shape[0] else 0.0
    log = run.log
    distance = float(log["x"][-1] - log["x"][0]) if log.data.shape[0] else 0.0
    cot = (thrust_j + hyd_j) / (net_weight_n(params) * distance) if distance > MIN_DISTANCE_M else None
    return {
        "thrust_energy_j": thrust_j,
        "hydraulic_work_j": hyd_j,
        "cost_of_transport": cot,
        "max_thrust_n": max_thrust,
    }


def thrust_summary(run: RunResult, params: Params) -> dict[str, Any]:
    """``thrust`` (on or off) and :func:`energy_summary` of a run."""
    return {"thrust": params.thrust.enabled, **energy_summary(run, params)}


__all__ = ["energy_summary", "thrust_summary"]
