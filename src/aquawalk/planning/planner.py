"""The common interface of the pattern generators, and the planner's model of the robot.

Conventions shared by every planner (SI units, world frame, along the walking direction x):

- ``state`` is the CoM state ``[x, xdot, xddot]`` in m, m/s, m/s^2 (a float64 array of 3);
- ``ref_window[i]`` is the Uzmp reference (m) at ``t_k + i dt`` for ``i = 0 .. horizon``, so
  ``ref_window[0]`` is the current sample; its length is :attr:`Planner.window_length`;
- :meth:`Planner.update` returns the jerk (m/s^3) to hold over the next ``dt`` seconds; the
  state then follows the exact zero-order-hold step of Eq 10-11 (:meth:`Planner.propagate`).

A planner may be re-planned from a measured state at any sample: ``update(measured, window)``.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import jitable
from ..errors import ParameterError
from ..hydro import UnderwaterPendulum
from ..params import Params

FloatArray = NDArray[np.float64]

PlannerModelName = Literal["full", "damping-only", "terrestrial"]
#: The models a planner may believe in: the Uzmp (Eq 8), Kojio et al.'s ZMP with damping only,
#: and the terrestrial cart-table ZMP.
PLANNER_MODELS: tuple[str, ...] = ("full", "damping-only", "terrestrial", "whole")


def planner_pendulum(params: Params, model: str = "full") -> UnderwaterPendulum:
    """The pendulum the planner believes in: ``full`` (the trunk, Table 2), ``damping-only``,
    ``terrestrial``, or ``whole``: the whole robot's water, every body's drag and added mass at its
    height (:meth:`aquawalk.balance.ceiling.ReducedRobot.pendulum`)."""
    if model == "whole":
        from ..balance.ceiling import ReducedRobot

        return ReducedRobot.from_params(params).pendulum(params.fluid.gravity)
    uip = UnderwaterPendulum.from_params(params)
    if model == "full":
        return uip
    if model == "damping-only":
        return uip.damping_only()
    if model == "terrestrial":
        return uip.terrestrial()
    raise ParameterError(
        "planner model", model, "must be one of " + ", ".join(repr(m) for m in PLANNER_MODELS)
    )


@jitable
def jerk_step(x: float, xd: float, xdd: float, jerk: float, dt: float) -> tuple[float, float, float]:
    """The exact zero-order-hold step of the CoM's jerk model (Eq 10-11): ``(x, xd, xdd)`` after
    ``dt`` s of the constant ``jerk`` (m/s^3)."""
    return (
        x + dt * xd + 0.5 * dt * dt * xdd + math.pow(dt, 3.0) / 6.0 * jerk,
        xd + dt * xdd + 0.5 * dt * dt * jerk,
        xdd + dt * jerk,
    )


@dataclasses.dataclass(frozen=True)
class JerkModel:
    """The discrete jerk model (Eq 10-12) with the linearized Uzmp output (Eq 9).

    ``s_{k+1} = A s_k + B u_k``, ``Uzmp_k = C s_k + offset_m``; ``dt`` in s.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    offset_m: float
    dt: float
    pendulum: UnderwaterPendulum

    @classmethod
    def build(cls, pendulum: UnderwaterPendulum, speed_mps: float, dt: float) -> JerkModel:
        ss = pendulum.discrete_state_space(speed_mps, dt)
        return cls(
            A=np.array(ss.A),
            B=np.array(ss.B),
            C=np.array(ss.C[0]),
            offset_m=float(ss.offset[0]),
            dt=dt,
            pendulum=pendulum,
        )

    @property
    def divergent_row(self) -> FloatArray:
        """``[1, c, 0]`` with ``xi = x + c xdot`` the divergent component of motion.

        For the Uzmp-driven pendulum ``xddot = (x + g_v xdot - p) / |g_a|`` (Eq 9 solved for
        xddot), the unstable mode is ``x + c xdot`` with ``c = 1/|s_stable|``, ``s_stable`` the
        negative root of ``1 + g_v s + g_a s^2``; it is ``x + xdot/omega`` in the terrestrial limit.
        """
        gv, ga = float(self.C[1]), float(self.C[2])
        roots = np.roots([ga, gv, 1.0]).real
        stable = float(roots.min())
        if ga >= 0.0 or stable >= 0.0:
            raise ParameterError("body", (gv, ga), "the Uzmp output has no divergent mode (check [body])")
        return np.array([1.0, 1.0 / abs(stable), 0.0])


class Planner(abc.ABC):
    """A pattern generator: CoM state and Uzmp reference window in, jerk out."""

    #: short name used on the command line
    method: str = ""

    def __init__(self, model: JerkModel, horizon: int) -> None:
        self.model = model
        self.dt = model.dt
        self.horizon = horizon
        self.window_length = horizon + 1
        #: largest constraint violation of the last update (m or m/s); 0 for unconstrained planners
        self.last_violation = 0.0

    def reset(self, state: ArrayLike | None = None) -> None:  # noqa: B027 - optional hook
        """Forget any internal memory (integrators, warm starts); ``state`` is the new start."""

    @abc.abstractmethod
    def update(
        self,
        state: FloatArray,
        ref_window: FloatArray,
        lower_window: FloatArray | None = None,
        upper_window: FloatArray | None = None,
    ) -> float:
        """One planner sample: the jerk (m/s^3) to apply over the next ``dt``.

        ``lower_window``/``upper_window`` (same layout as ``ref_window``) are the support
        region's bounds on the Uzmp; only the constrained MPC uses them.
        """

    def propagate(
        self, state: FloatArray, jerk: float, out: FloatArray, dt: float | None = None
    ) -> FloatArray:
        """The exact zero-order-hold step of Eq 10-11 into ``out`` (may be ``state``).

        ``dt`` defaults to the planner's sample time; a shorter one interpolates within a sample.
        """
        out[0], out[1], out[2] = jerk_step(
            float(state[0]), float(state[1]), float(state[2]), float(jerk), self.dt if dt is None else dt
        )
        return out

    def output(self, state: FloatArray) -> float:
        """The planner model's linearized Uzmp (Eq 9, with its affine term) of ``state``, m."""
        c = self.model.C
        return float(c[0] * state[0] + c[1] * state[1] + c[2] * state[2]) + self.model.offset_m
