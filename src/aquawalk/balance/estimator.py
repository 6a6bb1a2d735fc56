"""State estimation: the centre of mass, its divergent component and the water's force, from the
robot's own sensors (leg kinematics, foot load cells, the trunk IMU and the flow sensor).

Every period (:func:`estimate`, one compiled kernel on the record :data:`ESTIMATOR`):

1. **Kinematics**: each loaded foot (its heel and toe load cells carry more than the contact
   threshold) gives the trunk's position from its ankle's foothold:
   ``x_i = ankle_i - L_i sin(Q_i - theta) - h sin(theta)`` (the sole is at
   ``hip + L (sin Q, -cos Q)`` in the trunk's frame, :mod:`aquawalk.control.legs`; the trunk
   pitched by ``theta``; the hip ``h = robot.hip_offset_z`` above the trunk's centre of mass);
   the feet's estimates are averaged by their loads. The footholds are the plan's at the start
   and, for each landing, where the leg puts the foot from the estimate of that period (leg
   odometry: a foot that lands short of its plan, as the free robot's do by about 7 mm, is where
   it landed).
2. **A Kalman filter** on ``(x, x')`` driven by the accelerometer (``a_x`` of the specific
   force, world axes), measured by that position and by the trunk's velocity sensor, with its
   steady-state gain (:func:`kalman_gain`: the sensors' noises of ``[robot.sensor]`` plus
   ``FOOTHOLD_SIGMA_M`` for a foot that did not land exactly where it was planned).
3. **The divergent component of motion** ``xi = x + x'/lambda`` with ``lambda`` the whole
   robot's still-water pendulum rate (:class:`aquawalk.balance.ceiling.ReducedRobot`): the
   capture point of the in-water pendulum.
4. **The water's force on the whole robot** along x (Eq 4 with the Morison term summed over the
   bodies): ``B1 u + B2 |u| u + BM a_f`` with ``u`` the flow sensor's reading (relative to the
   trunk) and ``a_f`` the world flow's acceleration (the sensed flow plus the trunk's velocity,
   differentiated through a first-order filter of ``FLOW_FILTER_S``).
5. **A momentum observer of the water's moment**, independent of the flow sensor: the whole
   robot as the reduced pendulum about the floor (:class:`aquawalk.balance.ceiling.ReducedRobot`,
   ``I x'' = W (x - p) + tau``, Eq 6's moment balance with the whole robot's net weight ``W`` and
   ``I = sum m z``), its momentum ``I x'`` from the filter and the centre of pressure ``p`` from the
   load cells under the footholds; the residual ``r = K (I x' - I x'_0 - integral (W (x - p) + r))``
   follows ``tau`` through a first-order lag of ``1 / OBSERVER_GAIN_PER_S``; divided by the height
   of the whole robot's drag (``A1 / B1``) it is ``fluid_force_x_obs``. Its limits: the reduced
   pendulum leaves out the legs' own momentum (a swinging leg reads as water) and the whole robot's
   centre of mass is taken as the trunk's.

The estimate is the trunk's centre of mass, the point the planner plans (its ``x``; the whole
robot's centre of mass is within a few millimetres of it along x, the legs hanging below).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..compiled import kernel
from ..params import Params
from ..records import f8, new_record, record_type
from ..water.law import drag

if TYPE_CHECKING:
    from .ceiling import ReducedRobot

FloatArray = NDArray[np.float64]

#: a foot's landing off its planned foothold, m (a measurement noise of the kinematics)
FOOTHOLD_SIGMA_M = 0.002
#: the time constant of the flow's acceleration filter, s
FLOW_FILTER_S = 0.05
#: the momentum observer's bandwidth, 1/s (a lag of 0.1 s: a third of the sweeps' 0.3 s rise of a push)
OBSERVER_GAIN_PER_S = 10.0

ESTIMATOR = record_type(
    (
        f8("dt", doc="the controller's period, s"),
        f8("hip_z", doc="the hip above the trunk's centre of mass, m"),
        f8("rate", doc="the whole robot's still-water pendulum rate lambda, 1/s"),
        f8("b1", doc="the whole robot's linear drag, N s/m"),
        f8("b2", doc="its quadratic drag, N s^2/m^2"),
        f8("bm", doc="its Morison mass, kg"),
        f8("threshold", doc="a foot is loaded above this normal force, N"),
        f8("gain", (2, 2), "the Kalman filter's steady-state gain [x, x'] x [position, velocity]"),
        f8("started", doc="1 once the filter holds an estimate"),
        f8("x", doc="the estimate: position, m"),
        f8("xd", doc="velocity, m/s"),
        f8("x_kin", doc="this period's kinematic position (NaN: no foot loaded), m"),
        f8("foothold", 2, "each foot's ankle on the floor (estimated at its landing), m"),
        f8("loaded", 2, "1 where the foot was loaded last period"),
        f8("samples", 2, "the samples averaged into each foothold since its landing"),
        f8("flow", doc="the world flow along x last period, m/s"),
        f8("flow_acc", doc="its filtered acceleration, m/s^2"),
        f8("heel", doc="the heel's load cell behind the ankle, m"),
        f8("toe", doc="the toe's load cell ahead of the ankle, m"),
        f8("weight", doc="the whole robot's net weight W, N"),
        f8("inertia", doc="its I = sum m z (the pendulum's inertia about the floor over its height), kg m"),
        f8("obs_gain", doc="the momentum observer's bandwidth, 1/s"),
        f8("obs_height", doc="the height of the whole robot's drag A1 / B1, m"),
        f8("obs_momentum0", doc="I x' when the observer started, kg m^2/s"),
        f8("obs_integral", doc="the integral of W (x - p) + r since then, kg m^2/s"),
        f8("obs_moment", doc="the residual r: the water's moment about the floor, N m"),
        f8("cop", doc="the last centre of pressure of the load cells, m"),
        f8("com_x", doc="out: the centre of mass x, m"),
        f8("dcm_x", doc="out: its divergent component x + x'/lambda, m"),
        f8("fluid_force_x", doc="out: the water's force on the robot along x, N"),
        f8("fluid_force_x_obs", doc="out: the same from the momentum observer, N"),
    )
)


def kalman_gain(dt: float, accel_sigma: float, position_sigma: float, velocity_sigma: float) -> FloatArray:
    """The steady-state Kalman gain (2 x 2) of ``(x, x')`` driven by a measured acceleration of
    noise ``accel_sigma`` (m/s^2) over ``dt`` (s), measured in position and in velocity."""
    from scipy.linalg import solve_discrete_are

    a = np.array([[1.0, dt], [0.0, 1.0]])
    b = np.array([[0.5 * dt * dt], [dt]])
    q = (b @ b.T) * accel_sigma**2 + np.eye(2) * 1e-12
    r = np.diag([position_sigma**2, velocity_sigma**2])
    p = solve_discrete_are(a.T, np.eye(2), q, r)
    gain: FloatArray = p @ np.linalg.inv(p + r)
    return gain


def _drag_height(robot: ReducedRobot) -> float:
    """The height of the whole robot's drag ``A1 / B1``, m; without damping the pendulum's
    ``I / M`` (the moment then has no drag to divide: the mass's height is the natural lever)."""
    return robot.a1_ns / robot.b1_nspm if robot.b1_nspm > 0.0 else robot.inertia_kgm / robot.mass_kg


def estimator_record(params: Params) -> NDArray[np.void]:
    """The estimator's record for the robot of ``params`` (before its first period)."""
    from .ceiling import ReducedRobot

    s, leg = params.robot.sensor, params.robot.leg
    robot = ReducedRobot.from_params(params)
    length = robot.leg_length_m
    position = math.sqrt(
        (length * s.leg_angle_noise) ** 2 + (length * s.pitch_noise) ** 2 + s.leg_length_noise**2
        + FOOTHOLD_SIGMA_M**2
    )  # fmt: skip
    dt = params.control.period_s
    return new_record(
        ESTIMATOR,
        {
            "dt": dt, "hip_z": params.robot.hip_offset_z, "rate": robot.capture_rate_per_s,
            "b1": robot.b1_nspm, "b2": robot.b2_ns2pm2, "bm": robot.bm_kg,
            "threshold": s.contact_threshold, "heel": leg.heel, "toe": leg.toe,
            "weight": robot.weight_n, "inertia": robot.inertia_kgm, "obs_gain": OBSERVER_GAIN_PER_S,
            "obs_height": _drag_height(robot),
            "gain": kalman_gain(dt, s.imu_accel_noise, position, s.imu_velocity_noise),
            "started": 0.0, "x_kin": math.nan,
        },
    )  # fmt: skip


@kernel
def estimate(e: Any, readings: Any, ankles_x: FloatArray) -> None:
    """One period of the estimator ``e`` (:data:`ESTIMATOR`) on ``readings`` (a readings record
    array); ``ankles_x`` (2,): the feet's ankles where the plan has them (m, used at the start):
    the outputs ``com_x``, ``dcm_x``, ``fluid_force_x`` (see the module docstring)."""
    s, r = e[0], readings[0]
    theta = r["pitch"]
    hip = s["hip_z"] * math.sin(theta)
    if s["started"] == 0.0:  # the feet stand where the plan starts them: as if long averaged
        s["foothold"][0], s["foothold"][1] = ankles_x[0], ankles_x[1]
        s["samples"][0], s["samples"][1] = 1.0e9, 1.0e9
    legs = np.empty(2)
    on = np.zeros(2)
    for i in range(2):
        legs[i] = r["joint_position"][2 + i] * math.sin(r["joint_position"][i] - theta)
        load = r["foot_force"][i, 0] + r["foot_force"][i, 1]
        if load > s["threshold"]:
            on[i] = load
            if s["loaded"][i] == 0.0 and s["started"] != 0.0:  # a landing: where the leg put it
                s["foothold"][i] = s["x"] + legs[i] + hip
                s["samples"][i] = 1.0
    # while both feet are down the newer foothold is refined from the older one (the mean over
    # the double support of the two legs' difference: the settled foot, and less noise)
    if on[0] > 0.0 and on[1] > 0.0 and s["started"] != 0.0:
        new = 0 if s["samples"][0] < s["samples"][1] else 1
        if s["samples"][new] > 0.0:
            old = 1 - new
            n = s["samples"][new] + 1.0
            guess = s["foothold"][old] - legs[old] + legs[new]
            s["foothold"][new] += (guess - s["foothold"][new]) / n
            s["samples"][new] = n
    num, den, moment = 0.0, 0.0, 0.0
    for i in range(2):
        if on[i] > 0.0:
            num += on[i] * (s["foothold"][i] - legs[i] - hip)
            den += on[i]
            ff = r["foot_force"][i]
            moment += ff[0] * (s["foothold"][i] - s["heel"]) + ff[1] * (s["foothold"][i] + s["toe"])
            s["loaded"][i] = 1.0
        else:
            s["loaded"][i] = 0.0
    s["x_kin"] = num / den if den > 0.0 else math.nan
    v_meas = r["imu_velocity"][0]
    flow = r["fluid_velocity"][0] + v_meas
    dt = s["dt"]
    if s["started"] == 0.0:
        if den == 0.0:
            return
        s["x"], s["xd"], s["flow"], s["flow_acc"], s["started"] = s["x_kin"], v_meas, flow, 0.0, 1.0
        s["obs_momentum0"], s["obs_integral"], s["obs_moment"] = s["inertia"] * v_meas, 0.0, 0.0
        s["cop"] = moment / den
    else:
        a = r["imu_accel"][0]
        s["x"] += s["xd"] * dt + 0.5 * a * dt * dt
        s["xd"] += a * dt
        ev = v_meas - s["xd"]
        k = s["gain"]
        if den > 0.0:
            ex = s["x_kin"] - s["x"]
            s["x"] += k[0, 0] * ex + k[0, 1] * ev
            s["xd"] += k[1, 0] * ex + k[1, 1] * ev
        else:  # no foot on the floor: the velocity alone
            s["x"] += k[0, 1] * ev
            s["xd"] += k[1, 1] * ev
        blend = dt / (FLOW_FILTER_S + dt)
        s["flow_acc"] += blend * ((flow - s["flow"]) / dt - s["flow_acc"])
        s["flow"] = flow
        if den > 0.0:  # in flight the last centre of pressure holds
            s["cop"] = moment / den
        s["obs_integral"] += (s["weight"] * (s["x"] - s["cop"]) + s["obs_moment"]) * dt
        s["obs_moment"] = s["obs_gain"] * (s["inertia"] * s["xd"] - s["obs_momentum0"] - s["obs_integral"])
    u = r["fluid_velocity"][0]
    s["com_x"] = s["x"]
    s["dcm_x"] = s["x"] + s["xd"] / s["rate"]
    s["fluid_force_x"] = drag(u, s["b1"], s["b2"]) + s["bm"] * s["flow_acc"]
    s["fluid_force_x_obs"] = s["obs_moment"] / s["obs_height"]


__all__ = [
    "ESTIMATOR",
    "FLOW_FILTER_S",
    "FOOTHOLD_SIGMA_M",
    "OBSERVER_GAIN_PER_S",
    "estimate",
    "estimator_record",
    "kalman_gain",
]
