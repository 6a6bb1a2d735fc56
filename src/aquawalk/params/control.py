"""Parameters of the closed-loop controller (Fig 6) and of the experiments' outcome criteria."""

from __future__ import annotations

from ..errors import ParameterError
from .base import Section, section, spec

#: the twin's physics step, s: the controller period must be a whole number of them
PHYSICS_STEP_S = 0.001


@section
class ControlParams(Section):
    """The walking controller on the twin, and the paper's hardware gains for reference.

    Valve command per actuator j (Fig 6, see :mod:`aquawalk.control.pi`)::

        u = kp e + ki int(e) + velocity_feedforward * v_ref / v_max + compensation_gain * F_id / (P_s A)

    With the twin's linearized valve, ``F = P_s A (u - v / v_max)``, the last two terms are the
    exact inverse of the actuator for the inverse-dynamics force ``F_id`` at the reference speed:
    ``compensation_gain = 1`` is the model-based value (the paper's ``kp`` of Table 2 plays this
    role on the real valves, in their units). ``paper_*`` keys keep Table 2's hardware values;
    they are not used on the twin, whose valve and units differ.
    """

    SECTION = "control"

    period_s: float = spec(
        0.004, unit="s", doc="controller period (a multiple of the 1 ms physics step)", low=0.001, high=0.05
    )
    mpc_every_period: bool = spec(
        True, doc="solve the MPC every controller period (true) or every mpc.dt (false)"
    )
    compiled: bool = spec(
        True,
        doc="run the controller's per-tick arithmetic as one compiled call (numba; false: the Python "
        "tick, its oracle)",
    )
    kp_hip: float = spec(
        12.0, unit="1/rad", doc="proportional gain of the hip (Q) loops", low=0.0, high=1.0e4
    )
    ki_hip: float = spec(20.0, unit="1/(rad s)", doc="integral gain of the hip loops", low=0.0, high=1.0e5)
    kp_leg: float = spec(
        80.0, unit="1/m", doc="proportional gain of the leg-length (L) loops", low=0.0, high=1.0e5
    )
    ki_leg: float = spec(
        150.0, unit="1/(m s)", doc="integral gain of the leg-length loops", low=0.0, high=1.0e6
    )
    kp_ankle: float = spec(
        20.0, unit="1/rad", doc="free mount: proportional gain of the ankle loops", low=0.0, high=1000.0
    )
    ki_ankle: float = spec(
        40.0, unit="1/(rad s)", doc="free mount: integral gain of the ankle loops", low=0.0, high=10000.0
    )
    kd_pitch: float = spec(
        0.5,
        unit="s/rad",
        doc="free mount: pitch loop, valve command of each stance hip per rad/s of trunk pitch rate",
        low=0.0,
        high=50.0,
    )
    stance_hip_pitch_servo: bool = spec(
        False,
        doc="free mount: stance hips servo the trunk's pitch to 0 (their reference: the leg's measured "
        "angle in the world) instead of holding the leg's planned angle (docs/control.md)",
    )
    hold_untouched_soles: bool = spec(
        False,
        doc="free mount: a stance foot whose contact switches are open (load under "
        "[robot.sensor] contact_threshold) has its ankle servoed to its reference as a swinging "
        "foot's, instead of bounded by its load (docs/control.md)",
    )
    remeasure_stance_feet: bool = spec(
        False,
        doc="in double support the lighter stance foot's target follows where the legs' encoders "
        "put it relative to the other foot (a first-order filter of 0.1 s), not only at its "
        "touch-down: the two legs stop pressing the feet apart (docs/control.md)",
    )
    unload_lifted_feet: bool = spec(
        False,
        doc="a stance foot whose contact switches are all open while the other stance foot shows "
        "one (the robot rocks onto the other foot) is loaded with nothing by the force QP, instead "
        "of at heel and toe as a stance foot that shows no switch yet, and not remeasured "
        "(remeasure_stance_feet) until a switch closes again (docs/control.md)",
    )
    kp_pitch: float = spec(
        0.0,
        unit="1/rad",
        doc="free mount: pitch loop, extra valve command of each stance hip per rad of trunk pitch",
        low=0.0,
        high=500.0,
    )
    dcm_feedback_gain: float = spec(
        0.0,
        unit="1",
        doc="free mount: the centre of pressure asked of the ankles leads the planned Uzmp by this "
        "many times the estimated divergent component's lead over the plan's (0: the planned Uzmp)",
        low=0.0,
        high=10.0,
    )
    plan_pull_time_s: float = spec(
        0.0,
        unit="s",
        doc="strategy capture: the time constant with which the motion plan's CoM position and "
        "velocity are pulled toward the state estimate at every planner sample (0: the plan runs "
        "on its own state; docs/control.md)",
        low=0.0,
        high=100.0,
    )
    encoder_filter_s: float = spec(
        0.01,
        unit="s",
        doc="time constant of a first-order low-pass on the measured joint positions the PIs see "
        "(0: none; 10 ms takes the encoders' noise out of the hips' torque: docs/control.md)",
        low=0.0,
        high=0.1,
    )
    compensation_gain: float = spec(
        1.0,
        doc="dynamic compensation: multiple of F_id / (P_s A) added to the valve command",
        low=0.0,
        high=5.0,
    )
    velocity_feedforward: float = spec(
        1.0, doc="multiple of v_ref / v_max added to the valve command (0: Fig 6 exactly)", low=0.0, high=5.0
    )
    cop_moment_weight: float = spec(
        100.0,
        doc="weight of Eq 16's moment row (centre of pressure at the planner's Uzmp, held inside the "
        "loaded soles) in the force QP, N m against the force rows' N (weight 1): enforced",
        low=0.0,
        high=1.0e4,
    )
    paper_pi_hip: tuple[float, ...] = spec(
        (0.04, 300.0),
        doc="Table 2 PI of Q1, Q2 on the prototype (not used on the twin)",
        length=2,
        low=0.0,
        high=1.0e4,
    )
    paper_pi_leg: tuple[float, ...] = spec(
        (0.05, 150.0),
        doc="Table 2 PI of L1, L2 on the prototype (not used on the twin)",
        length=2,
        low=0.0,
        high=1.0e4,
    )
    paper_kp_hip: float = spec(
        -0.15, doc="Table 2 dynamic-compensation kp of Q1, Q2 (prototype)", low=-10.0, high=10.0
    )
    paper_kp_leg: float = spec(
        -0.1, doc="Table 2 dynamic-compensation kp of L1, L2 (prototype)", low=-10.0, high=10.0
    )

    def check(self) -> None:
        steps = self.period_s / PHYSICS_STEP_S
        if abs(steps - round(steps)) > 1e-9:
            raise ParameterError(
                "control.period_s",
                self.period_s,
                f"must be a whole number of {PHYSICS_STEP_S:g} s physics steps (0.001, 0.002, ...)",
            )


@section
class OutcomeParams(Section):
    """When a run has failed (``fell``) and when a push is recovered (documented thresholds)."""

    SECTION = "outcome"

    sink_m: float = spec(
        0.1, unit="m", doc="fell: trunk more than this below body.com_height", low=0.001, high=10.0
    )
    slip_m: float = spec(0.02, unit="m", doc="fell: a stance foot slid more than this", low=1.0e-4, high=10.0)
    saturation_s: float = spec(
        0.5,
        unit="s",
        doc="fell: an actuator at its force limit this long without a break",
        low=0.001,
        high=600.0,
    )
    recovered_speed_mps: float = spec(
        0.01, unit="m/s", doc="recovered: CoM speed under this", low=1.0e-4, high=10.0
    )
    recovered_uzmp_error_m: float = spec(
        0.02, unit="m", doc="recovered: |Uzmp - reference| under this", low=1.0e-4, high=10.0
    )
    recovered_hold_s: float = spec(
        0.5, unit="s", doc="recovered: both conditions held this long", low=0.0, high=600.0
    )
    pitch_limit_rad: float = spec(
        0.5,
        unit="rad",
        doc="fell (tipped): the trunk's pitch, or the whole robot's lean over its soles, past this",
        low=0.05,
        high=1.5,
    )
    foot_roll_rad: float = spec(
        0.15,
        unit="rad",
        doc="fell (foot_rolled): a loaded sole tilted more than this for longer than foot_roll_s",
        low=0.01,
        high=1.0,
    )
    foot_roll_s: float = spec(
        0.2,
        unit="s",
        doc="fell (foot_rolled): how long a loaded sole may stay tilted past foot_roll_rad",
        low=0.0,
        high=5.0,
        low_open=True,
    )
