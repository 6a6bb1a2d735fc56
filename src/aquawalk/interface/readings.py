"""What the controller may see: :class:`Readings`, whose class body is the readings' layout table.

To add a sensor, add one row (a field) to the class body below, fill it where readings are
made (the twin's sensor law, :mod:`aquawalk.sim.sensing`, or your robot's loop) and read it where
the controller needs it: three files (``docs/add-a-sensor.md``). Its name, shape, unit and valid
range then reach :data:`READINGS_LAYOUT`, the record the kernels read by name
(``READINGS_LAYOUT.dtype``), the network protocol (:mod:`aquawalk.bridge`) and
``docs/protocol.md`` (a test checks the document against this table).
"""

from __future__ import annotations

import math

from .command import ACTUATOR_NAMES
from .layout import BoolArray, FloatArray, Layout, flags, scalar, vector
from .message import Message, table

#: upper bound of a reading's time (s): 11.6 days, beyond any run (the runs' limit is 24 h)
MAX_TIME_S = 1.0e6


class Readings(Message):
    """What the controller may see (the prototype's sensors, Fig 9), SI units.

    - ``t``: time, s.
    - ``imu_accel`` (3,): trunk accelerometer, specific force ``a - g`` in world axes (x, y, z),
      m/s^2; at rest ``(0, 0, +g)``.
    - ``imu_velocity`` (2,): trunk velocity estimate (x, z), m/s.
    - ``joint_position`` (4,): encoders ``Q1, Q2`` (rad, leg IMUs) and ``L1, L2`` (m, flex sensors).
    - ``leg_angle`` (2,), ``leg_length`` (2,): views of ``joint_position[0:2]`` and ``[2:4]``.
    - ``joint_velocity`` (4,): ``Q1d, Q2d`` (rad/s), ``L1d, L2d`` (m/s).
    - ``contacts`` (2, 2) bool: ``[foot 1|2, heel|toe]`` switches.
    - ``fluid_velocity`` (3,): fluid velocity relative to the trunk from the Fig 11 sensor, m/s.
    - ``upstream_time``, ``upstream_velocity``: the newest sample of the upstream flow sensor
      (:mod:`aquawalk.sim.upstream`; beyond the prototype): when it was measured (s; -1 before
      the first) and the world flow along x it read (m/s).
    - ``pitch``, ``pitch_rate``: trunk IMU pitch (rad, about +y: positive leans the top forward) and
      its gyro rate (rad/s); on the boom mount the rig holds the pitch at 0 (they read noise).
    - ``ankle_angle`` (2,), ``ankle_velocity`` (2,): ankle encoders (free mount; noise on the boom).
    - ``foot_force`` (2, 2): heel and toe load cells ``[foot 1|2, heel|toe]``, normal force, N.

    Construct with every field by keyword (or positionally in table order), or over a record
    with :meth:`of_record`. A producer that fills readings in place (the simulator) writes the
    record at each step: an array read from a field is a view of it, so keep a copy of an
    array, not the array, to compare it with the next readings.
    """

    __slots__ = ()

    # ---- the layout table: one row per field (name, shape, type, unit, valid range, meaning)
    t = scalar("s", 0.0, MAX_TIME_S, "time of the readings (since the reset)")
    imu_accel = vector(
        3,
        "m/s^2",
        -200.0,
        200.0,
        "trunk accelerometer: specific force a - g, world axes; (0, 0, +g) at rest",
        elements=("imu_accel_x", "imu_accel_y", "imu_accel_z"),
    )
    imu_velocity = vector(
        2, "m/s", -50.0, 50.0, "trunk velocity estimate (x, z)", elements=("imu_velocity_x", "imu_velocity_z")
    )
    joint_position = vector(
        4,
        ("rad", "rad", "m", "m"),
        (-math.pi, -math.pi, 0.0, 0.0),
        (math.pi, math.pi, 10.0, 10.0),
        "encoders: leg angles Q1, Q2 from the downward vertical; leg lengths L1, L2 hip to sole",
        elements=ACTUATOR_NAMES,
    )
    joint_velocity = vector(
        4,
        ("rad/s", "rad/s", "m/s", "m/s"),
        (-100.0, -100.0, -50.0, -50.0),
        (100.0, 100.0, 50.0, 50.0),
        "joint rates Q1d, Q2d, L1d, L2d",
        elements=tuple(f"{n}d" for n in ACTUATOR_NAMES),
    )
    contacts = flags(
        (2, 2),
        "contact switches [foot 1|2, heel|toe]",
        elements=("contact_1_heel", "contact_1_toe", "contact_2_heel", "contact_2_toe"),
    )
    fluid_velocity = vector(
        3,
        "m/s",
        -50.0,
        50.0,
        "fluid velocity relative to the trunk (Fig 11 sensor), world axes",
        elements=("fluid_velocity_x", "fluid_velocity_y", "fluid_velocity_z"),
    )
    upstream_time = scalar(
        "s",
        -1.0,
        MAX_TIME_S,
        "upstream flow sensor (beyond the prototype): when its newest sample was measured (-1: none yet)",
    )
    upstream_velocity = scalar(
        "m/s", -50.0, 50.0, "upstream flow sensor: the world flow along x its newest sample read"
    )
    pitch = scalar(
        "rad", -math.pi, math.pi, "trunk IMU pitch about +y (positive: top forward); 0 + noise on the boom"
    )
    pitch_rate = scalar("rad/s", -100.0, 100.0, "trunk gyro pitch rate about +y")
    ankle_angle = vector(
        2,
        "rad",
        -math.pi,
        math.pi,
        "ankle encoders (free mount; 0 + noise on the boom): positive lifts the toe relative to the leg",
        elements=("ankle1", "ankle2"),
    )
    ankle_velocity = vector(
        2, "rad/s", -100.0, 100.0, "ankle encoder rates (free mount)", elements=("ankle1d", "ankle2d")
    )
    foot_force = vector(
        (2, 2),
        "N",
        -1.0e4,
        1.0e4,
        "load cells under each sole [foot 1|2, heel|toe]: normal force (the measured centre of pressure)",
        elements=("load_1_heel", "load_1_toe", "load_2_heel", "load_2_toe"),
    )
    # ---- end of the table

    @property
    def leg_angle(self) -> FloatArray:
        return self.joint_position[0:2]

    @property
    def leg_length(self) -> FloatArray:
        return self.joint_position[2:4]


#: the readings' layout table (the fields of :class:`Readings`, in order)
READINGS_LAYOUT: Layout = table(Readings, "readings")

__all__ = ["MAX_TIME_S", "READINGS_LAYOUT", "BoolArray", "FloatArray", "Readings"]
