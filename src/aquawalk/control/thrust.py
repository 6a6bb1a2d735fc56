"""The controller's use of the thrusters (beyond the paper: its Section 5).

With ``[thrust] enabled`` the walking controller plans with the thrust MPC of
:mod:`aquawalk.planning.thrust_mpc`
(jerk and thrust, the slip constraint of Eq 24 with thrust) and, every period, this module

1. turns the planned thrust into thruster commands (:func:`~aquawalk.sim.thrusters.allocate`),
   with a lead of the thrusters' time constant ``tau`` on the planned change
   (``T_cmd = T + tau dT/dt``) so that the lagged thrust follows the plan;
2. keeps an estimate of the thrust the thrusters give (the same first-order lag, from the
   commands sent: the prototype has no thrust sensor), which
3. the force distribution of Eq 16-18 subtracts from what the ground must give: the thrust is an
   external force on the trunk in Eq 15, like the water's (so ``J_c^T f`` carries only the rest).
   It acts at the trunk's centre of mass there (exact for the default thrusters; the moment of
   thrusters mounted elsewhere is left to the boom, or to the feet on a free mount).

The centre of pressure the force QP asks for stays the planner's Uzmp, which leaves out the
thrust's moment as it leaves out most of the drag's (see :mod:`aquawalk.planning.thrust_mpc`).

Thrust commands are in N per thruster, in the order of ``[robot.thrusters]``. On the free mount
the thrusters pitch with the trunk: the plan's world thrust is turned into the trunk's frame with
the measured pitch (:meth:`ThrustControl.step`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..params import Params
from ..planning.factory import method_dt
from ..planning.planner import JerkModel, planner_pendulum
from ..planning.thrust_mpc import ThrustMpcPlanner, make_thrust_planner
from ..thrusters import allocate, direction_vectors

FloatArray = NDArray[np.float64]


class ThrustControl:
    """Thruster commands and the thrust estimate of the walking controller (module docstring)."""

    def __init__(self, params: Params, planner: ThrustMpcPlanner, period_s: float) -> None:
        th = params.robot.thrusters
        self.params = params
        self.planner = planner
        self.period = period_s
        self.tau = np.asarray(th.time_constant_s, dtype=float)
        self._alpha = 1.0 - np.exp(-period_s / self.tau)
        self.directions = direction_vectors(th)
        self.command = np.zeros(th.count)
        self.estimate = np.zeros(th.count)
        self.force_xz = np.zeros(2)

    def reset(self) -> None:
        self.command[:] = 0.0
        self.estimate[:] = 0.0
        self.force_xz[:] = 0.0

    def step(self, pitch_rad: float = 0.0) -> FloatArray:
        """Commands (N per thruster) for the planner's current thrust; updates the estimate.

        The plan's thrust is in world axes, the thrusters are fixed to the trunk: with the trunk
        pitched by ``pitch_rad`` (rad, > 0 leaning its top forward; 0 on the boom mount) the plan
        is turned into the trunk's frame before the allocation, and the estimate back into the
        world's, ``world = R(pitch) trunk`` with ``x_w = cos x_t + sin z_t``, ``z_w = -sin x_t + cos z_t``.
        """
        p = self.planner
        dt = p.dt
        now, nxt = p.thrust_xz, p.thrust_next_xz
        lead = float(np.mean(self.tau))
        want = now + lead * (nxt - now) / dt
        if pitch_rad != 0.0:
            c, s = math.cos(pitch_rad), math.sin(pitch_rad)
            want = np.array([c * want[0] - s * want[1], s * want[0] + c * want[1]])
        self.command[:] = allocate(self.params, want)
        self.estimate += self._alpha * (self.command - self.estimate)
        np.dot(self.estimate, self.directions, out=self.force_xz)
        if pitch_rad != 0.0:
            fx, fz = float(self.force_xz[0]), float(self.force_xz[1])
            self.force_xz[0], self.force_xz[1] = c * fx + s * fz, -s * fx + c * fz
        return self.command

    def power_w(self) -> float:
        """Electrical power of the estimated thrust, W (for logs; the twin measures its own)."""
        th = self.params.robot.thrusters
        return float(np.dot(th.power_coefficient, np.abs(self.estimate) ** th.power_exponent))


def make_thrust_control(
    params: Params, method: str, planner_model: str, replan_s: float
) -> tuple[ThrustMpcPlanner, ThrustControl]:
    """The thrust MPC (believing in ``planner_model``) and the thrust control of a controller.

    ``method`` ``mpc`` plans without the support constraint, ``mpc-constrained`` with it; the
    preview controller has no thrust inputs. With ``[thrust] plan_drag_compensated`` (the default)
    the planner's Uzmp is the pendulum's without damping (the thrust takes over the drag, the
    paper's Section 5); its slip constraint keeps the real drag. On the free mount the plan keeps
    the drag whatever that setting: there the pitch balance needs the Uzmp the feet really carry
    (measured: the drag-free plan tipped the free robot at 0.05-0.15 m/s with no thrust used, the
    plan with the drag walked them; docs/thrust.md).
    """
    if method not in ("mpc", "mpc-constrained"):
        raise ParameterError(
            "thrust.enabled", True, f"needs the method 'mpc' or 'mpc-constrained' (not {method!r})"
        )
    pend = planner_pendulum(params, planner_model)
    if params.thrust.plan_drag_compensated and params.robot.mount != "free":
        pend = dataclasses.replace(pend, linear_damping=0.0, quadratic_damping=0.0)
    jm = JerkModel.build(pend, params.mpc.linearization_speed, method_dt(params, method))
    planner = make_thrust_planner(params, jm, replan_dt=replan_s, support=method == "mpc-constrained")
    return planner, ThrustControl(params, planner, params.control.period_s)


__all__ = ["ThrustControl", "make_thrust_control"]
