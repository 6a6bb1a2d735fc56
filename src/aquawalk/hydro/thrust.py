"""The Underwater Inverted Pendulum with thrusters (beyond the paper: its Section 5's future work).

The paper's UIP (Eq 1-8) with a thrust ``T = (T_x, T_z)`` (N, world axes, x forward, z up) on
the trunk, applied at the point ``(r_x, r_z)`` relative to the centre of mass (m; the default
thrusters of ``[robot.thrusters]`` sit at the centre of mass, ``r = 0``). Signs as in
docs/physics.md: ``D(v_rel) = (X_u + X_u|u| |v_rel|) v_rel`` with ``v_rel = v_fluid - xdot``.

Forces on the pendulum: ground ``(f_x, f_z)`` at the Uzmp p, net weight ``m g lambda`` down at
the centre of mass, damping ``D`` and thrust ``T`` (at the centre of mass + r)::

    f_z = m g lambda - T_z                                     (a thrust down, T_z < 0, presses)
    (m + m') xddot = f_x + D(v_fluid - xdot) + T_x
    (p - x) f_z + z f_x = r_z T_x - r_x T_z                     (no moment about the centre of mass)

so that the Uzmp, the moment about the ground of every force but the ground's over the normal
force (Eq 7-8 with thrust), is

    Uzmp = x + [- z (m + m') xddot + z D(v_fluid - xdot) + (z + r_z) T_x - r_x T_z] / (m g lambda - T_z)

and the dynamics (Eq 5-6 with thrust)

    xddot = [(m g lambda - T_z)(x - p) + z D(v_fluid - xdot) + (z + r_z) T_x - r_x T_z] / (z (m + m'))

With ``T = 0`` both are the paper's Eq 6 and 8 (physical sign) exactly. A forward thrust at
height ``z + r_z`` above the ground moves the Uzmp forward as a push of water does (Eq 13-14).

Slip (Eq 18 and 24 with thrust): the ground must supply ``f_x = (m + m') xddot - D - T_x``
inside ``|f_x| <= mu f_z``; at steady speed in still water,

    | X_u xdot + X_u|u| |xdot| xdot - T_x | <= mu (m g lambda + T_z,down),   T_z,down = -T_z

A forward thrust takes over part of the drag; a thrust down raises the friction limit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..params import Params
from .uip import StateSpace, UnderwaterPendulum, discretize_zoh

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class LinearThrustUzmp:
    """Eq 9 with thrust as a second input, about an operating point::

        Uzmp ~ x + velocity_gain xdot + acceleration_gain xddot
               + thrust_x_gain T_x + thrust_z_gain T_z + offset

    (s, s^2, m/N, m/N, m). At zero thrust and zero acceleration the first two gains and the
    offset are Eq 9's (:meth:`UnderwaterPendulum.linearize`) and ``thrust_x_gain = (z + r_z) /
    (m g lambda)``.
    """

    velocity_gain_s: float
    acceleration_gain_s2: float
    thrust_x_gain_m_per_n: float
    thrust_z_gain_m_per_n: float
    offset_m: float


@dataclasses.dataclass(frozen=True)
class ThrustStateSpace:
    """The jerk model of Eq 10-11 with the Uzmp output of Eq 12 and thrust feedthrough.

    State ``s = (x, xdot, xddot)``, inputs jerk ``u`` and thrust ``T = (T_x, T_z)``:
    ``s' = A s + B u`` (thrust does not move the planned centre of mass: the legs do),
    ``y = C s + D T + offset`` with ``y = (Uzmp, x, xdot)``.
    """

    jerk: StateSpace
    D: FloatArray  # (3, 2)


@dataclasses.dataclass(frozen=True)
class MinimumThrust:
    """The least thrust (N) that keeps the feet from sliding at a steady walking speed."""

    magnitude_n: float
    x_n: float
    z_n: float


@dataclasses.dataclass(frozen=True)
class ThrustPendulum:
    """The UIP of :class:`UnderwaterPendulum` with a thrust applied at ``(point_x_m, point_z_m)``
    relative to the centre of mass (see the module docstring)."""

    uip: UnderwaterPendulum
    point_x_m: float = 0.0
    point_z_m: float = 0.0

    @classmethod
    def from_params(cls, params: Params | None = None) -> ThrustPendulum:
        """The trunk of ``[body]`` with thrust applied at the mean position of ``[robot.thrusters]``.

        The mean is exact when all thrusters share a point (the default: the centre of mass).
        """
        p = params if params is not None else Params()
        th = p.robot.thrusters
        return cls(
            UnderwaterPendulum.from_params(p),
            point_x_m=float(np.mean(th.position_x)),
            point_z_m=float(np.mean(th.position_z)),
        )

    # -- forces --------------------------------------------------------------------------------
    def normal_force(self, thrust_z: ArrayLike) -> FloatArray:
        """The ground's normal force ``f_z = m g lambda - T_z`` (N)."""
        return np.asarray(self.uip.net_weight_n - np.asarray(thrust_z, dtype=float), dtype=float)

    def thrust_moment(self, thrust_x: ArrayLike, thrust_z: ArrayLike) -> FloatArray:
        """Moment about the ground point below the centre of mass, ``(z + r_z) T_x - r_x T_z`` (N m)."""
        tx, tz = np.asarray(thrust_x, dtype=float), np.asarray(thrust_z, dtype=float)
        return np.asarray((self.uip.com_height + self.point_z_m) * tx - self.point_x_m * tz, dtype=float)

    def ground_force_x(
        self, xd: ArrayLike, xdd: ArrayLike, thrust_x: ArrayLike, v_fluid: ArrayLike = 0.0
    ) -> FloatArray:
        """The ground's friction force ``f_x = (m + m') xddot - D(v_fluid - xdot) - T_x`` (N)."""
        u = self.uip
        xd_, xdd_, tx, vf = (np.asarray(a, dtype=float) for a in (xd, xdd, thrust_x, v_fluid))
        return np.asarray(u.apparent_mass_kg * xdd_ - u.damping(vf - xd_) - tx, dtype=float)

    # -- Eq 5-8 with thrust ----------------------------------------------------------------------
    def uzmp(
        self,
        x: ArrayLike,
        xd: ArrayLike,
        xdd: ArrayLike,
        thrust_x: ArrayLike = 0.0,
        thrust_z: ArrayLike = 0.0,
        v_fluid: ArrayLike = 0.0,
    ) -> FloatArray:
        """The Uzmp with thrust (Eq 8 with thrust, module docstring), m."""
        u = self.uip
        x_, xd_, xdd_, vf = (np.asarray(a, dtype=float) for a in (x, xd, xdd, v_fluid))
        z = u.com_height
        num = (
            -z * u.apparent_mass_kg * xdd_ + z * u.damping(vf - xd_) + self.thrust_moment(thrust_x, thrust_z)
        )
        return np.asarray(x_ + num / self._normal_checked(thrust_z), dtype=float)

    def acceleration(
        self,
        x: ArrayLike,
        xd: ArrayLike,
        zmp: ArrayLike,
        thrust_x: ArrayLike = 0.0,
        thrust_z: ArrayLike = 0.0,
        v_fluid: ArrayLike = 0.0,
    ) -> FloatArray:
        """UIP dynamics with thrust (Eq 5-6 with thrust): ``xddot`` (m/s^2) for the ground point ``zmp``."""
        u = self.uip
        x_, xd_, p_, vf = (np.asarray(a, dtype=float) for a in (x, xd, zmp, v_fluid))
        z = u.com_height
        n = self._normal_checked(thrust_z)
        num = n * (x_ - p_) + z * u.damping(vf - xd_) + self.thrust_moment(thrust_x, thrust_z)
        return np.asarray(num / (z * u.apparent_mass_kg), dtype=float)

    def _normal_checked(self, thrust_z: ArrayLike) -> FloatArray:
        n = self.normal_force(thrust_z)
        if np.any(n <= 0.0):
            raise ParameterError(
                "thrust_z",
                float(np.max(np.asarray(thrust_z, dtype=float))),
                f"must be < m g lambda ({self.uip.net_weight_n:g} N): more lifts the robot off the ground",
            )
        return n

    # -- Eq 9-12 with thrust -------------------------------------------------------------------
    def linearize(
        self,
        speed: float,
        direction: float = 1.0,
        *,
        thrust_x: float = 0.0,
        thrust_z: float = 0.0,
        acceleration: float = 0.0,
    ) -> LinearThrustUzmp:
        """Tangent of the Uzmp with thrust about ``xdot_0 = direction speed``, ``xddot_0``, ``T_0``.

        Velocity gain ``-z (X_u + 2 X_u|u| |xdot|_0) / N_0``, acceleration gain ``-z (m + m') / N_0``,
        thrust gains ``(z + r_z) / N_0`` and ``-r_x / N_0 + (Uzmp_0 - x) / N_0`` (the normal force
        ``N_0 = m g lambda - T_z,0`` divides the whole moment); the offset makes the tangent exact at
        the operating point.
        """
        if not (math.isfinite(speed) and speed >= 0):
            raise ParameterError("mpc.linearization_speed", speed, "must be >= 0")
        if direction not in (1.0, -1.0):
            raise ParameterError("direction", direction, "must be +1 or -1")
        for name, value in (("thrust_x", thrust_x), ("thrust_z", thrust_z), ("acceleration", acceleration)):
            if not math.isfinite(value):
                raise ParameterError(name, value, "must be finite")
        u = self.uip
        z = u.com_height
        w = float(self._normal_checked(thrust_z))
        xd0 = direction * speed
        shift0 = float(self.uzmp(0.0, xd0, acceleration, thrust_x, thrust_z))  # Uzmp_0 - x
        vel = -z * (u.linear_damping + 2.0 * u.quadratic_damping * speed) / w
        acc = -z * u.apparent_mass_kg / w
        gx = (z + self.point_z_m) / w
        gz = (-self.point_x_m + shift0) / w
        offset = shift0 - vel * xd0 - acc * acceleration - gx * thrust_x - gz * thrust_z
        return LinearThrustUzmp(
            velocity_gain_s=vel,
            acceleration_gain_s2=acc,
            thrust_x_gain_m_per_n=gx,
            thrust_z_gain_m_per_n=gz,
            offset_m=offset,
        )

    def state_space(self, speed: float, direction: float = 1.0, *, thrust_z: float = 0.0) -> ThrustStateSpace:
        """Continuous jerk model (Eq 10-11), output ``[Uzmp, x, xdot]`` (Eq 12) with thrust feedthrough."""
        lin = self.linearize(speed, direction, thrust_z=thrust_z)
        c = np.array([[1.0, lin.velocity_gain_s, lin.acceleration_gain_s2], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        jerk = StateSpace(
            A=np.diag([1.0, 1.0], k=1),
            B=np.array([0.0, 0.0, 1.0]),
            C=c,
            offset=np.array([lin.offset_m, 0.0, 0.0]),
        )
        d = np.zeros((3, 2))
        d[0] = (lin.thrust_x_gain_m_per_n, lin.thrust_z_gain_m_per_n)
        d.setflags(write=False)
        return ThrustStateSpace(jerk=jerk, D=d)

    def discrete_state_space(
        self, speed: float, dt: float, direction: float = 1.0, *, thrust_z: float = 0.0
    ) -> ThrustStateSpace:
        """Zero-order-hold discretization of :meth:`state_space` (the feedthrough is unchanged)."""
        ss = self.state_space(speed, direction, thrust_z=thrust_z)
        return ThrustStateSpace(jerk=discretize_zoh(ss.jerk, dt), D=ss.D)

    # -- Eq 24 with thrust ---------------------------------------------------------------------
    def slip_velocity_limit(self, thrust_x: float = 0.0, thrust_z: float = 0.0) -> float:
        """Largest steady speed ``xdot >= 0`` (m/s) with Eq 24 with thrust,
        ``|X_u xdot + X_u|u| xdot^2 - T_x| <= mu (m g lambda - T_z)``.

        Eq 24 when ``T = 0``. Raises when ``T_z >= m g lambda`` (no ground contact) and returns
        0.0 when the thrust alone makes the feet slide backwards at every speed (``T_x < -mu N``).
        A forward thrust beyond ``mu N`` makes standing still slide forwards; the limit returned is
        still the upper end of the speeds that do not slide (see :meth:`slip_velocity_range`).
        """
        return self.slip_velocity_range(thrust_x, thrust_z)[1]

    def slip_velocity_range(self, thrust_x: float = 0.0, thrust_z: float = 0.0) -> tuple[float, float]:
        """The steady speeds ``[low, high]`` (m/s, >= 0) at which the feet do not slide (Eq 24 + T)."""
        for name, value in (("thrust_x", thrust_x), ("thrust_z", thrust_z)):
            if not math.isfinite(value):
                raise ParameterError(name, value, "must be finite")
        u = self.uip
        cap = u.friction * float(self._normal_checked(thrust_z))
        hi_force, lo_force = thrust_x + cap, thrust_x - cap
        if hi_force < 0.0:
            return (0.0, 0.0)
        high = self.uip.speed_for_drag(hi_force)
        low = self.uip.speed_for_drag(lo_force) if lo_force > 0.0 else 0.0
        return (low, high)

    def min_thrust_for_walk(self, speed: float) -> MinimumThrust:
        """The least thrust magnitude (N) with which the feet do not slide at the steady ``speed`` (m/s).

        The drag ``F = X_u |v| + X_u|u| v^2`` beyond the friction ``c = mu m g lambda`` must be taken
        by ``T_x - mu T_z >= F - c`` (along the walk); the nearest point of that half plane is
        ``T = (F - c) (1, -mu) / (1 + mu^2)``, of magnitude ``(F - c) / sqrt(1 + mu^2)``: a forward
        thrust that also presses the robot down. Zero when the feet alone hold (Eq 24).
        """
        if not math.isfinite(speed):
            raise ParameterError("walk_speed", speed, "must be finite")
        u = self.uip
        v = abs(speed)
        excess = float(u.damping(v)) - u.friction * u.net_weight_n
        if excess <= 0.0:
            return MinimumThrust(0.0, 0.0, 0.0)
        mu = u.friction
        sign = 1.0 if speed >= 0 else -1.0
        k = excess / (1.0 + mu * mu)
        return MinimumThrust(magnitude_n=excess / math.sqrt(1.0 + mu * mu), x_n=sign * k, z_n=-mu * k)


def thrust_analysis(
    params: Params,
    thrust_x_n: float | None = None,
    thrust_z_n: float | None = None,
    walk_speed_mps: float | None = None,
) -> dict[str, float]:
    """The thrust numbers of ``aquawalk analyze``: slip limit for a thrust, least thrust for a walk."""
    tp = ThrustPendulum.from_params(params)
    out: dict[str, float] = {}
    if thrust_x_n is not None or thrust_z_n is not None:
        tx = 0.0 if thrust_x_n is None else thrust_x_n
        tz = 0.0 if thrust_z_n is None else thrust_z_n
        out["thrust_x_n"] = tx
        out["thrust_z_n"] = tz
        out["slip_velocity_limit_with_thrust_mps"] = tp.slip_velocity_limit(tx, tz)
    if walk_speed_mps is not None:
        m = tp.min_thrust_for_walk(walk_speed_mps)
        out["walk_speed_mps"] = walk_speed_mps
        out["min_thrust_for_walk_n"] = m.magnitude_n
        out["min_thrust_for_walk_x_n"] = m.x_n
        out["min_thrust_for_walk_z_n"] = m.z_n
    return out


__all__ = [
    "LinearThrustUzmp",
    "MinimumThrust",
    "ThrustPendulum",
    "ThrustStateSpace",
    "thrust_analysis",
]
