"""The controller tick's named records: its constants, its state and one period's inputs.

The compiled tick (:mod:`aquawalk.control.tick`) reads and writes these by field name; the
controller (:mod:`aquawalk.control.controller`) fills the constants once from the parameters it
believes and its own MuJoCo model's names. Arrays sized "per actuator" hold the four cylinders
(``Q1, Q2, L1, L2``) and, on the free mount, the two ankles (:data:`MAX_ACTUATORS`); "per
foot" arrays hold foot 1 then foot 2, and "per point" arrays heel 1, toe 1, heel 2, toe 2.
"""

from __future__ import annotations

from ..bundles import BundleKind
from ..records import f8, i8, record_type

#: the most actuators a leg set has here (four cylinders and two ankles)
MAX_ACTUATORS = 6
_A = MAX_ACTUATORS

#: constants of the tick (SI units)
TICK_CONSTANTS = record_type(
    (
        f8("period", doc="controller period, s"),
        f8("com_height", doc="the CoM's height reference, m"),
        f8("hip_z", doc="hip height above the CoM, m"),
        f8("ankle_offset", doc="sole centre ahead of the ankle, m"),
        f8("heel", doc="heel behind the ankle, m"),
        f8("toe", doc="toe ahead of the ankle, m"),
        f8("swing_height", doc="the gait's swing height, m"),
        f8("hip_arm", doc="hip cylinder lever arm r, m"),
        f8("alpha_encoder", doc="encoders' low-pass gain while standing"),
        f8("kd_pitch", doc="pitch loop rate gain, 1/(rad/s)"),
        f8("kp_pitch", doc="pitch loop gain, 1/rad"),
        f8("min_length", doc="leg length range, m"),
        f8("max_length"),
        f8("max_angle", doc="hip angle range, rad"),
        f8("mu", doc="friction coefficient of the soles"),
        f8("force_weight", doc="the sole QP's weight of the force rows"),
        f8("moment_weight", doc="the sole QP's weight of the moment row"),
        f8("u_limit", doc="valve command bound"),
        f8("light_share", doc="a stance foot planned to carry less than this share is light"),
        f8("light_leak", doc="hip integrator leak of a light stance foot, 1/s"),
        f8("sole_margin", doc="share of a sole the ankle may use for its centre of pressure"),
        f8("max_wrench", doc="bound of every sole wrench variable, N or N m"),
        f8("plan_dt", doc="the planner's sample time, s"),
        f8("dcm_gain", doc="the centre of pressure's lead per lead of the estimated DCM over the plan's"),
        f8("dcm_rate", doc="the whole robot's still-water pendulum rate (the DCM's), 1/s"),
        f8("grid_dt", doc="the gait grids' sample time, s"),
        f8("replan_s", doc="how often the MPC is solved, s"),
        f8("gain_const", doc="the MPC's constant jerk term, m/s^3"),
        f8(
            "alpha_sensor",
            doc="the fluid sensor's low-pass gain over one period (the trunk velocity's alike)",
        ),
        i8("free", doc="1 on the free mount"),
        i8("pitch_servo", doc="1: a stance hip servos the trunk upright"),
        i8("hold_untouched", doc="1: an untouched stance foot's ankle servos to its reference"),
        f8("contact_threshold", doc="a contact switch closes above this force, N"),
        f8(
            "remeasure_gain",
            doc="0, or the filter gain a period with which the lighter of two stance feet's target "
            "follows its measured place",
        ),
        i8("unload_lifted", doc="1: a stance foot lifted off while the other touches is not loaded"),
        i8("clip", doc="1: the Uzmp reference is held inside the planned support"),
        i8("plan_in_tick", doc="1: the paper's MPC sample runs in the tick (the default strategy)"),
        i8("n_act", doc="actuators (4 or 6)"),
        i8("dof_x", doc="qpos/qvel address of the trunk's x slide (the controller's model)"),
        i8("dof_z"),
        i8("dof_pitch", doc="of the trunk's pitch (-1: none)"),
        i8("dof_q", 2, "of Q1, Q2"),
        i8("dof_l", 2, "of L1, L2"),
        i8("dof_ankle", 2, "of ankle1, ankle2 (-1: none)"),
        i8("actuated", _A, "the joint each actuator drives (its qvel address)"),
        i8("sites", 4, "site ids of heel 1, toe 1, heel 2, toe 2"),
        f8("kp", _A, "proportional gains"),
        f8("ki", _A, "integral gains"),
        f8("kc", _A, "dynamic compensation gains, 1/N"),
        f8("kv", _A, "reference-velocity feed-forward gains"),
        f8("max_force", _A, "actuator force (torque) limits, N (N m)"),
        f8("max_speed", _A, "actuator speed limits, m/s (rad/s)"),
    )
)

#: the tick's state, kept from one period to the next (and what it computed, for the next stage)
TICK_STATE = record_type(
    (
        f8("touched", 2, "the foot touched down in this stance (1)"),
        f8("descent", 2, "late touch-down: extra descent, m"),
        f8("lift", 2, "boom mount: ankle lift putting the lowest sole point at the planned height, m"),
        f8("was_stance", 2, "the foot was a stance foot last period (1)"),
        f8("landing", 2, "landing correction: where the foot landed relative to the other, m"),
        f8("foot_load", 2, "normal load the sole QP gave each foot last period, N"),
        f8("q_meas_init", doc="1 once the encoders' filter has its first sample"),
        f8("seg_t0", doc="the CoM's jerk segment: its start, s"),
        f8("seg_jerk", doc="its jerk, m/s^3"),
        f8("next_plan_t", doc="the next planning time, s"),
        f8("seg_state", 3, "the CoM state (x, xd, xdd) at the segment's start"),
        f8("plan_state", 3, "the planner's state (x, xd, xdd) at the next planning time"),
        f8("q_meas", _A, "filtered encoders"),
        f8("integral", _A, "PI integrators"),
        f8("leak", _A, "integrator leak rates, 1/s"),
        f8("q_ref", _A, "joint references"),
        f8("qd_ref", _A, "joint rate references"),
        f8("v_cyl", _A, "actuator speed references, m/s (rad/s)"),
        f8("force", _A, "actuator forces from the inverse dynamics (Eq 15), N (N m)"),
        f8("active", 4, "heel and toe points loaded by the sole QP (1)"),
        f8("feet_on", 2, "feet loaded (1)"),
        f8("ankles", 4, "ankle points x1, z1, x2, z2 of the reference pose, m"),
        f8("extent", 4, "loaded sole extents from the ankle (rear 1, front 1, rear 2, front 2), m"),
        f8("wrench", 3, "ground wrench asked for: F_x, F_z (N), M_y about the CoM (N m)"),
        f8("error", 6, "what went wrong (code, leg, dx, dz, value)"),
        f8("v_trunk_lp", 2, "the trunk velocity (x, z) through the fluid sensor's low-pass, m/s"),
    )
)

#: one period's inputs from the controller's Python side
TICK_INPUT = record_type(
    (
        f8("t", doc="time of the readings, s"),
        i8("k", doc="the feet grid's index of t"),
        i8("k_ref", doc="the reference grid's index of t"),
        f8("offset", doc="the strategy's Uzmp reference offset, m"),
        f8("cp", 3, "the planner's output row (the planned Uzmp's C)"),
        f8("cp_offset", doc="the planner's output offset, m"),
        f8("fluid_share", doc="the planned Uzmp's share of the fluid, m"),
        i8("plan", doc="1: the paper's MPC sample is due in this tick"),
        f8("shift", doc="the MPC sample's reference shift, m"),
        f8("thrust", 3, "thrust on the trunk (world x, y, z), an external force of Eq 15, N"),
        i8("qp_exitflag", doc="the sole QP's exit flag (daqp)"),
    )
)

#: everything the tick's kernels work on (see :mod:`aquawalk.control.tick`)
TICK_BUNDLE = BundleKind(
    "TickBundle",
    (
        "consts", "state", "inp", "feet", "trunk", "readings", "telemetry", "command",
        # the gait grids: the reference grid's Uzmp, standing shift and flag; the feet grid's plan
        "uzmp_ref", "shift", "standing", "lower", "upper", "contact",
        "foot_x", "foot_z", "foot_vx", "foot_vz", "foot_ax", "foot_az",
        # the MPC's window and gains
        "window", "lower_w", "upper_w", "gain_ref", "gain_state",
        # the controller's own MuJoCo model (its inverse dynamics and its water)
        "qpos", "qvel", "qacc", "qfrc_inverse", "xpos", "site_xpos", "cdof", "subtree_com",
        "moment_rowadr", "moment_rownnz", "moment_colind", "actuator_moment", "water",
        # the sole QP (Eq 16-18)
        "qp_h", "qp_f", "qp_a", "qp_bu", "qp_bl", "qp_g", "qp_h0", "qp_x",
    ),
    __name__,
)  # fmt: skip

__all__ = ["MAX_ACTUATORS", "TICK_BUNDLE", "TICK_CONSTANTS", "TICK_INPUT", "TICK_STATE"]
