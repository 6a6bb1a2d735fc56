"""The Underwater Inverted Pendulum (UIP) and the underwater zero moment point (Uzmp).

Equations 1-14 and 24 of the paper, in SI units, along the walking direction x and, for a
current from any heading, on horizontal vectors ``(x, y)`` (the ``*_xy`` and ``*_heading``
methods; docs/physics.md, "The Uzmp in 3-D"). The law is written once, on vectors: the damping of
Eq 4 is ``D(v) = (X + X_q |v|) v`` with ``|v|`` the Euclidean speed of the relative flow (per-axis
magnitudes ``(X_u, Y_v)``, ``(X_u|u|, Y_v|v|)``, isotropic by default), and every planar function
is the vector one on ``(x, 0)``. Headings are in degrees toward which the flow goes: 0 deg along
+x, 90 deg along +y.

Sign convention (read this before the equations)
------------------------------------------------
Table 2 gives the damping constants as positive magnitudes, ``X_u = 18.6 N s/m`` and
``X_u|u| = 134.4 N s^2/m^2``. The damping force of Eq 4 is written here as a function of the
velocity of the fluid *relative to the body*, ``v_rel = v_fluid - xdot``::

    D(v_rel) = (X_u + X_u|u| |v_rel|) v_rel        [N]          (Eq 4)

so that a body moving at ``+u`` through still water feels ``D(-u) = -(X_u + X_u|u| u) u``: a drag
against its motion, as it must (Fossen writes the same force with negative derivatives
``X_u < 0``). A current ``v`` on a body at rest pushes it with ``D(v)``, the force of Eq 13.

Moments about the ground contact of the pendulum (mass m at height z, added mass m', net
weight ``m g lambda`` acting at the centre of mass, ground force ``(f_x, f_z)`` at the Uzmp p)::

    f_z = m g lambda                          (z held constant)
    (m + m') xddot = f_x + D(v_fluid - xdot)
    (p - x) f_z + z f_x = 0                   (no moment about the centre of mass)

give the UIP dynamics (Eq 5-6, ``tau = m g lambda p`` by Eq 7)::

    xddot = [m g lambda (x - p) + z D(v_fluid - xdot)] / (z (m + m'))

and the Uzmp (Eq 8)::

    Uzmp = x - z (m + m') xddot / (m g lambda) + z D(v_fluid - xdot) / (m g lambda)

In still water the damping term is ``- z (X_u + X_u|u| |xdot|) xdot / (m g lambda)``: the paper's
Eq 5, 6, 8, 9 and 12 carry the opposite sign, which would make the water *push* a moving body
forward (an anti-damped pendulum). This module implements the physical sign. The two readings
agree on Eq 13-14 (a current ``v`` on a robot at rest), and the test suite checks the equivalence
"body at +u in still water" == "current -u on a body at rest".

With ``lambda = 1``, ``m' = 0`` and no damping everything here reduces to Kajita's cart-table
ZMP, ``p = x - (z / g) xddot``.

Numbers with the defaults (Table 2)::

    m g lambda            = 4 * 9.8 * 0.7                     = 27.44 N
    effective gravity     = g lambda m / (m + m') = 27.44/8.2 = 3.3463 m/s^2
    pendulum rate omega   = sqrt(3.3463 / 0.7)                = 2.1864 1/s
    Eq 9 velocity gain    = -0.7 (18.6 + 2*134.4*0.02) / 27.44 = -0.6116 s
    Eq 9 acceleration gain = -0.7 * 8.2 / 27.44               = -0.2092 s^2
    Eq 14 at v = -0.15 m/s = 0.7 (18.6 + 134.4*0.15)(-0.15)/27.44 = -0.1483 m
    Eq 24 slip limit: 134.4 v^2 + 18.6 v = 0.8 * 27.44         -> v = 0.3408 m/s
    Eq 14 in 3-D, 0.15 m/s toward 90 deg = (0, 0.1483) m; toward 270 deg (0, -0.1483) m
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import jitable
from ..errors import ParameterError, SolverError
from ..files import write_columns_csv
from ..params import BodyParams, FluidParams, Params

FloatArray = NDArray[np.float64]

#: Alexander's (1984) walk-to-run threshold on the Froude number v^2 / (g l).
FROUDE_WALK_LIMIT = 0.5


def horizontal_damping_force(v_rel: ArrayLike, linear: ArrayLike, quadratic: ArrayLike) -> FloatArray:
    """Hydrodynamic damping force (Eq 4) on a body, from the horizontal fluid velocity relative to it.

    ``v_rel = v_fluid - v_body`` in m/s, an array with a trailing axis of 2 (x, y). ``linear``
    (X_u, Y_v in N s/m) and ``quadratic`` (X_u|u|, Y_v|v| in N s^2/m^2) are magnitudes >= 0, one
    number for an isotropic body or a pair (x, y). Returns, in N, with the same shape::

        D(v_rel) = (X + X_q |v_rel|) v_rel,   |v_rel| = sqrt(v_x^2 + v_y^2)

    per axis ``D_i = (X_i + X_q,i |v_rel|) v_rel,i``: the quadratic damping grows with the speed of
    the relative flow, not with each component's own speed (a flow at 45 deg is damped as hard
    as the same speed along x). Isotropic, D points along the relative flow: against the motion
    in still water. :func:`damping_force` is this law on ``(v_rel, 0)``.
    """
    v = _horizontal("v_rel", v_rel)
    lin = _coefficients("linear", linear)
    quad = _coefficients("quadratic", quadratic)
    return _damping_xy(v, lin, quad)


def damping_force(v_rel: ArrayLike, linear: float, quadratic: float) -> FloatArray:
    """Hydrodynamic damping force (Eq 4) on a body, from the fluid velocity relative to it, along x.

    ``v_rel = v_fluid - v_body`` in m/s; ``linear`` (X_u, N s/m) and ``quadratic``
    (X_u|u|, N s^2/m^2) are magnitudes >= 0. Returns ``(X_u + X_u|u| |v_rel|) v_rel`` in N,
    which points along the relative flow: against the motion in still water. It is
    :func:`horizontal_damping_force` on the flow ``(v_rel, 0)``, its x component (unchecked, as
    the planar law always was: a NaN propagates).
    """
    return np.asarray(_damping_xy(_on_x(v_rel), linear, quadratic)[..., 0], dtype=float)


def heading_unit(heading_deg: ArrayLike) -> FloatArray:
    """The horizontal unit vector ``(cos h, sin h)`` of a heading in degrees (trailing axis (x, y)).

    Heading 0 deg points along +x (the walking direction), 90 deg along +y (to the left, z up).
    Multiples of 90 deg are exact (``(0, 1)`` at 90 deg, not ``(6e-17, 1)``).
    """
    h = np.asarray(heading_deg, dtype=float)
    if not np.all(np.isfinite(h)):
        raise ParameterError("heading_deg", heading_deg, "must be finite (degrees, 0 = +x, 90 = +y)")
    r = np.mod(h, 360.0)
    quarter = np.mod(r, 90.0) == 0.0
    k = np.where(quarter, np.floor_divide(r, 90.0), 0.0).astype(int) % 4
    c = np.where(quarter, np.array([1.0, 0.0, -1.0, 0.0])[k], np.cos(np.radians(r)))
    s = np.where(quarter, np.array([0.0, 1.0, 0.0, -1.0])[k], np.sin(np.radians(r)))
    return np.stack([c, s], axis=-1)


def current_velocity(speed: ArrayLike, heading_deg: ArrayLike) -> FloatArray:
    """The horizontal velocity (m/s, trailing axis (x, y)) of a current of ``speed`` >= 0 (m/s)
    flowing *toward* ``heading_deg``: 0 deg is a flow along +x, 90 deg along +y, 180 deg along
    -x (the planar ``v_fluid < 0``, a current against the walk)."""
    v = np.asarray(speed, dtype=float)
    if not np.all(np.isfinite(v) & (v >= 0.0)):
        raise ParameterError("speed", speed, "must be finite and >= 0 (m/s; the heading gives the direction)")
    return np.asarray(v[..., None] * heading_unit(heading_deg), dtype=float)


def _horizontal(name: str, value: ArrayLike) -> FloatArray:
    """``value`` as horizontal vectors (trailing axis of 2: x, y), checked finite."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "must be numbers with a trailing axis of 2 (x, y)") from None
    if a.ndim == 0 or a.shape[-1] != 2:
        raise ParameterError(name, value, f"must have a trailing axis of 2 (x, y), not shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(name, value, "must be finite")
    return a


def _coefficients(name: str, value: ArrayLike) -> FloatArray:
    """A damping magnitude, one number (isotropic) or a pair (x, y), checked finite and >= 0."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "must be a number or a pair (x, y), finite and >= 0") from None
    if a.shape not in ((), (2,)):
        raise ParameterError(name, value, f"must be a number or a pair (x, y), not shape {a.shape}")
    if not np.all(np.isfinite(a) & (a >= 0.0)):
        raise ParameterError(name, value, "must be finite and >= 0 (a magnitude)")
    return a


def _on_x(value: ArrayLike) -> FloatArray:
    """A planar quantity as the horizontal vector ``(value, 0)``."""
    a = np.asarray(value, dtype=float)
    out = np.zeros((*a.shape, 2))
    out[..., 0] = a
    return out


@jitable
def horizontal_damping(
    v_x: Any, v_y: Any, lin_x: float, lin_y: float, quad_x: float, quad_y: float
) -> tuple[Any, Any]:
    """Eq 4 on a horizontal relative flow ``(v_x, v_y)`` (m/s), unchecked: the one place the
    damping law is written. ``D_i = (X_i + X_q,i |v|) v_i`` (N) with the Euclidean ``|v|``
    (``hypot(u, 0) == |u|`` exactly: the planar law). Scalars in a compiled kernel, or arrays of
    one shape from Python."""
    speed = np.hypot(v_x, v_y)
    return (lin_x + quad_x * speed) * v_x, (lin_y + quad_y * speed) * v_y


def _damping_xy(v: FloatArray, linear: float | FloatArray, quadratic: float | FloatArray) -> FloatArray:
    """:func:`horizontal_damping` on horizontal vectors (trailing axis (x, y))."""
    lin = np.asarray(linear, dtype=float).reshape(-1)  # one number (isotropic) or a pair (x, y)
    quad = np.asarray(quadratic, dtype=float).reshape(-1)
    out = np.empty(np.shape(v), dtype=float)
    out[..., 0], out[..., 1] = horizontal_damping(v[..., 0], v[..., 1], lin[0], lin[-1], quad[0], quad[-1])
    return out


def _drag_root(quadratic: float, linear: float, force: float) -> float:
    """The speed ``v >= 0`` with ``linear v + quadratic v^2 = force`` (Eq 24's quadratic), m/s."""
    a, b = quadratic, linear
    if a > 0:
        return float((-b + math.sqrt(b * b + 4 * a * force)) / (2 * a))
    if b > 0:
        return float(force / b)
    return math.inf


@dataclasses.dataclass(frozen=True)
class LinearUzmp:
    """The linearized Uzmp of Eq 9: ``Uzmp = x + velocity_gain xdot + acceleration_gain xddot + offset``.

    ``offset`` is the affine term of the tangent linearization of ``|xdot| xdot`` about
    ``xdot_0 = direction * |xdot|_0``: ``|xdot| xdot ~ 2 |xdot|_0 xdot - direction |xdot|_0^2``.
    The paper's Eq 9 keeps the slope and drops this term; it is ``+direction z X_u|u| |xdot|_0^2 /
    (m g lambda)`` (1.37 mm with the defaults) and is returned so that a planner can subtract it
    from its reference.
    """

    velocity_gain_s: float
    acceleration_gain_s2: float
    offset_m: float

    @property
    def output_row(self) -> FloatArray:
        """The first row of the output matrix of Eq 12, ``[1, velocity_gain, acceleration_gain]``."""
        return np.array([1.0, self.velocity_gain_s, self.acceleration_gain_s2])


@dataclasses.dataclass(frozen=True)
class StateSpace:
    """A linear system ``s' = A s + B u``, ``y = C s + offset`` (continuous or discrete)."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    offset: FloatArray
    dt: float | None = None  # None: continuous time

    def __post_init__(self) -> None:
        for name in ("A", "B", "C", "offset"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)


def discretize_zoh(ss: StateSpace, dt: float) -> StateSpace:
    """Exact zero-order-hold discretization of the jerk model (Eq 10-11).

    For the triple integrator, ``exp(A dt) = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]]`` and
    ``int_0^dt exp(A s) B ds = [dt^3/6, dt^2/2, dt]``; the output equation is unchanged.
    Only the triple integrator of Eq 11 is accepted (the test suite checks this closed form
    against ``scipy.linalg.expm`` of the augmented matrix).
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError("dt", dt, "must be > 0")
    if ss.dt is not None:
        raise ValueError("the system is already discrete")
    triple = np.diag([1.0, 1.0], k=1)
    if ss.A.shape != (3, 3) or not np.array_equal(ss.A, triple) or not np.array_equal(ss.B, [0, 0, 1]):
        raise ValueError("discretize_zoh handles the jerk model of Eq 11 only")
    a = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt**3 / 6, dt**2 / 2, dt])
    return StateSpace(A=a, B=b, C=ss.C, offset=ss.offset, dt=dt)


@dataclasses.dataclass(frozen=True)
class UipTrajectory:
    """A forward simulation of the UIP: named arrays sampled at ``t``."""

    t: FloatArray
    x: FloatArray
    xd: FloatArray
    xdd: FloatArray
    uzmp: FloatArray
    zmp_input: FloatArray
    v_fluid: FloatArray

    def to_csv(self, path: str | Path) -> Path:
        cols = ("t", "x", "xd", "xdd", "uzmp", "zmp_input", "v_fluid")
        return write_columns_csv(path, cols, [getattr(self, c) for c in cols])


@dataclasses.dataclass(frozen=True)
class UnderwaterPendulum:
    """The trunk as an Underwater Inverted Pendulum (Eq 1-14, 24) with constant height.

    Attributes are SI: ``mass`` m (kg), ``added_mass`` m' (kg), ``com_height`` z (m),
    ``buoyancy_factor`` lambda, ``linear_damping`` X_u (N s/m), ``quadratic_damping``
    X_u|u| (N s^2/m^2), ``friction`` mu, ``gravity`` g (m/s^2); ``lateral_linear_damping``
    Y_v (N s/m) and ``lateral_quadratic_damping`` Y_v|v| (N s^2/m^2) are the damping magnitudes
    along y, ``None`` (the default): the same as along x, an isotropic body.

    The planar methods (:meth:`acceleration`, :meth:`uzmp`, :meth:`uzmp_aux`,
    :meth:`slip_velocity_limit`) work along x; each is its horizontal (``*_xy``, ``*_heading``)
    counterpart evaluated on ``(x, 0)`` vectors, the x-only special case. The added mass m' is
    taken the same along y (the paper gives it along x only).
    """

    mass: float
    added_mass: float
    com_height: float
    buoyancy_factor: float
    linear_damping: float
    quadratic_damping: float
    friction: float
    gravity: float
    lateral_linear_damping: float | None = None
    lateral_quadratic_damping: float | None = None
    lateral_added_mass: float | None = None

    def __post_init__(self) -> None:
        for name in ("lateral_linear_damping", "lateral_quadratic_damping", "lateral_added_mass"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "must be finite and >= 0 (N s/m, N s^2/m^2, kg), or None")

    @classmethod
    def from_params(cls, params: Params | None = None) -> Self:
        p = params if params is not None else Params()
        return cls.from_sections(p.body, p.fluid)

    @classmethod
    def from_sections(cls, body: BodyParams, fluid: FluidParams) -> Self:
        return cls(
            mass=body.mass,
            added_mass=body.added_mass,
            com_height=body.com_height,
            buoyancy_factor=body.buoyancy_factor,
            linear_damping=body.linear_damping,
            quadratic_damping=body.quadratic_damping,
            friction=body.friction,
            gravity=fluid.gravity,
        )

    def terrestrial(self) -> Self:
        """The same pendulum in air: lambda 1, no added mass, no damping (Kajita's model)."""
        return dataclasses.replace(
            self,
            added_mass=0.0,
            buoyancy_factor=1.0,
            linear_damping=0.0,
            quadratic_damping=0.0,
            lateral_linear_damping=None,
            lateral_quadratic_damping=None,
            lateral_added_mass=None,
        )

    def damping_only(self) -> Self:
        """Kojio et al.'s model: terrestrial ZMP plus quadratic damping only (no m', no buoyancy)."""
        return dataclasses.replace(
            self,
            added_mass=0.0,
            buoyancy_factor=1.0,
            linear_damping=0.0,
            lateral_linear_damping=None,
            lateral_added_mass=None,
        )

    # -- Eq 1-4 ------------------------------------------------------------------------------
    @property
    def net_weight_n(self) -> float:
        """Weight less buoyancy, ``w_u = m g lambda`` (Eq 1-3), in N."""
        return self.mass * self.gravity * self.buoyancy_factor

    @property
    def apparent_mass_kg(self) -> float:
        """``m + m'``, the inertia the pendulum shows along x, in kg."""
        return self.mass + self.added_mass

    @property
    def apparent_mass_xy(self) -> FloatArray:
        """``(m + m'_x, m + m'_y)``, kg: ``m'_y`` is ``lateral_added_mass`` (None: ``m'``)."""
        y = self.lateral_added_mass
        return np.array([self.apparent_mass_kg, self.mass + (self.added_mass if y is None else y)])

    def along_y(self) -> Self:
        """The pendulum seen along y: y's added mass and damping as its x ones (and x's as its
        lateral ones), so that the planar methods (and a planner built on them) act along y."""
        y_lin, y_quad = self.linear_damping_xy[1], self.quadratic_damping_xy[1]
        y_add = self.apparent_mass_xy[1] - self.mass
        return dataclasses.replace(
            self,
            added_mass=float(y_add),
            linear_damping=float(y_lin),
            quadratic_damping=float(y_quad),
            lateral_added_mass=self.added_mass,
            lateral_linear_damping=self.linear_damping,
            lateral_quadratic_damping=self.quadratic_damping,
        )

    @property
    def linear_damping_xy(self) -> FloatArray:
        """``(X_u, Y_v)``, the linear damping magnitudes along x and y, N s/m."""
        y = self.lateral_linear_damping
        return np.array([self.linear_damping, self.linear_damping if y is None else y])

    @property
    def quadratic_damping_xy(self) -> FloatArray:
        """``(X_u|u|, Y_v|v|)``, the quadratic damping magnitudes along x and y, N s^2/m^2."""
        y = self.lateral_quadratic_damping
        return np.array([self.quadratic_damping, self.quadratic_damping if y is None else y])

    def damping(self, v_rel: ArrayLike) -> FloatArray:
        """Damping force (Eq 4) for the fluid velocity relative to the trunk along x, in N:
        the x component of :meth:`damping_xy` on ``(v_rel, 0)``."""
        return np.asarray(self._damping_xy(_on_x(v_rel))[..., 0], dtype=float)

    def damping_xy(self, v_rel: ArrayLike) -> FloatArray:
        """Damping force (Eq 4, N, trailing axis (x, y)) for the horizontal fluid velocity relative
        to the trunk (m/s, trailing axis (x, y)): ``D_i = (X_i + X_q,i |v_rel|) v_rel,i`` with the
        Euclidean ``|v_rel|`` (:func:`horizontal_damping_force`)."""
        return self._damping_xy(_horizontal("v_rel", v_rel))

    def _damping_xy(self, v: FloatArray) -> FloatArray:
        return _damping_xy(v, self.linear_damping_xy, self.quadratic_damping_xy)

    # -- Eq 5-6 ------------------------------------------------------------------------------
    def acceleration(
        self, x: ArrayLike, xd: ArrayLike, zmp: ArrayLike, v_fluid: ArrayLike = 0.0
    ) -> FloatArray:
        """UIP dynamics (Eq 5-6, physical sign): ``xddot`` in m/s^2 for the ground point ``zmp``.

        ``xddot = [m g lambda (x - zmp) + z D(v_fluid - xd)] / (z (m + m'))``: the x component of
        :meth:`acceleration_xy` with every vector ``(value, 0)``.
        """
        x_, xd_, p_, vf_ = (_on_x(a) for a in (x, xd, zmp, v_fluid))
        return np.asarray(self._acceleration_xy(x_, xd_, p_, vf_)[..., 0], dtype=float)

    def acceleration_xy(
        self, com: ArrayLike, com_vel: ArrayLike, zmp: ArrayLike, v_fluid: ArrayLike = (0.0, 0.0)
    ) -> FloatArray:
        """The UIP's horizontal dynamics (Eq 5-6 per axis, physical sign), m/s^2, trailing axis (x, y).

        ``com`` (m), ``com_vel`` (m/s), the ground point ``zmp`` (m) and the current ``v_fluid``
        (m/s) are horizontal vectors (trailing axis of 2, broadcast together). Per axis i::

            c''_i = [m g lambda (c_i - p_i) + z D_i(v_fluid - c')] / (z (m + m'))

        with the vector damping of Eq 4: the two axes couple only through ``|v_fluid - c'|``.
        """
        c, cd, p_, vf = (
            _horizontal(n, a)
            for n, a in (("com", com), ("com_vel", com_vel), ("zmp", zmp), ("v_fluid", v_fluid))
        )
        return self._acceleration_xy(c, cd, p_, vf)

    def _acceleration_xy(self, c: FloatArray, cd: FloatArray, p: FloatArray, vf: FloatArray) -> FloatArray:
        z = self.com_height
        return np.asarray(
            (self.net_weight_n * (c - p) + z * self._damping_xy(vf - cd)) / (z * self.apparent_mass_xy),
            dtype=float,
        )

    def simulate(
        self,
        t: ArrayLike,
        x0: float,
        xd0: float,
        zmp: Callable[[float], float],
        v_fluid: Callable[[float], float] | None = None,
    ) -> UipTrajectory:
        """Integrate the UIP (Eq 6) from ``(x0, xd0)`` for a ground-point input ``zmp(t)``.

        ``t`` are the output times (s, increasing); ``v_fluid(t)`` the current along x (m/s).
        Uses an adaptive Runge-Kutta method (scipy's ``DOP853``) with tight tolerances.
        """
        ts = np.asarray(t, dtype=float)
        if ts.ndim != 1 or ts.size < 2 or not np.all(np.diff(ts) > 0):
            raise ParameterError("t", f"array of {ts.size} samples", "must be increasing, at least 2 samples")
        vf = v_fluid if v_fluid is not None else (lambda _t: 0.0)

        def rhs(tt: float, s: FloatArray) -> list[float]:
            return [s[1], float(self.acceleration(s[0], s[1], zmp(tt), vf(tt)))]

        from scipy.integrate import solve_ivp  # (here: the controller's imports do without it)

        sol = solve_ivp(rhs, (ts[0], ts[-1]), [x0, xd0], t_eval=ts, method="DOP853", rtol=1e-10, atol=1e-12)
        if not sol.success:
            raise SolverError(f"UIP integration failed: {sol.message}", {"t_end": float(sol.t[-1])})
        x, xd = sol.y
        p = np.array([zmp(tt) for tt in ts])
        v = np.array([vf(tt) for tt in ts])
        xdd = self.acceleration(x, xd, p, v)
        return UipTrajectory(t=ts, x=x, xd=xd, xdd=xdd, uzmp=self.uzmp(x, xd, xdd, v), zmp_input=p, v_fluid=v)

    # -- Eq 8 --------------------------------------------------------------------------------
    def uzmp(self, x: ArrayLike, xd: ArrayLike, xdd: ArrayLike, v_fluid: ArrayLike = 0.0) -> FloatArray:
        """Underwater zero moment point (Eq 8, physical sign), in m.

        ``Uzmp = x - z (m + m') xdd / (m g lambda) + z D(v_fluid - xd) / (m g lambda)``: the x
        component of :meth:`uzmp_xy` with every vector ``(value, 0)``.
        """
        x_, xd_, xdd_, vf_ = (_on_x(a) for a in (x, xd, xdd, v_fluid))
        return np.asarray(self._uzmp_xy(x_, xd_, xdd_, vf_)[..., 0], dtype=float)

    def uzmp_xy(
        self, com: ArrayLike, com_vel: ArrayLike, com_acc: ArrayLike, v_fluid: ArrayLike = (0.0, 0.0)
    ) -> FloatArray:
        """Underwater zero moment point on the floor (Eq 8 per axis, physical sign), m, trailing axis (x, y).

        ``com`` (m), ``com_vel`` (m/s), ``com_acc`` (m/s^2) and the current ``v_fluid`` (m/s) are
        horizontal vectors (trailing axis of 2, broadcast together). Per axis i::

            Uzmp_i = c_i - z (m + m') c''_i / (m g lambda) + z D_i(v_fluid - c') / (m g lambda)

        with the vector damping of Eq 4 (:meth:`damping_xy`). With lambda = 1, m' = 0 and no
        damping it is Kajita's ``p = c - (z / g) c''`` in both axes.
        """
        names = (("com", com), ("com_vel", com_vel), ("com_acc", com_acc), ("v_fluid", v_fluid))
        c, cd, cdd, vf = (_horizontal(n, a) for n, a in names)
        return self._uzmp_xy(c, cd, cdd, vf)

    def _uzmp_xy(self, c: FloatArray, cd: FloatArray, cdd: FloatArray, vf: FloatArray) -> FloatArray:
        z, w = self.com_height, self.net_weight_n
        return np.asarray(
            c - z * self.apparent_mass_xy * cdd / w + z * self._damping_xy(vf - cd) / w, dtype=float
        )

    # -- Eq 9-12 -----------------------------------------------------------------------------
    def linearize(self, speed: float, direction: float = 1.0) -> LinearUzmp:
        """Linearized Uzmp (Eq 9) about ``|xdot|_0 = speed`` (m/s), walking in ``direction`` (+1 or -1).

        Velocity gain ``-z (X_u + 2 X_u|u| |xdot|_0) / (m g lambda)`` (s), acceleration gain
        ``-z (m + m') / (m g lambda)`` (s^2); see :class:`LinearUzmp` for the offset.
        """
        if not (math.isfinite(speed) and speed >= 0):
            raise ParameterError("mpc.linearization_speed", speed, "must be >= 0")
        if direction not in (1.0, -1.0):
            raise ParameterError("direction", direction, "must be +1 or -1")
        z, w = self.com_height, self.net_weight_n
        return LinearUzmp(
            velocity_gain_s=-z * (self.linear_damping + 2.0 * self.quadratic_damping * speed) / w,
            acceleration_gain_s2=-z * self.apparent_mass_kg / w,
            offset_m=direction * z * self.quadratic_damping * speed * speed / w,
        )

    def state_space(self, speed: float, direction: float = 1.0) -> StateSpace:
        """Continuous jerk model (Eq 10-11) with the output ``[Uzmp, x, xdot]`` of Eq 12."""
        lin = self.linearize(speed, direction)
        a = np.diag([1.0, 1.0], k=1)
        b = np.array([0.0, 0.0, 1.0])
        c = np.array([lin.output_row, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        return StateSpace(A=a, B=b, C=c, offset=np.array([lin.offset_m, 0.0, 0.0]))

    def discrete_state_space(self, speed: float, dt: float, direction: float = 1.0) -> StateSpace:
        """Exact zero-order-hold discretization of :meth:`state_space` with sample time ``dt`` (s)."""
        return discretize_zoh(self.state_space(speed, direction), dt)

    # -- Eq 13-14 ----------------------------------------------------------------------------
    def uzmp_aux(self, v_fluid: ArrayLike) -> FloatArray:
        """Auxiliary Uzmp (Eq 14) for a fluid velocity ``v`` (m/s) at the trunk, in m.

        ``Uzmp_aux = z (X_u|u| |v| + X_u) v / (m g lambda)``: the shift of the Uzmp that balances
        the push of the current on a robot at rest; the x component of :meth:`uzmp_aux_xy` on
        ``(v, 0)``.
        """
        return np.asarray(self._uzmp_aux_xy(_on_x(v_fluid))[..., 0], dtype=float)

    def uzmp_aux_xy(self, v_fluid: ArrayLike) -> FloatArray:
        """Auxiliary Uzmp (Eq 14 per axis) for a horizontal current ``v_fluid`` (m/s, trailing axis
        (x, y)) on a robot at rest, m: ``z D(v_fluid) / (m g lambda)``, the vector damping of Eq 4."""
        return self._uzmp_aux_xy(_horizontal("v_fluid", v_fluid))

    def uzmp_aux_heading(self, speed: ArrayLike, heading_deg: ArrayLike) -> FloatArray:
        """Auxiliary Uzmp (Eq 14, m, trailing axis (x, y)) for a current of ``speed`` >= 0 (m/s)
        flowing toward ``heading_deg`` (0 deg: along +x, 90 deg: along +y, 180 deg: the planar
        ``v < 0``). Isotropic, it has the planar magnitude ``z (X_u + X_u|u| |v|) |v| / (m g lambda)``
        at every heading and points along the flow."""
        return self._uzmp_aux_xy(current_velocity(speed, heading_deg))

    def _uzmp_aux_xy(self, v: FloatArray) -> FloatArray:
        return np.asarray(self.com_height * self._damping_xy(v) / self.net_weight_n, dtype=float)

    # -- Eq 24 and the walking-speed limits ----------------------------------------------------
    def slip_velocity_limit(self) -> float:
        """Largest ``xdot >= 0`` with ``X_u xdot + X_u|u| xdot^2 <= mu m g lambda`` (Eq 24), m/s.

        Infinite when there is no damping at all. :meth:`slip_velocity_limit_heading` at 0 deg.
        """
        return self.speed_for_drag(self.friction * self.net_weight_n)

    def speed_for_drag(self, force: float) -> float:
        """The speed ``v >= 0`` (m/s) at which the still-water drag ``X_u v + X_u|u| v^2`` equals
        ``force >= 0`` (N): the root of Eq 24's quadratic (infinite with no damping at all);
        :meth:`speed_for_drag_heading` at 0 deg."""
        return self._speed_for_drag_along(force, 1.0, 0.0)

    def slip_velocity_limit_heading(self, heading_deg: float) -> float:
        """The slip limit (Eq 24) along a heading: the speed (m/s) of a current toward ``heading_deg``
        (0 deg: +x, 90 deg: +y), or of the body through still water along it, at which the drag's
        magnitude ``|D|`` (Eq 4, vector) reaches the friction ``mu m g lambda``.

        Isotropic, it is the planar :meth:`slip_velocity_limit` at every heading; with lateral
        coefficients of their own it depends on the heading. Infinite with no damping along it.
        """
        return self.speed_for_drag_heading(self.friction * self.net_weight_n, heading_deg)

    def speed_for_drag_heading(self, force: float, heading_deg: float) -> float:
        """The speed ``s >= 0`` (m/s) at which a flow of ``s`` toward ``heading_deg`` (0 deg: +x,
        90 deg: +y) makes a drag of magnitude ``|D(s u)| = force >= 0`` (N)."""
        if not (math.isfinite(force) and force >= 0.0):
            raise ParameterError("force", force, "must be finite and >= 0 (N)")
        if not math.isfinite(heading_deg):
            raise ParameterError("heading_deg", heading_deg, "must be finite (degrees, 0 = +x, 90 = +y)")
        ux, uy = (float(c) for c in heading_unit(heading_deg))
        return self._speed_for_drag_along(force, ux, uy)

    def _speed_for_drag_along(self, force: float, ux: float, uy: float) -> float:
        """``|D(s u)| = s |L u + s Q u|`` (``L``, ``Q`` the per-axis magnitudes, ``u = (ux, uy)``).

        When ``L u`` and ``Q u`` are parallel (an isotropic body, or a flow along an axis) this is
        ``s (|L u| + s |Q u|)``, Eq 24's quadratic with the magnitudes along u. Otherwise that
        quadratic's root is a lower bound (the triangle inequality) and its root for ``2 force`` an
        upper one (both terms have the signs of u), and the root is found between them.
        """
        (lx, ly), (qx, qy) = self.linear_damping_xy, self.quadratic_damping_xy
        lu, qu = (lx * ux, ly * uy), (qx * ux, qy * uy)
        a, b = math.hypot(*qu), math.hypot(*lu)
        low = _drag_root(a, b, force)
        if ux * uy * (lx * qy - ly * qx) == 0.0 or math.isinf(low) or force == 0.0:
            return low

        def excess(s: float) -> float:
            return s * math.hypot(lu[0] + s * qu[0], lu[1] + s * qu[1]) - force

        if excess(low) >= 0.0:  # L u and Q u parallel to rounding (L = c Q): the quadratic's root
            return low

        from scipy.optimize import brentq  # (here: the controller's imports do without it)

        return float(brentq(excess, low, _drag_root(a, b, 2.0 * force), xtol=1e-15, rtol=1e-14))

    @property
    def effective_gravity_mps2(self) -> float:
        """``g lambda m / (m + m')``: the gravity the pendulum feels along x, m/s^2."""
        return self.net_weight_n / self.apparent_mass_kg

    @property
    def pendulum_rate_per_s(self) -> float:
        """``omega = sqrt(g_eff / z)``, the divergence rate of the undamped UIP, 1/s."""
        return math.sqrt(self.effective_gravity_mps2 / self.com_height)

    def froude_number(self, speed: ArrayLike) -> FloatArray:
        """Underwater Froude number ``Fr = v^2 / (g_eff z)`` with the effective gravity above."""
        v = np.asarray(speed, dtype=float)
        return np.asarray(v * v / (self.effective_gravity_mps2 * self.com_height), dtype=float)

    def froude_walk_limit(self, froude: float = FROUDE_WALK_LIMIT) -> float:
        """Speed at which the underwater Froude number reaches ``froude`` (0.5: walk-to-run), m/s."""
        return math.sqrt(froude * self.effective_gravity_mps2 * self.com_height)

    def uzmp_zeros(self, speed: float) -> FloatArray:
        """Zeros (1/s) of the transfer function from x to the linearized Uzmp (Eq 9).

        ``1 + velocity_gain s + acceleration_gain s^2 = 0``; the positive one is the
        non-minimum-phase zero that limits a finite-horizon MPC (see the planner). Both are real:
        ``acceleration_gain = -z (m + m') / (m g lambda) < 0``, so the discriminant
        ``velocity_gain^2 - 4 acceleration_gain`` is positive.
        """
        lin = self.linearize(speed)
        return np.sort(np.roots([lin.acceleration_gain_s2, lin.velocity_gain_s, 1.0]).real)
