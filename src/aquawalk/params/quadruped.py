"""The built-in quadruped twin (``[robot] model = "quadruped"``): a small seabed walker.

Beyond the paper, whose robot is the planar biped. The design and the arithmetic of every
default are in ``docs/quadruped.md``; the model builder is :mod:`aquawalk.quadruped`.

- ``[quadruped]``: the trunk, a sealed hull (box) with a float (syntactic foam) on top, and
  where the four hips sit on it;
- ``[quadruped.leg]``: each of the four identical legs, three links (hip abduction link, thigh,
  shank with its foot) and the joints' ranges;
- ``[quadruped.actuator]``: the twelve electric joint motors (stall torque, no-load speed).

Masses are dry masses; displaced volumes, added masses and drag come from the geometry
(:mod:`aquawalk.quadruped.design`).
"""

from __future__ import annotations

from ..errors import ParameterError
from .base import Section, section, spec


@section
class QuadrupedLegParams(Section):
    """One leg (all four alike): an abduction link from the hip's roll axis (along the trunk's x)
    out to the hip's pitch axis, a thigh and a shank ending in a spherical foot. Every link is a
    sealed cylinder; its displaced volume is the cylinder's (the foot's sphere added to the
    shank's)."""

    SECTION = "quadruped.leg"

    hip_link_length: float = spec(
        0.06,
        unit="m",
        doc="abduction link: from the roll axis out to the pitch axis (along y)",
        low=0.005,
        high=1.0,
    )
    hip_link_radius: float = spec(
        0.035,
        unit="m",
        doc="abduction link radius (the pitch motor's can, axis along y)",
        low=0.002,
        high=0.5,
    )
    hip_link_mass: float = spec(
        0.5, unit="kg", doc="abduction link mass (with the hip pitch motor)", low=0.01, high=100.0
    )
    thigh_length: float = spec(0.2, unit="m", doc="thigh: hip pitch axis to knee axis", low=0.02, high=2.0)
    thigh_radius: float = spec(0.025, unit="m", doc="thigh radius (a cylinder)", low=0.002, high=0.5)
    thigh_mass: float = spec(0.8, unit="kg", doc="thigh mass (with the knee motor)", low=0.01, high=100.0)
    shank_length: float = spec(0.2, unit="m", doc="shank: knee axis to the foot's centre", low=0.02, high=2.0)
    shank_radius: float = spec(0.012, unit="m", doc="shank radius (a cylinder)", low=0.002, high=0.5)
    shank_mass: float = spec(0.35, unit="kg", doc="shank mass, the foot's included", low=0.01, high=100.0)
    foot_radius: float = spec(
        0.025, unit="m", doc="radius of the spherical foot (its contact)", low=0.005, high=0.2
    )
    abduction_range: float = spec(
        0.6,
        unit="rad",
        doc="abduction angle range is [-abduction_range, abduction_range]",
        low=0.05,
        high=1.57,
    )
    hip_range: float = spec(
        1.6, unit="rad", doc="hip pitch range is [-hip_range, hip_range]", low=0.05, high=3.1
    )
    knee_min: float = spec(
        -2.6, unit="rad", doc="most bent knee (negative: the shank swings back)", low=-3.1, high=0.0
    )
    knee_max: float = spec(0.0, unit="rad", doc="straightest knee", low=-3.0, high=0.5)
    drag_coefficient: float = spec(
        1.2,
        doc="cross-flow drag coefficient of every link (circular cylinder, subcritical)",
        low=0.0,
        high=10.0,
    )
    stand_hip: float = spec(
        0.6, unit="rad", doc="standing pose: hip pitch (positive: thigh forward)", low=-3.1, high=3.1
    )
    stand_knee: float = spec(-1.2, unit="rad", doc="standing pose: knee angle", low=-3.1, high=0.5)

    def check(self) -> None:
        if self.knee_max <= self.knee_min:
            raise ParameterError(
                "quadruped.leg.knee_max",
                self.knee_max,
                f"must be > quadruped.leg.knee_min ({self.knee_min:g})",
            )
        if not self.knee_min <= self.stand_knee <= self.knee_max:
            raise ParameterError(
                "quadruped.leg.stand_knee",
                self.stand_knee,
                "must be in [quadruped.leg.knee_min, quadruped.leg.knee_max] = "
                f"[{self.knee_min:g}, {self.knee_max:g}]",
            )
        if abs(self.stand_hip) > self.hip_range:
            raise ParameterError(
                "quadruped.leg.stand_hip",
                self.stand_hip,
                f"must be in [-{self.hip_range:g}, {self.hip_range:g}] (quadruped.leg.hip_range)",
            )


@section
class QuadrupedActuatorParams(Section):
    """The joint motors: torque ``T = T_max (u - w / w_max)`` clamped to ``+-T_max``, command ``u`` in
    [-1, 1] (a DC motor's torque-speed line: full torque at stall, none at the no-load speed)."""

    SECTION = "quadruped.actuator"

    abduction_max_torque: float = spec(
        12.0, unit="N m", doc="abduction motor stall torque", low=0.1, high=1000.0
    )
    abduction_max_speed: float = spec(
        8.0, unit="rad/s", doc="abduction motor no-load speed", low=0.1, high=200.0
    )
    hip_max_torque: float = spec(12.0, unit="N m", doc="hip pitch motor stall torque", low=0.1, high=1000.0)
    hip_max_speed: float = spec(8.0, unit="rad/s", doc="hip pitch motor no-load speed", low=0.1, high=200.0)
    knee_max_torque: float = spec(
        18.0, unit="N m", doc="knee motor stall torque (geared)", low=0.1, high=1000.0
    )
    knee_max_speed: float = spec(5.3, unit="rad/s", doc="knee motor no-load speed", low=0.1, high=200.0)


@section
class QuadrupedGaitParams(Section):
    """The walking controller of the quadruped (docs/quadruped.md, The controller): the gait, the
    commanded motion, the swing, the joint servos' gains."""

    SECTION = "quadruped.gait"

    gait: str = spec(
        "crawl",
        doc="crawl: one leg at a time (hl, fl, hr, fr), three feet always down; trot: diagonal pairs",
        choices=("crawl", "trot"),
    )
    method: str = spec(
        "mpc",
        doc="pattern generator: mpc, the paper's; mpc-constrained, the planned Uzmp kept inside the box of "
        "the feet down (uzmp_margin)",
        choices=("mpc", "mpc-constrained"),
    )
    speed: float = spec(
        0.1, unit="m/s", doc="commanded forward speed (the trunk's x axis)", low=-1.0, high=1.0
    )
    yaw_rate: float = spec(
        0.0, unit="rad/s", doc="commanded turn rate about the vertical", low=-2.0, high=2.0
    )
    start_s: float = spec(
        1.0,
        unit="s",
        doc="standing before the first step (the CoM moves over the first support)",
        low=0.0,
        high=60.0,
    )
    crawl_cycle_s: float = spec(2.0, unit="s", doc="crawl: period of the four steps", low=0.2, high=60.0)
    crawl_swing_s: float = spec(
        0.4, unit="s", doc="crawl: one leg's swing (< a quarter of the cycle)", low=0.05, high=15.0
    )
    trot_cycle_s: float = spec(
        0.8, unit="s", doc="trot: period of the two diagonal steps", low=0.1, high=60.0
    )
    trot_swing_s: float = spec(
        0.3, unit="s", doc="trot: a diagonal pair's swing (< half the cycle)", low=0.05, high=30.0
    )
    swing_height: float = spec(0.05, unit="m", doc="foot lift at mid-swing", low=0.0, high=0.5)
    transfer_fraction: float = spec(
        1.0,
        doc="share of the four-feet phase over which the Uzmp reference moves from one support to the next",
        low=0.0,
        high=1.0,
    )
    kp: float = spec(60.0, unit="N m/rad", doc="a swinging leg's joint servo stiffness", low=0.0, high=1.0e4)
    kd: float = spec(1.5, unit="N m s/rad", doc="a swinging leg's joint servo damping", low=0.0, high=1.0e3)
    trunk_frequency: float = spec(
        1.0,
        unit="Hz",
        doc="natural frequency of the trunk's position servo in the contact wrench",
        low=0.01,
        high=20.0,
    )
    trunk_damping_ratio: float = spec(
        1.0, doc="damping ratio of the trunk's position servo", low=0.0, high=10.0
    )
    attitude_kp: float = spec(
        40.0, unit="N m/rad", doc="the trunk's attitude servo stiffness", low=0.0, high=1.0e4
    )
    attitude_kd: float = spec(
        4.0, unit="N m s/rad", doc="the trunk's attitude servo damping", low=0.0, high=1.0e3
    )
    friction_margin: float = spec(
        0.7, doc="share of the friction coefficient the contact forces may use", low=0.05, high=1.0
    )
    stance_kp: float = spec(
        400.0,
        unit="N/m",
        doc="a stance foot's hold near where it landed (a foot the load leaves stays put)",
        low=0.0,
        high=1.0e5,
    )
    stance_kd: float = spec(
        10.0, unit="N s/m", doc="a stance foot's hold: damping (beyond the slack)", low=0.0, high=1.0e4
    )
    stance_slack: float = spec(
        0.02,
        unit="m",
        doc="a stance foot's hold acts beyond this distance from where it landed (its rolling is free)",
        low=0.0,
        high=0.5,
    )
    flow_acceleration_feedforward: bool = spec(
        True,
        doc="the feet's wrench meets the water's Morison force on the robot in an accelerating flow "
        "(the sensed flow's acceleration times every body's rho V + m')",
    )
    step_adjustment_gain: float = spec(
        1.0,
        doc="a foothold is moved at its lift-off by this times the error of the sensed DCM "
        "(c + c'/omega of the in-water pendulum, per axis) from the plan's (1: the capture point's "
        "step; 0: the gait's footholds)",
        low=0.0,
        high=5.0,
    )
    max_step_adjustment_m: float = spec(
        0.08, unit="m", doc="the largest move of a foothold from the gait's", low=0.0, high=0.5
    )
    replan_from_estimate: bool = spec(
        False,
        doc="each MPC sample starts from the sensed CoM and its velocity (the state estimate), not "
        "from the plan's own state (open loop)",
    )
    uzmp_margin: float = spec(
        0.02,
        unit="m",
        doc="mpc-constrained: the planned Uzmp kept this far inside the box of the feet down",
        low=0.0,
        high=0.5,
    )

    def check(self) -> None:
        if self.crawl_swing_s > 0.25 * self.crawl_cycle_s:
            raise ParameterError(
                "quadruped.gait.crawl_swing_s",
                self.crawl_swing_s,
                f"must be <= crawl_cycle_s / 4 = {0.25 * self.crawl_cycle_s}",
            )
        if self.trot_swing_s > 0.5 * self.trot_cycle_s:
            raise ParameterError(
                "quadruped.gait.trot_swing_s",
                self.trot_swing_s,
                f"must be <= trot_cycle_s / 2 = {0.5 * self.trot_cycle_s}",
            )


@section
class QuadrupedSensorParams(Section):
    """What the quadruped's controller reads (docs/quadruped.md, Sensors): its IMU, its joint
    encoders, its trunk's position from leg odometry and the flow sensor of Fig 11 (the sphere of
    ``[robot.sensor]``), each with white noise; the velocity, joint and sphere noises are
    ``[robot.sensor]``'s."""

    SECTION = "quadruped.sensor"

    ideal: bool = spec(
        False,
        doc="true: the controller reads the twin's state and the true flow (no noise, no sensor dynamics)",
    )
    estimator: bool = spec(
        True,
        doc="a Kalman filter per axis fuses the accelerometer with the odometry and the velocity estimate",
    )
    attitude_noise: float = spec(
        0.002, unit="rad", doc="IMU orientation noise, per axis (a small rotation)", low=0.0, high=1.0
    )
    gyro_noise: float = spec(0.01, unit="rad/s", doc="IMU rate noise, per axis", low=0.0, high=10.0)
    position_noise: float = spec(
        0.001,
        unit="m",
        doc="trunk position (leg odometry) noise, per axis; the CoM's the same",
        low=0.0,
        high=1.0,
    )


@section
class QuadrupedParams(Section):
    """The quadruped's trunk: a sealed hull (a box, centred on the trunk's frame) with a float of
    syntactic foam on it, and the four hips on the hull's underside (``hip_x`` ahead of and
    behind the centre, ``hip_y`` to either side)."""

    SECTION = "quadruped"

    hull_length: float = spec(0.36, unit="m", doc="hull length along x", low=0.02, high=10.0)
    hull_width: float = spec(0.22, unit="m", doc="hull width along y", low=0.02, high=10.0)
    hull_height: float = spec(0.09, unit="m", doc="hull height along z", low=0.01, high=10.0)
    hull_mass: float = spec(
        9.5,
        unit="kg",
        doc="hull mass (housing, batteries, electronics, abduction motors)",
        low=0.1,
        high=1.0e4,
    )
    float_length: float = spec(0.36, unit="m", doc="float length along x", low=0.01, high=10.0)
    float_width: float = spec(0.22, unit="m", doc="float width along y", low=0.01, high=10.0)
    float_thickness: float = spec(0.03, unit="m", doc="float thickness along z", low=0.005, high=10.0)
    float_density: float = spec(
        350.0, unit="kg/m^3", doc="float material density (syntactic foam)", low=10.0, high=5000.0
    )
    float_elevation: float = spec(
        0.06,
        unit="m",
        doc="float centre above the hull centre (default: flush on the hull's top; negative: slung below)",
        low=-5.0,
        high=5.0,
    )
    hip_x: float = spec(
        0.15, unit="m", doc="hips ahead of (front) and behind (hind) the hull centre", low=0.0, high=5.0
    )
    hip_y: float = spec(
        0.07, unit="m", doc="hips' roll axes to either side of the hull centre", low=0.0, high=5.0
    )
    hip_z: float = spec(-0.045, unit="m", doc="hips' height above the hull centre", low=-5.0, high=5.0)
    trunk_drag_coefficient: float = spec(
        1.05,
        doc="drag coefficient of the trunk's envelope box on each face (a cube face-on)",
        low=0.0,
        high=10.0,
    )
    linear_drag_speed: float = spec(
        0.1384,
        unit="m/s",
        doc="linear drag = quadratic drag x this speed (the biped trunk's X_u / X_u|u|, for want of a fit)",
        low=0.0,
        high=10.0,
    )
    leg: QuadrupedLegParams = spec(QuadrupedLegParams(), doc="each leg")
    actuator: QuadrupedActuatorParams = spec(QuadrupedActuatorParams(), doc="joint motors")
    gait: QuadrupedGaitParams = spec(QuadrupedGaitParams(), doc="walking controller")
    sensor: QuadrupedSensorParams = spec(QuadrupedSensorParams(), doc="what the controller reads")
