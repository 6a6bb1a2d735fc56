"""What the quadruped's controller reads, once a physics step (docs/quadruped.md, Sensors).

As on a real robot, each with white Gaussian noise from a seeded generator:

- the IMU: the trunk's orientation turned by a small random rotation (``attitude_noise`` per
  axis, in the trunk's frame: :func:`~aquawalk.numerics.rotation_exp`) and its angular rate (``gyro_noise``);
- the trunk's velocity estimate (``[robot.sensor] imu_velocity_noise``) and its position from
  leg odometry (``position_noise``; the CoM, computed from the same odometry, carries the same
  error); with ``estimator`` (the default) a Kalman filter per world axis on ``(p, p')``, driven
  by the accelerometer (the trunk's acceleration, gravity removed, ``[robot.sensor]
  imu_accel_noise``) and measured by both, at its steady-state gain
  (:func:`aquawalk.balance.estimator.kalman_gain`, the biped's), gives the position and
  velocity the controller reads, and the CoM shifted by the same correction;
- the joint encoders: angles (``[robot.sensor] leg_angle_noise``) and rates
  (``joint_velocity_noise``);
- the flow sensor of Fig 11 on the hull's nose (the site ``flow_sensor``, else the base): the
  sphere on springs of ``[robot.sensor]``, its dynamics in world axes
  (:func:`aquawalk.sim.sensors.fluid_sensor_advance`, the biped's law in 3-D, its springs the same
  along every axis), read back to the flow relative to the trunk, then to the world by adding
  the trunk's velocity estimate; the flow's acceleration (for the feed-forward of its Morison
  force) is the rate of that estimate through a first-order low-pass of ``fluid_filter_time``.

The kinematic quantities the controller computes from them on a real robot (the feet's
positions, Jacobians, the legs' bias forces) are taken at the true pose: their error is of the
order of the encoders' noise. ``[quadruped.sensor] ideal = true`` gives the twin's state and the
true flow, no noise and no sensor dynamics.

The reading's law is :func:`read_sensors` over the records :data:`SENSE_CONSTANTS` and
:data:`READING`, which the controller's compiled tick runs
(:func:`aquawalk.quadruped.control.quadruped_sense`); the flow sensor's mount velocity is
MuJoCo's own call before it (:meth:`QuadrupedSensing.prepare`).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..balance.estimator import kalman_gain
from ..bundles import BundleKind
from ..compiled import jitable
from ..numerics import rotation_exp
from ..params import Params
from ..records import f8, i8, new_record, record_type
from ..sim.sensors import FluidVelocitySensor, fluid_sensor_advance, fluid_sensor_rest
from ..water.callback import water_state

FloatArray = NDArray[np.float64]

#: noise rows drawn at once (the generator's stream is the same as one row a reading)
NOISE_BLOCK = 1024

#: what a reading is made with
SENSE_CONSTANTS = record_type(
    (
        f8("dt", doc="the physics step, s"),
        f8("filter_time", doc="the flow acceleration's low-pass time constant, s"),
        f8("ideal", doc="1: the twin's state, no noise, no sensor dynamics"),
        f8("estimator", doc="1: the Kalman filter of the trunk's position and velocity"),
        f8("has_site", doc="1: the flow sensor on the site flow_sensor, else on the base"),
        f8("gain", (2, 2), "the filter's steady gain [p, p'] x [position, velocity]"),
        i8("base", doc="the base body's id"),
        i8("base_dofs", 3, "the base's translational dofs x, y, z"),
    )
)

#: one reading and the filters' state
READING = record_type(
    (
        f8("rot", (3, 3), "the trunk's orientation (IMU), world from trunk"),
        f8("origin", 3, "the trunk's origin (odometry, filtered), world, m"),
        f8("vel", 3, "the trunk's velocity, world, m/s"),
        f8("omega", 3, "the trunk's angular rate, world, rad/s"),
        f8("com", 3, "the CoM (odometry, moved with the filter's correction), world, m"),
        f8("flow", 3, "the flow, world, m/s"),
        f8("flow_acc", 3, "the flow's acceleration, low-passed, world, m/s^2"),
        f8("kf", (3, 2), "the filter's state per world axis: position, velocity"),
        f8("kf_started", doc="1 once the filter has its first reading"),
        f8("mount_prev", 3, "the flow sensor's mount velocity at the last reading, m/s"),
        f8("mount_started", doc="1 once the sphere has been put at rest in its first flow"),
        f8("flow_prev", 3, "the flow at the last reading, m/s"),
        f8("flow_started", doc="1 once a flow has been read"),
    )
)

#: the fields a reading works on (the controller's bundle holds them too)
SENSE_FIELDS = (
    "sense_consts", "reading", "sphere_c", "sphere_st", "head", "noise", "mount",
    "xmat", "xpos", "cvel", "subtree_com", "qpos", "qvel", "qacc", "qpos_read", "qvel_read",
    "joint_qadr", "joint_dadr",
)  # fmt: skip

SENSE_BUNDLE = BundleKind("QuadrupedSenseBundle", SENSE_FIELDS, __name__)


@jitable
def read_sensors(b: Any, row: int) -> None:
    """One reading (see the module) from the twin's state into ``b.reading``, ``b.qpos_read``,
    ``b.qvel_read``; ``b.noise[row]`` is this reading's noise (the order of
    :attr:`QuadrupedSensing.sigma`),
    ``b.mount`` the flow sensor site's velocity (angular, linear; world)."""
    c, r, h = b.sense_consts[0], b.reading[0], b.head[0]
    base, dofs = c["base"], c["base_dofs"]
    rot, origin, vel, omega, com = r["rot"], r["origin"], r["vel"], r["omega"], r["com"]
    flow, flow_acc = r["flow"], r["flow_acc"]
    for k in range(b.qpos.size):
        b.qpos_read[k] = b.qpos[k]
    for k in range(b.qvel.size):
        b.qvel_read[k] = b.qvel[k]
    if c["ideal"] != 0.0:
        for i in range(3):
            for j in range(3):
                rot[i, j] = b.xmat[base, 3 * i + j]
            origin[i] = b.xpos[base, i]
            vel[i] = b.qvel[dofs[i]]
            omega[i] = b.cvel[base, i]
            com[i] = b.subtree_com[base, i]
            flow[i] = h["velocity"][i]
            flow_acc[i] = h["acceleration"][i]
        return
    z = b.noise[row]
    n = b.joint_qadr.size
    # the IMU's orientation: the true one turned by the small rotation z[0:3] in the trunk's frame
    turn = np.empty((3, 3))
    rotation_exp(z[0:3], turn)
    for i in range(3):
        for j in range(3):
            rot[i, j] = (
                b.xmat[base, 3 * i] * turn[0, j] + b.xmat[base, 3 * i + 1] * turn[1, j]
                + b.xmat[base, 3 * i + 2] * turn[2, j]
            )  # fmt: skip
    for i in range(3):
        omega[i] = b.cvel[base, i] + z[3 + i]
        origin[i] = b.xpos[base, i] + z[6 + i]
        com[i] = b.subtree_com[base, i] + z[6 + i]
        vel[i] = b.qvel[dofs[i]] + z[9 + i]
    for k in range(n):
        b.qpos_read[b.joint_qadr[k]] += z[15 + k]
        b.qvel_read[b.joint_dadr[k]] += z[15 + n + k]
    if c["estimator"] != 0.0:
        trunk_filter(c, r, b.qacc, z)
    # the flow sensor: its sphere driven by the true flow and its mount's motion
    mount = np.empty(3)
    accel = np.zeros(3)
    for i in range(3):
        mount[i] = b.mount[3 + i] if c["has_site"] != 0.0 else b.qvel[dofs[i]]
    if r["mount_started"] == 0.0:  # at rest in the flow it starts in
        rel = np.empty(3)
        for i in range(3):
            rel[i] = h["velocity"][i] - mount[i]
        fluid_sensor_rest(b.sphere_c, b.sphere_st, rel)
        r["mount_started"] = 1.0
    else:
        for i in range(3):
            accel[i] = (mount[i] - r["mount_prev"][i]) / c["dt"]
    for i in range(3):
        r["mount_prev"][i] = mount[i]
    current = np.empty(6)
    for i in range(3):
        current[i], current[3 + i] = h["velocity"][i], h["acceleration"][i]
    fluid_sensor_advance(
        b.sphere_c, b.sphere_st, mount, accel, current, z[15 + 2 * n : 18 + 2 * n],
        z[18 + 2 * n : 21 + 2 * n], c["dt"], 1.0,
    )  # fmt: skip
    est = b.sphere_st[0]["est"]
    alpha = c["dt"] / (c["filter_time"] + c["dt"])
    for i in range(3):
        now = est[i] + vel[i]
        if r["flow_started"] != 0.0:
            rate = (now - r["flow_prev"][i]) / c["dt"]
            flow_acc[i] += alpha * (rate - flow_acc[i])
        r["flow_prev"][i] = now
        flow[i] = now
    r["flow_started"] = 1.0


@jitable
def trunk_filter(c: Any, r: Any, qacc: FloatArray, z: FloatArray) -> None:
    """The Kalman filter of the trunk's position and velocity per world axis (see the module):
    predicted with the accelerometer (``qacc`` of the base's dofs plus the noise ``z[12:15]``,
    m/s^2), corrected by this reading's odometry and velocity at the steady gain; the readings
    replaced by the estimate, the CoM moved with the position."""
    kf, g, h = r["kf"], c["gain"], c["dt"]
    origin, vel, com = r["origin"], r["vel"], r["com"]
    for i in range(3):
        if r["kf_started"] == 0.0:  # starts from the first reading
            kf[i, 0], kf[i, 1] = origin[i], vel[i]
        else:
            a = qacc[c["base_dofs"][i]] + z[12 + i]
            p = kf[i, 0] + kf[i, 1] * h + 0.5 * a * h * h
            v = kf[i, 1] + a * h
            ip, iv = origin[i] - p, vel[i] - v
            kf[i, 0] = p + (g[0, 0] * ip + g[0, 1] * iv)
            kf[i, 1] = v + (g[1, 0] * ip + g[1, 1] * iv)
        com[i] += kf[i, 0] - origin[i]
        origin[i], vel[i] = kf[i, 0], kf[i, 1]
    r["kf_started"] = 1.0


def _reading(name: str, doc: str) -> Any:
    """A property of :class:`QuadrupedSensing`: the field ``name`` of its :data:`READING` record
    (a view)."""

    def get(self: QuadrupedSensing) -> FloatArray:
        return np.asarray(self.reading[0][name])

    return property(get, doc=doc)


class QuadrupedSensing:
    """The readings of one robot's sensors (see the module), refreshed by :meth:`read`."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        params: Params,
        base: int,
        base_dofs: tuple[int, int, int],
        joint_qadr: NDArray[np.int_],
        joint_dadr: NDArray[np.int_],
        seed: int = 0,
    ) -> None:
        self.model, self.data = model, data
        self.base, self.base_dofs = base, np.array(base_dofs)
        self.joint_qadr = np.asarray(joint_qadr, dtype=np.int64)
        self.joint_dadr = np.asarray(joint_dadr, dtype=np.int64)
        q, r = params.quadruped.sensor, params.robot.sensor
        self.ideal = bool(q.ideal)
        self.rng = np.random.default_rng(seed)
        n = self.joint_qadr.size
        #: the noises of one reading, in the order they are drawn: attitude 3, gyro 3, position 3,
        #: velocity 3, acceleration 3, joint angles n, joint rates n, the sphere's deflection 3
        #: and IMU 3
        self.sigma = np.concatenate(
            [
                np.full(3, q.attitude_noise),
                np.full(3, q.gyro_noise),
                np.full(3, q.position_noise),
                np.full(3, r.imu_velocity_noise),
                np.full(3, r.imu_accel_noise),
                np.full(n, r.leg_angle_noise),
                np.full(n, r.joint_velocity_noise),
                np.full(3, r.deflection_noise),
                np.full(3, r.sphere_accel_noise),
            ]
        )
        self.dt = float(model.opt.timestep)
        self.sphere = FluidVelocitySensor(params, self.dt)
        try:
            self.site: int | None = model.site("flow_sensor").id
        except KeyError:
            self.site = None
        self.consts = new_record(
            SENSE_CONSTANTS,
            {
                "dt": self.dt,
                "filter_time": float(r.fluid_filter_time),
                "ideal": float(self.ideal),
                "estimator": float(q.estimator),
                "has_site": float(self.site is not None),
                "gain": kalman_gain(self.dt, r.imu_accel_noise, q.position_noise, r.imu_velocity_noise),
                "base": base,
                "base_dofs": np.asarray(base_dofs, dtype=np.int64),
            },
        )
        self.reading = new_record(READING, {"rot": np.eye(3)})
        self._noise = np.zeros((NOISE_BLOCK, self.sigma.size))
        self._row = NOISE_BLOCK
        self._mount = np.zeros(6)
        self.qpos = data.qpos.copy()
        self.qvel = data.qvel.copy()
        d = data
        #: what :func:`read_sensors` reads and writes, by field (:data:`SENSE_FIELDS`)
        self.fields = {
                "sense_consts": self.consts, "reading": self.reading, "sphere_c": self.sphere.constants,
                "sphere_st": self.sphere.state, "head": water_state(d), "noise": self._noise,
                "mount": self._mount, "xmat": d.xmat, "xpos": d.xpos,
                "cvel": d.cvel, "subtree_com": d.subtree_com, "qpos": d.qpos, "qvel": d.qvel,
                "qacc": d.qacc, "qpos_read": self.qpos, "qvel_read": self.qvel,
                "joint_qadr": self.joint_qadr, "joint_dadr": self.joint_dadr,
        }  # fmt: skip
        self._bundle: Any = None

    # the readings (views of the record: they change with every reading)
    rot = _reading("rot", "The trunk's orientation as read (world from trunk).")
    origin = _reading("origin", "The trunk's origin as read (world, m).")
    vel = _reading("vel", "The trunk's velocity as read (world, m/s).")
    omega = _reading("omega", "The trunk's angular rate as read (world, rad/s).")
    com = _reading("com", "The CoM as read (world, m).")
    flow = _reading("flow", "The flow as read (world, m/s).")
    flow_acc = _reading("flow_acc", "The flow's acceleration as read (world, m/s^2).")

    def prepare(self) -> int:
        """What comes before :func:`read_sensors`: this reading's noise row (drawn
        :data:`NOISE_BLOCK` rows at a time) and the flow sensor site's velocity (MuJoCo's
        ``mj_objectVelocity``, world frame). Returns the row."""
        if self.ideal:
            return 0
        if self._row >= NOISE_BLOCK - 1:
            self._noise[:] = self.rng.standard_normal((NOISE_BLOCK, self.sigma.size)) * self.sigma
            self._row = -1
        self._row += 1
        if self.site is not None:
            mujoco.mj_objectVelocity(
                self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self.site, self._mount, 0
            )
        return self._row

    def read(self) -> None:
        """Refresh the readings from the twin's state after ``mj_forward``/``mj_step``: the
        reading's law run from Python (the controller runs it compiled, inside its tick)."""
        if self._bundle is None:
            self._bundle = SENSE_BUNDLE.make(self.fields, compiled=False)
        read_sensors(self._bundle, self.prepare())
