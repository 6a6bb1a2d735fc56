"""What the controller tells about itself each period: :class:`Telemetry`, its layout table.

The controller's references and internal quantities, one scalar field each, in SI units: the
run log's reference columns (``docs/logs.md``) are these fields in this order. A remote
controller that does not send them leaves them NaN (:attr:`LoopController.references_known`).
"""

from __future__ import annotations

from .layout import Layout, scalar
from .message import Message, table

_BIG = 1.0e9


def _ref(unit: str, doc: str) -> object:
    return scalar(unit, -_BIG, _BIG, doc)


class Telemetry(Message):
    """The controller's references and estimates of one period (the run log's reference columns)."""

    __slots__ = ()

    com_ref_x = _ref("m", "centre-of-mass reference x (the MPC's plan, Eq 10-11)")
    com_ref_xd = _ref("m/s", "centre-of-mass reference velocity")
    com_ref_xdd = _ref("m/s^2", "centre-of-mass reference acceleration")
    uzmp_plan = _ref("m", "the planner's Uzmp of the planned motion (Eq 9 output)")
    uzmp_ref = _ref("m", "Uzmp reference: the footstep plan's plus the reaction offset, in the support")
    uzmp_aux_offset = _ref("m", "the reaction's Uzmp offset (Eq 14) or the strategy's")
    support_lower = _ref("m", "planned support region, rear edge")
    support_upper = _ref("m", "planned support region, front edge")
    Q1_ref = _ref("rad", "hip 1 angle reference (inverse kinematics)")
    Q2_ref = _ref("rad", "hip 2 angle reference")
    L1_ref = _ref("m", "leg 1 length reference")
    L2_ref = _ref("m", "leg 2 length reference")
    foot_1_ref_x = _ref("m", "foot 1 sole-centre reference x")
    foot_1_ref_z = _ref("m", "foot 1 sole reference z")
    foot_2_ref_x = _ref("m", "foot 2 sole-centre reference x")
    foot_2_ref_z = _ref("m", "foot 2 sole reference z")
    force_id_Q1 = _ref("N", "hip 1 cylinder force from the inverse dynamics (Eq 15)")
    force_id_Q2 = _ref("N", "hip 2 cylinder force from the inverse dynamics")
    force_id_L1 = _ref("N", "leg 1 cylinder force from the inverse dynamics")
    force_id_L2 = _ref("N", "leg 2 cylinder force from the inverse dynamics")
    foot_1_stance = _ref("1", "foot 1 is a stance foot (1) or swings (0): the walking state machine")
    foot_2_stance = _ref("1", "foot 2 is a stance foot (1) or swings (0)")
    wrench_error_x = _ref("N", "the sole wrenches' shortfall along x (Eq 16-18 QP: achieved - asked)")
    wrench_error_z = _ref("N", "the sole wrenches' shortfall along z")
    fluid_world_est_x = _ref(
        "m/s", "the sensed flow in the world along x (the sensor plus the trunk's velocity)"
    )
    cop_target = _ref(
        "m", "the centre of pressure asked of the soles (the planner's Uzmp, in the loaded soles)"
    )
    pitch_residual = _ref("N m", "Eq 15's pitch row the sole wrenches leave (free mount; 0 on the boom)")
    ankle1_ref = _ref("rad", "ankle 1 angle reference (free mount)")
    ankle2_ref = _ref("rad", "ankle 2 angle reference (free mount)")
    com_x_est = _ref("m", "the centre of mass x estimated from the sensors (aquawalk.balance.estimator)")
    dcm_x_est = _ref("m", "its divergent component x + x'/lambda (the in-water pendulum's capture point)")
    fluid_force_x_est = _ref(
        "N", "the water's force on the whole robot along x, estimated from the flow sensor"
    )
    fluid_force_x_obs = _ref(
        "N", "the same from the momentum observer (the load cells and the IMU, no flow sensor)"
    )


#: the telemetry's layout table
TELEMETRY_LAYOUT: Layout = table(Telemetry, "telemetry")
#: the run log's reference columns: the telemetry's fields in order
REFERENCE_COLUMNS: tuple[str, ...] = TELEMETRY_LAYOUT.names

__all__ = ["REFERENCE_COLUMNS", "TELEMETRY_LAYOUT", "Telemetry"]
