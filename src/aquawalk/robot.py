"""Geometry and derived constants of the planar biped, shared by the simulator and the controller.

Frames and signs (world frame, the same in the MuJoCo model):

- x forward (walking direction), y to the robot's left, z up; the trunk translates only (slide
  joints ``x`` and ``z``, no pitch); ``z`` is the trunk's centre-of-mass height above the floor.
- Leg ``i`` in {1, 2} hangs from its hip at ``(x, +-hip_spacing/2, z + hip_offset_z)``; leg 1 is
  at ``+y`` (left), leg 2 at ``-y`` (right).
- ``Q_i`` (rad) is the leg angle from the downward vertical; ``Q > 0`` swings the foot forward
  (+x). ``L_i`` (m) is the hip-to-sole distance along the leg. The sole (ankle point) is at
  ``hip + L (sin Q, -cos Q)`` in (x, z).
- The foot is rigid with the leg: its heel and toe contact points are ``heel`` behind and
  ``toe`` ahead of the ankle along the foot, which tilts with Q (a positive Q lifts the toe).

Pure functions of numbers: no MuJoCo here, so that a controller can use them on its own.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from .errors import ParameterError

# the actuator and joint order (valve commands, encoders, logs) is defined with the seam
from .interface.command import ACTUATOR_NAMES as ACTUATOR_NAMES
from .params import Params, changed_fields
from .params.control import PHYSICS_STEP_S

FloatArray = NDArray[np.float64]


def foot_position(angle_rad: float, length_m: float) -> tuple[float, float]:
    """Sole (ankle point) relative to the hip, ``(dx, dz)`` in m: ``L (sin Q, -cos Q)``."""
    return length_m * math.sin(angle_rad), -length_m * math.cos(angle_rad)


def standing_leg_length(params: Params) -> float:
    """Leg length with the trunk at ``body.com_height`` and the foot flat under the hip, m."""
    return params.body.com_height + params.robot.hip_offset_z


@dataclasses.dataclass(frozen=True)
class ActuatorConstants:
    """Derived constants of one hydraulic cylinder (linearized servo-valve, see params.robot).

    ``F = max_force (u_spool - v / max_speed)`` clamped to ``+-max_force``, with ``u_spool`` the
    first-order-filtered valve command. ``v`` is the rod speed (the hip: ``r cos(Q) Qdot``).
    """

    piston_area_m2: float
    max_force_n: float  # P_s A
    max_speed_mps: float  # K_q / A
    flow_gain_m3ps: float  # K_q
    flow_pressure_coefficient_m3ps_pa: float  # K_c = K_q / P_s
    damping_nspm: float  # A^2 / K_c = P_s A / v_max
    time_constant_s: float


def actuator_constants(params: Params) -> dict[str, ActuatorConstants]:
    """The four cylinders by name (``Q1, Q2, L1, L2``)."""
    a = params.robot.actuator

    def one(area: float, speed: float) -> ActuatorConstants:
        kq = area * speed
        kc = kq / a.supply_pressure
        return ActuatorConstants(
            piston_area_m2=area,
            max_force_n=a.supply_pressure * area,
            max_speed_mps=speed,
            flow_gain_m3ps=kq,
            flow_pressure_coefficient_m3ps_pa=kc,
            damping_nspm=area * area / kc,
            time_constant_s=a.valve_time_constant,
        )

    hip = one(a.hip_piston_area, a.hip_max_speed)
    leg = one(a.leg_piston_area, a.leg_max_speed)
    return {"Q1": hip, "Q2": hip, "L1": leg, "L2": leg}


@dataclasses.dataclass(frozen=True)
class MassProperties:
    """Masses (kg) and buoyancy of the model's parts, as the MuJoCo model is built."""

    trunk_mass_kg: float
    trunk_added_mass_x_kg: float
    trunk_added_mass_z_kg: float
    boom_mass_kg: float
    boom_added_mass_kg: float
    upper_leg_mass_kg: float  # dry mass of one barrel
    upper_leg_added_mass_kg: float
    lower_leg_mass_kg: float  # dry mass of one rod + foot
    lower_leg_added_mass_kg: float

    @property
    def apparent_mass_x_kg(self) -> float:
        """Total mass + added mass moving with the trunk along x (Table 1's sum)."""
        legs = 2.0 * (
            self.upper_leg_mass_kg
            + self.upper_leg_added_mass_kg
            + self.lower_leg_mass_kg
            + self.lower_leg_added_mass_kg
        )
        return (
            self.trunk_mass_kg
            + self.trunk_added_mass_x_kg
            + self.boom_mass_kg
            + self.boom_added_mass_kg
            + legs
        )


def mass_properties(params: Params) -> MassProperties:
    r, b, leg = params.robot, params.body, params.robot.leg
    f = leg.upper_mass_fraction
    return MassProperties(
        trunk_mass_kg=b.mass,
        trunk_added_mass_x_kg=b.added_mass,
        trunk_added_mass_z_kg=b.added_mass * r.trunk_added_mass_z_ratio,
        boom_mass_kg=r.boom.mass,
        boom_added_mass_kg=r.boom.added_mass,
        upper_leg_mass_kg=f * leg.mass,
        upper_leg_added_mass_kg=f * leg.added_mass,
        lower_leg_mass_kg=(1.0 - f) * leg.mass,
        lower_leg_added_mass_kg=(1.0 - f) * leg.added_mass,
    )


@dataclasses.dataclass(frozen=True)
class PitchHydrodynamics:
    """The trunk's hydrodynamics in pitch on the free mount (strip theory on its box), SI units.

    The trunk is a box of length ``l`` (x) and height ``h`` (z). Rotating at ``w`` about its
    centre, a horizontal slice at height ``z`` moves along x at ``w z`` and a vertical slice at ``x``
    along z at ``w x``. Spreading the trunk's translational constants uniformly over its height
    (x motion) and its length (z motion) and integrating the slices' moments:

    - added inertia ``J' = (m'_x h^2 + m'_z l^2) / 12``;
    - linear damping ``c_1 = (X_u h^2 + X_u,z l^2) / 12`` (N m s/rad);
    - quadratic damping ``c_2 = (X_u|u| h^3 + X_u|u|,z l^3) / 32`` (N m s^2/rad^2),

    each times ``robot.trunk_pitch_added_inertia_ratio`` or ``robot.trunk_pitch_damping_ratio``.
    The damping acts on the angular velocity relative to the water, which a uniform current does
    not rotate: ``tau = -(c_1 + c_2 |w|) w``.
    """

    added_inertia_kgm2: float
    linear_nms: float
    quadratic_nms2: float


def trunk_box_height(params: Params) -> float:
    """Height of the trunk's box, m: it reaches ``robot.height`` and is centred on the CoM."""
    return 2.0 * (params.robot.height - params.body.com_height)


def trunk_pitch_hydrodynamics(params: Params) -> PitchHydrodynamics:
    """See :class:`PitchHydrodynamics`."""
    r, b = params.robot, params.body
    mp = mass_properties(params)
    h, length = trunk_box_height(params), r.trunk_length
    zr = r.trunk_damping_z_ratio
    added = (mp.trunk_added_mass_x_kg * h * h + mp.trunk_added_mass_z_kg * length * length) / 12.0
    lin = b.linear_damping * (h * h + zr * length * length) / 12.0
    quad = b.quadratic_damping * (h**3 + zr * length**3) / 32.0
    return PitchHydrodynamics(
        added_inertia_kgm2=r.trunk_pitch_added_inertia_ratio * added,
        linear_nms=r.trunk_pitch_damping_ratio * lin,
        quadratic_nms2=r.trunk_pitch_damping_ratio * quad,
    )


def net_weight_n(params: Params) -> float:
    """``g sum m_i lambda_i`` over trunk, boom and both legs (Eq 3 per body), N."""
    g = params.fluid.gravity
    r = params.robot
    return g * (
        params.body.mass * params.body.buoyancy_factor
        + r.boom.mass * r.boom.buoyancy_factor
        + 2.0 * r.leg.mass * r.leg.buoyancy_factor
    )


def check_robot(params: Params) -> None:
    """Checks across ``[body]`` and ``[robot]``; raise :class:`ParameterError` naming the field."""
    r, leg = params.robot, params.robot.leg
    if r.model != "biped":
        raise ParameterError(
            "robot.model",
            r.model,
            "must be 'biped' here: the quadruped walks with aquawalk walk --robot quadruped "
            "(docs/quadruped.md); this command is the biped's",
        )
    stand = standing_leg_length(params)
    if not leg.min_length <= stand <= leg.max_length:
        raise ParameterError(
            "body.com_height",
            params.body.com_height,
            f"standing leg length body.com_height + robot.hip_offset_z = {stand:g} m must be within "
            f"[robot.leg.min_length, robot.leg.max_length] = [{leg.min_length:g}, {leg.max_length:g}]",
        )
    if r.height <= params.body.com_height:
        raise ParameterError(
            "robot.height", r.height, f"must be > body.com_height ({params.body.com_height:g})"
        )
    if r.hip_spacing <= leg.diameter:
        raise ParameterError(
            "robot.hip_spacing", r.hip_spacing, f"must be > robot.leg.diameter ({leg.diameter:g})"
        )
    if leg.heel + leg.toe <= 0.0:
        raise ParameterError("robot.leg.toe", leg.toe, "robot.leg.heel + robot.leg.toe must be > 0")
    check_fluid_sensor(params, PHYSICS_STEP_S)


def check_walking(params: Params) -> None:
    """What a walk needs beyond :func:`check_robot`: a foot carrying half the robot's net weight
    closes its contact switch (the runner's stance detection, slip and outcome checks use it)."""
    half_weight = 0.5 * net_weight_n(params)
    threshold = params.robot.sensor.contact_threshold
    if threshold >= half_weight:
        raise ParameterError(
            "robot.sensor.contact_threshold",
            threshold,
            f"must be < {half_weight:.4g} N, half the robot's net weight: a foot carrying half of it "
            "must close its contact switch",
        )


#: Flow relative to the fluid-velocity sensor's sphere beyond the given current, m/s (the robot's
#: own motion and the sphere's swing), for the sensor's stability check.
SENSOR_SPEED_MARGIN_MPS = 1.0


def check_fluid_sensor(params: Params, dt: float) -> None:
    """The fluid-velocity sensor's sphere must integrate stably at the simulator's step ``dt`` (s).

    Semi-implicit Euler on ``M s'' = -k s - c_eff s'`` is stable for ``a = c_eff dt / M < 2`` and
    ``k dt^2 / M + 2 a < 4`` (``c_eff``: the spring damping plus the drag's linearization
    ``rho C_d A |w|`` at the largest flow); the Morison observer's explicit step needs
    ``dt (rho C_d A |w| / M + 1 / morison_blend_time) < 2``. Half of each limit is required.
    """
    s, cur = params.robot.sensor, params.current
    rho = params.fluid.density
    r = 0.5 * s.sphere_diameter
    mass = rho * 4.0 / 3.0 * math.pi * r**3 * (1.0 + s.sphere_added_mass_coefficient)
    peaks = [
        math.hypot(x, y, z)
        for x, y, z in zip(cur.pulse_peak_x, cur.pulse_peak_y, cur.pulse_peak_z, strict=True)
    ]
    speed = math.hypot(*cur.velocity) + max(peaks, default=0.0) + SENSOR_SPEED_MARGIN_MPS
    drag = rho * s.sphere_drag_coefficient * math.pi * r * r * speed  # d(1/2 rho C_d A |w| w)/dw
    a = (s.spring_damping + drag) * dt / mass
    b = s.spring_stiffness * dt * dt / mass
    observer = dt * (drag / mass + (1.0 / s.morison_blend_time if s.morison_blend_time > 0 else 0.0))
    if a < 1.0 and b + 2.0 * a < 2.0 and observer < 1.0:
        return
    names = (
        "robot.sensor.sphere_diameter",
        "robot.sensor.spring_damping",
        "robot.sensor.spring_stiffness",
        "robot.sensor.sphere_added_mass_coefficient",
        "robot.sensor.sphere_drag_coefficient",
        "robot.sensor.morison_blend_time",
        "fluid.density",
        "current.velocity",
    )
    name = (changed_fields(params, names) or [names[0]])[0]
    raise ParameterError(
        name,
        params.value(name),
        f"the fluid-velocity sensor (sphere of {mass:.3g} kg with its added mass, on "
        f"robot.sensor.spring_stiffness and spring_damping) is unstable at the {dt:g} s physics step "
        f"(damping x step / mass = {a:.3g}, must be < 1; stiffness x step^2 / mass = {b:.3g}; "
        f"observer rate x step = {observer:.3g}, must be < 1): a larger or denser sphere, or a "
        "softer, less damped spring",
    )
