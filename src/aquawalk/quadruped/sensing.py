"""What the quadruped's controller reads, once a physics step (docs/quadruped.md, Sensors).

As on a real robot, each with white Gaussian noise from a seeded generator:

- the IMU: the trunk's orientation turned by a small random rotation (``attitude_noise`` per
  axis, ``mju_quatIntegrate``) and its angular rate (``gyro_noise``);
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
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..balance.estimator import kalman_gain
from ..params import Params
from ..sim.sensors import FluidVelocitySensor
from ..water.callback import water_state

FloatArray = NDArray[np.float64]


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
        self.joint_qadr, self.joint_dadr = np.asarray(joint_qadr), np.asarray(joint_dadr)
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
        self.filter_time = float(r.fluid_filter_time)
        self.estimator = bool(q.estimator)
        #: the filter's gain [p, p'] x [position, velocity] and its state (3 axes x (p, p'))
        self.gain = kalman_gain(self.dt, r.imu_accel_noise, q.position_noise, r.imu_velocity_noise)
        self.state: FloatArray | None = None
        self._vel = np.zeros(6)
        self._mount_prev: FloatArray | None = None
        self._flow_prev: FloatArray | None = None
        # what the controller reads
        self.rot = np.eye(3)
        self.origin = np.zeros(3)
        self.vel = np.zeros(3)
        self.omega = np.zeros(3)
        self.com = np.zeros(3)
        self.qpos = data.qpos.copy()
        self.qvel = data.qvel.copy()
        self.flow = np.zeros(3)
        self.flow_acc = np.zeros(3)

    def _mount_velocity(self) -> FloatArray:
        """The flow sensor's mount: its velocity in the world, m/s."""
        if self.site is None:
            return np.asarray(self.data.qvel[self.base_dofs], dtype=float).copy()
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self.site, self._vel, 0
        )  # world frame: (angular, linear)
        return self._vel[3:].copy()

    def read(self) -> None:
        """Refresh the readings from the twin's state after ``mj_forward``/``mj_step``."""
        d, b = self.data, self.base
        head = water_state(d)[0]
        if self.ideal:
            self.rot = d.xmat[b].reshape(3, 3).copy()
            self.origin = d.xpos[b].copy()
            self.vel = np.asarray(d.qvel[self.base_dofs], dtype=float).copy()
            self.omega = d.cvel[b][:3].copy()
            self.com = d.subtree_com[b].copy()
            self.qpos[:] = d.qpos
            self.qvel[:] = d.qvel
            self.flow = np.array(head["velocity"], dtype=float)
            self.flow_acc = np.array(head["acceleration"], dtype=float)
            return
        z = self.rng.standard_normal(self.sigma.size) * self.sigma
        n = self.joint_qadr.size
        att, gyro, pos, vel, acc = z[0:3], z[3:6], z[6:9], z[9:12], z[12:15]
        quat = d.xquat[b].copy()
        mujoco.mju_quatIntegrate(quat, att, 1.0)  # turned by the small rotation ``att`` (rad)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        self.rot = rot.reshape(3, 3)
        self.omega = d.cvel[b][:3] + gyro
        self.origin = d.xpos[b] + pos
        self.com = d.subtree_com[b] + pos
        self.vel = np.asarray(d.qvel[self.base_dofs], dtype=float) + vel
        self.qpos[:] = d.qpos
        self.qpos[self.joint_qadr] += z[15 : 15 + n]
        self.qvel[:] = d.qvel
        self.qvel[self.joint_dadr] += z[15 + n : 15 + 2 * n]
        if self.estimator:
            self._filter(np.asarray(d.qacc[self.base_dofs], dtype=float) + acc)
        # the flow sensor: its sphere driven by the true flow and its mount's motion
        mount = self._mount_velocity()
        accel = np.zeros(3) if self._mount_prev is None else (mount - self._mount_prev) / self.dt
        if self._mount_prev is None:  # at rest in the flow it starts in
            self.sphere.reset(np.asarray(head["velocity"], dtype=float) - mount)
        self._mount_prev = mount
        relative = self.sphere.step(
            mount[0], mount[2], accel[0], accel[2], head["velocity"], head["acceleration"],
            z[15 + 2 * n :], v_trunk_y=mount[1], a_trunk_y=accel[1],
        )  # fmt: skip
        flow = relative + self.vel
        if self._flow_prev is not None:
            rate = (flow - self._flow_prev) / self.dt
            self.flow_acc += (self.dt / (self.filter_time + self.dt)) * (rate - self.flow_acc)
        self._flow_prev = flow
        self.flow = flow

    def _filter(self, accel: FloatArray) -> None:
        """The Kalman filter of the trunk's position and velocity per axis (see the module):
        predicted with ``accel`` (m/s^2, world), corrected by this reading's odometry and
        velocity; the readings replaced by the estimate, the CoM moved with the position."""
        if self.state is None:  # starts from the first reading
            self.state = np.column_stack([self.origin, self.vel])
        else:
            p, v, h = self.state[:, 0], self.state[:, 1], self.dt
            p = p + v * h + 0.5 * accel * h * h
            v = v + accel * h
            innovation = np.column_stack([self.origin - p, self.vel - v])
            self.state = np.column_stack([p, v]) + innovation @ self.gain.T
        shift = self.state[:, 0] - self.origin
        self.origin = self.state[:, 0].copy()
        self.vel = self.state[:, 1].copy()
        self.com = self.com + shift
