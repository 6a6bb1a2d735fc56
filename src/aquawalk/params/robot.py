"""The planar biped of the paper's Section 2.5 as the MuJoCo twin sees it (Figs 8-11, Table 1).

One source of truth: the trunk's mass, added mass, buoyancy factor, damping, centre-of-mass height
and the ground friction live in ``[body]`` (they are what the Uzmp model uses); everything else
about the robot lives here, in ``[robot]`` and its nested tables:

- ``[robot]``: trunk geometry and the trunk's vertical (z) hydrodynamics;
- ``[robot.boom]``: the axis (boom) that holds the robot on its universal joint (Table 1 "axes");
- ``[robot.leg]``: each of the two identical legs (Table 1 "Leg1", "Leg2");
- ``[robot.actuator]``: the four hydraulic cylinders at the paper's 20 bar (Fig 9-10);
- ``[robot.sensor]``: noise levels and the fluid-velocity sensor of Fig 11.

Cross-section checks (the standing leg length ``body.com_height - robot.hip_offset_z`` within
the leg's stroke, for instance) need ``[body]`` too and live in :func:`aquawalk.robot.check_robot`.
The derivation of every default is in ``docs/simulation.md``.
"""

from __future__ import annotations

from ..errors import ParameterError
from .base import Section, section, spec
from .thrust import ThrustersParams


@section
class BoomParams(Section):
    """The axis holding the robot (Table 1 "axes": 0.5 kg + 0.079 kg).

    The boom is lumped with the trunk: it translates with it in x and z (its far end on the
    universal joint is not modelled), its added mass joins the trunk's on both slide joints and
    its net weight ``m g lambda`` is carried by the legs. That makes the apparent mass of the
    whole robot Table 1's sum, 10.551 kg. Its damping comes from its geometry (a cylinder in
    cross-flow, ``1/2 rho C_d d l``); ``diameter`` and ``wetted_length`` default to a 20 mm rod
    whose C_m = 1 added mass ``rho pi d^2/4 l`` is Table 1's 0.079 kg.
    """

    SECTION = "robot.boom"

    mass: float = spec(0.5, unit="kg", doc="boom mass (Table 1)", low=0.0, high=1000.0)
    added_mass: float = spec(
        0.079, unit="kg", doc="boom added mass (Table 1, C_m = 1 cylinder)", low=0.0, high=1000.0
    )
    buoyancy_factor: float = spec(0.7, doc="lambda of the boom", low=1e-6, high=1.0)
    diameter: float = spec(0.02, unit="m", doc="boom diameter (drag)", low=0.0, high=1.0)
    wetted_length: float = spec(0.2515, unit="m", doc="boom length in the water (drag)", low=0.0, high=20.0)
    drag_coefficient: float = spec(1.2, doc="cross-flow drag coefficient of the boom", low=0.0, high=10.0)


@section
class LegParams(Section):
    """One leg: a cylinder barrel hinged at the hip (angle Q) and a rod + foot sliding in it (L).

    ``L`` is the hip-to-sole distance. The leg's mass and added mass are split between the
    barrel (``upper_mass_fraction``) and the rod + foot. ``diameter`` defaults to the 18.4 mm
    whose C_m = 1 added mass over 0.7 m is Table 1's 0.186 kg; damping is cross-flow drag
    ``1/2 rho C_d d l`` on each part (see docs/simulation.md).
    """

    SECTION = "robot.leg"

    mass: float = spec(0.7, unit="kg", doc="mass of one leg (Table 1)", low=0.01, high=1000.0)
    added_mass: float = spec(0.186, unit="kg", doc="added mass of one leg (Table 1)", low=0.0, high=1000.0)
    buoyancy_factor: float = spec(0.7, doc="lambda of a leg", low=1e-6, high=1.0)
    upper_mass_fraction: float = spec(
        0.5, doc="share of mass and added mass in the barrel (rotates with Q only)", low=0.0, high=1.0
    )
    upper_length: float = spec(
        0.35, unit="m", doc="barrel length, from the hip axis down", low=0.01, high=10.0
    )
    lower_length: float = spec(
        0.55, unit="m", doc="rod length, from the sole up (rod + foot body)", low=0.01, high=10.0
    )
    diameter: float = spec(0.0184, unit="m", doc="leg diameter (drag)", low=0.0, high=1.0)
    drag_coefficient: float = spec(1.2, doc="cross-flow drag coefficient of a leg", low=0.0, high=10.0)
    min_length: float = spec(0.55, unit="m", doc="shortest hip-to-sole distance L", low=0.01, high=10.0)
    max_length: float = spec(0.85, unit="m", doc="longest hip-to-sole distance L", low=0.01, high=10.0)
    max_angle: float = spec(
        0.7, unit="rad", doc="hip angle range is [-max_angle, max_angle]", low=0.05, high=1.5
    )
    heel: float = spec(
        0.03, unit="m", doc="heel contact behind the ankle (along -x at Q = 0)", low=0.0, high=1.0
    )
    toe: float = spec(
        0.07, unit="m", doc="toe contact ahead of the ankle (along +x at Q = 0)", low=0.0, high=1.0
    )
    contact_radius: float = spec(
        0.01, unit="m", doc="radius of the heel and toe contact spheres", low=0.001, high=0.1
    )
    foot_mass: float = spec(
        0.05,
        unit="kg",
        doc="free mount: mass of the sole plate below the ankle (taken out of the rod + foot's share)",
        low=0.0,
        high=0.5,
        low_open=True,
    )

    def check(self) -> None:
        if self.max_length <= self.min_length:
            raise ParameterError(
                "robot.leg.max_length", self.max_length, f"must be > robot.leg.min_length ({self.min_length})"
            )
        if self.upper_length + self.lower_length < self.max_length:
            raise ParameterError(
                "robot.leg.max_length",
                self.max_length,
                f"must be <= robot.leg.upper_length + robot.leg.lower_length "
                f"({self.upper_length + self.lower_length:g}): the rod would leave its barrel",
            )
        if self.lower_length > self.min_length:
            raise ParameterError(
                "robot.leg.lower_length",
                self.lower_length,
                f"must be <= robot.leg.min_length ({self.min_length}): the rod would pass the hip",
            )


@section
class ActuatorParams(Section):
    """The four hydraulic cylinders and their servo-valves (Fig 9-10), linearized valve model.

    Flow ``Q = K_q u - K_c P_L`` (Merritt; Jelali & Kroll), valve command ``u`` in [-1, 1]
    through a first-order spool (``valve_time_constant``). With ``K_q = A v_max`` and
    ``K_c = K_q / P_s`` the cylinder force is ``F = P_s A (u - v / v_max)``, clamped to
    ``+-P_s A``: full force at stall, zero force at the no-load speed ``v_max``.
    Hip: a cylinder fixed to the trunk drives a pin at radius ``hip_lever_arm`` on the leg
    through the slider of Fig 10; torque ``F r cos(Q)`` (a slider-crank with a long rod).
    """

    SECTION = "robot.actuator"

    supply_pressure: float = spec(2.0e6, unit="Pa", doc="supply pressure P_s (20 bar)", low=1.0e4, high=1.0e8)
    leg_piston_area: float = spec(
        1.131e-4, unit="m^2", doc="leg cylinder piston area (12 mm bore)", low=1.0e-7, high=1.0
    )
    leg_max_speed: float = spec(
        0.3, unit="m/s", doc="no-load leg cylinder speed K_q/A", low=1.0e-4, high=10.0
    )
    hip_piston_area: float = spec(
        2.011e-4, unit="m^2", doc="hip cylinder piston area (16 mm bore)", low=1.0e-7, high=1.0
    )
    hip_max_speed: float = spec(
        0.08, unit="m/s", doc="no-load hip cylinder rod speed K_q/A", low=1.0e-4, high=10.0
    )
    hip_lever_arm: float = spec(
        0.04, unit="m", doc="radius r of the hip slider pin; arm r cos(Q)", low=0.001, high=1.0
    )
    hip_rod_length: float = spec(
        1.0,
        unit="m",
        doc="connecting length of the hip slider-crank (long: Fig 10's yoke)",
        low=0.01,
        high=100.0,
    )
    valve_time_constant: float = spec(
        0.01, unit="s", doc="servo-valve spool time constant (first order)", low=0.001, high=1.0
    )
    ankle_max_torque: float = spec(
        6.0,
        unit="N m",
        doc="free mount: stall torque of each ankle's rotary actuator (its command is in [-1, 1])",
        low=0.1,
        high=100.0,
    )
    ankle_max_speed: float = spec(
        4.0,
        unit="rad/s",
        doc="free mount: no-load speed of each ankle actuator (torque falls linearly to 0 there)",
        low=0.1,
        high=50.0,
    )
    ankle_range: float = spec(
        0.8, unit="rad", doc="free mount: ankle angle range is [-ankle_range, ankle_range]", low=0.1, high=1.5
    )

    def check(self) -> None:
        if self.hip_rod_length <= 2.0 * self.hip_lever_arm:
            raise ParameterError(
                "robot.actuator.hip_rod_length",
                self.hip_rod_length,
                f"must be > 2 * robot.actuator.hip_lever_arm ({2.0 * self.hip_lever_arm:g})",
            )


@section
class SensorParams(Section):
    """Sensor noise (standard deviations, white, per sample) and the fluid-velocity sensor (Fig 11).

    The fluid-velocity sensor is a neutrally buoyant sphere on springs relative to the trunk,
    dragged by ``1/2 rho C_d A |w| w`` (``w``: fluid velocity relative to the sphere); it reads
    the spring deflection and the sphere's acceleration and inverts the drag law.
    """

    SECTION = "robot.sensor"

    imu_accel_noise: float = spec(0.02, unit="m/s^2", doc="trunk accelerometer noise", low=0.0, high=100.0)
    imu_velocity_noise: float = spec(
        0.002, unit="m/s", doc="trunk velocity estimate noise", low=0.0, high=10.0
    )
    leg_angle_noise: float = spec(0.002, unit="rad", doc="leg IMU angle noise", low=0.0, high=1.0)
    leg_length_noise: float = spec(0.0005, unit="m", doc="leg length (flex sensor) noise", low=0.0, high=0.1)
    joint_velocity_noise: float = spec(
        0.005, unit="rad/s or m/s", doc="encoder velocity noise", low=0.0, high=10.0
    )
    contact_threshold: float = spec(
        0.5, unit="N", doc="contact switch closes above this force", low=0.0, high=1000.0
    )
    sphere_diameter: float = spec(0.1, unit="m", doc="fluid sensor sphere diameter", low=0.005, high=1.0)
    sphere_drag_coefficient: float = spec(0.47, doc="sphere drag coefficient C_d", low=0.01, high=10.0)
    sphere_added_mass_coefficient: float = spec(
        0.5, doc="sphere added-mass coefficient C_m", low=0.0, high=10.0
    )
    spring_stiffness: float = spec(
        5.0, unit="N/m", doc="sensor spring stiffness per axis", low=0.01, high=1.0e4
    )
    spring_damping: float = spec(
        0.5, unit="N s/m", doc="sensor mechanism damping per axis", low=0.0, high=100.0
    )
    deflection_noise: float = spec(
        1.0e-5, unit="m", doc="sensor deflection reading noise", low=0.0, high=0.01
    )
    sphere_accel_noise: float = spec(0.0005, unit="m/s^2", doc="sensor sphere IMU noise", low=0.0, high=10.0)
    morison_blend_time: float = spec(
        8.0,
        unit="s",
        doc="read-back: Morison observer blended to the drag inversion over this time (0: drag only)",
        low=0.0,
        high=600.0,
    )
    fluid_filter_time: float = spec(
        0.1, unit="s", doc="low-pass time constant of the drag-force estimate", low=0.001, high=10.0
    )
    pitch_noise: float = spec(0.002, unit="rad", doc="trunk IMU pitch angle noise", low=0.0, high=0.5)
    pitch_rate_noise: float = spec(
        0.005, unit="rad/s", doc="trunk IMU pitch rate (gyro) noise", low=0.0, high=1.0
    )
    load_cell_noise: float = spec(
        0.05, unit="N", doc="heel and toe load cell noise (each foot has one under each)", low=0.0, high=10.0
    )
    ankle_angle_noise: float = spec(0.001, unit="rad", doc="ankle encoder noise", low=0.0, high=0.1)


@section
class RobotParams(Section):
    """The robot apart from the trunk's Uzmp constants (which are ``[body]``)."""

    SECTION = "robot"

    height: float = spec(0.9, unit="m", doc="overall standing height (trunk top)", low=0.05, high=20.0)
    width: float = spec(0.222, unit="m", doc="trunk width along y", low=0.01, high=10.0)
    trunk_length: float = spec(0.2, unit="m", doc="trunk length along x (geometry only)", low=0.01, high=10.0)
    hip_spacing: float = spec(0.12, unit="m", doc="distance between the legs along y", low=0.005, high=10.0)
    hip_offset_z: float = spec(
        0.0, unit="m", doc="hip axis height above the trunk centre of mass", low=-10.0, high=10.0
    )
    trunk_added_mass_z_ratio: float = spec(
        1.0, doc="trunk added mass along z over body.added_mass (along x)", low=0.0, high=100.0
    )
    trunk_damping_z_ratio: float = spec(
        1.0, doc="trunk damping along z over the x damping", low=0.0, high=100.0
    )
    model: str = spec(
        "biped",
        doc="biped: the paper's planar biped (everything below); quadruped: the built-in quadruped "
        "twin ([quadruped]; `walk` with [quadruped.gait], sweep scenario 'quadruped-current'; recover and "
        "the other sweep scenarios are the biped's only)",
        choices=("biped", "quadruped"),
    )
    mount: str = spec(
        "boom",
        doc="boom: the prototype's rig holds the pitch (no ankles); free: pitch free, actuated ankles",
        choices=("boom", "free"),
    )
    contact_noslip_iterations: int = spec(
        0,
        doc="the twin's floor contacts: MuJoCo's no-slip iterations (option noslip_iterations), "
        "which remove the creep of its soft friction under a steady sideways load (0: none, a loaded "
        "foot creeps about 0.4 mm/s; docs/simulation.md, Contact)",
        low=0,
        high=100,
    )
    trunk_pitch_added_inertia_ratio: float = spec(
        1.0,
        doc="free mount: the trunk's added pitch inertia over the strip estimate "
        "(m'_x h^2 + m'_z l^2) / 12 (docs/simulation.md)",
        low=0.0,
        high=10.0,
    )
    trunk_pitch_damping_ratio: float = spec(
        1.0,
        doc="free mount: the trunk's rotational damping over the strip estimate from X_u, X_u|u| "
        "(docs/simulation.md)",
        low=0.0,
        high=10.0,
    )
    feet: tuple[str, ...] = spec(
        (),
        doc="--robot FILE.xml: the names of the feet's sites (default: every site whose name ends in "
        "'foot'; docs/quadruped.md, Your own robot)",
    )
    displaced_volume_m3: float = spec(
        0.0,
        unit="m^3",
        doc="--robot FILE.xml: the robot's displaced volume, shared over its bodies by their geoms' "
        "volumes; 0: the geoms' total volume (docs/quadruped.md, Your own robot)",
        low=0.0,
        high=100.0,
    )
    boom: BoomParams = spec(BoomParams(), doc="the boom (axes)")
    leg: LegParams = spec(LegParams(), doc="each leg")
    actuator: ActuatorParams = spec(ActuatorParams(), doc="hydraulic actuators")
    sensor: SensorParams = spec(SensorParams(), doc="sensors")
    thrusters: ThrustersParams = spec(ThrustersParams(), doc="thrusters (used when [thrust] is enabled)")

    def check(self) -> None:
        for k, name in enumerate(self.feet):
            if not name.strip():
                raise ParameterError(f"robot.feet[{k}]", name, "must name a site (not empty)")
            if name in self.feet[:k]:
                raise ParameterError(f"robot.feet[{k}]", name, "must name each foot once")
