"""Thrusters on the trunk (beyond the paper: its Section 5's future work) and their use.

``[robot.thrusters]`` describes the hardware, one entry per thruster in each list (the lists
are the columns of a table of thrusters and must have the same length). ``[thrust]`` switches
their use on or off and sets how the planner spends them. Off by default: the paper's robot has
no thrusters, and with ``enabled = false`` nothing of this changes a run.

Defaults: one thruster along x (pointing forward) and one along z (pointing down: its stronger
forward thrust presses the feet onto the ground, which is what raises the friction limit of
Eq 24, and a reverse command lifts), both at the trunk's centre of mass, with the
figures of a common class of small ROV thrusters (a 3-blade propeller of about 76 mm in a duct,
brushless motor, 12 V): about 36 N forward and 29 N reverse, a first-order response of about
0.15 s, and an electrical power ``P = k |T|^1.5`` with ``k = 0.93 W/N^1.5`` (about 205 W at 36
N). The exponent 1.5 is momentum theory's ``P = T^1.5 / (eta sqrt(2 rho A))``; ``k`` puts the
overall efficiency ``eta`` at about 0.36 for a 76 mm disc in water. These are class figures for a
typical thruster, not the data sheet of any product; put your own thruster's curve here.
"""

from __future__ import annotations

from ..errors import ParameterError
from .base import Section, section, spec

_FIELDS = (
    "position_x",
    "position_z",
    "direction",
    "max_forward_n",
    "max_reverse_n",
    "time_constant_s",
    "power_coefficient",
)

#: most thrusters a robot may declare
MAX_THRUSTERS = 16


@section
class ThrustersParams(Section):
    """The thrusters on the trunk: entry ``i`` of every list is thruster ``i``.

    Positions are relative to the trunk's centre of mass in the trunk's frame (x forward, z up;
    on the boom the trunk does not pitch, so these are world axes). ``direction`` is the angle
    of the thrust line in the sagittal plane from +x towards +z (0: forward, 90: up, -90: down);
    a positive command pushes the trunk along it, a negative one against it (reverse thrust).
    """

    SECTION = "robot.thrusters"

    position_x: tuple[float, ...] = spec(
        (0.0, 0.0), unit="m", doc="thruster position ahead of the trunk's centre of mass", low=-1.0, high=1.0
    )
    position_z: tuple[float, ...] = spec(
        (0.0, 0.0), unit="m", doc="thruster position above the trunk's centre of mass", low=-1.0, high=1.0
    )
    direction: tuple[float, ...] = spec(
        (0.0, -90.0),
        unit="deg",
        doc="thrust direction from +x towards +z (-90: down)",
        low=-180.0,
        high=180.0,
    )
    max_forward_n: tuple[float, ...] = spec(
        (36.0, 36.0), unit="N", doc="largest forward thrust", low=0.0, low_open=True, high=1000.0
    )
    max_reverse_n: tuple[float, ...] = spec(
        (29.0, 29.0), unit="N", doc="largest reverse thrust (a magnitude)", low=0.0, high=1000.0
    )
    time_constant_s: tuple[float, ...] = spec(
        (0.15, 0.15), unit="s", doc="first-order time constant of the thrust response", low=0.005, high=5.0
    )
    power_coefficient: tuple[float, ...] = spec(
        (0.93, 0.93),
        unit="W/N^1.5",
        doc="electrical power k |T|^power_exponent at thrust T",
        low=0.0,
        high=100.0,
    )
    power_exponent: float = spec(
        1.5, doc="exponent of the power curve (momentum theory: 1.5)", low=1.0, high=3.0
    )

    def check(self) -> None:
        n = len(self.position_x)
        if not 1 <= n <= MAX_THRUSTERS:
            raise ParameterError(
                "robot.thrusters.position_x",
                list(self.position_x),
                f"must list 1 to {MAX_THRUSTERS} thrusters",
            )
        for name in _FIELDS[1:]:
            value = getattr(self, name)
            if len(value) != n:
                raise ParameterError(
                    f"robot.thrusters.{name}",
                    list(value),
                    f"must list {n} values, one per thruster (as robot.thrusters.position_x)",
                )

    @property
    def count(self) -> int:
        return len(self.position_x)


@section
class ThrustParams(Section):
    """Whether and how the controller uses the thrusters of ``[robot.thrusters]``."""

    SECTION = "thrust"

    enabled: bool = spec(False, doc="use the thrusters (the paper's robot has none: off)")
    energy_weight: float = spec(
        1e-3,
        unit="1/(W s)",
        doc="MPC cost on the thrusters' electrical power, per W at each sample (scaled by mpc.dt)",
        low=0.0,
        high=1e3,
    )
    max_rate_n_per_s: float = spec(
        200.0,
        unit="N/s",
        doc="largest change of each planned thrust component per second",
        low=1.0,
        high=1e5,
    )
    plan_drag_compensated: bool = spec(
        True,
        doc="the planner's Uzmp leaves the drag out (the thrust takes it over; boom mount only: on the "
        "free mount the plan keeps the drag); false: Eq 9 with the drag",
    )
    friction_margin: float = spec(
        0.8,
        doc="share of the friction cone mu (m g lambda - T_z) the plan may use (slip constraint)",
        low=0.05,
        high=1.0,
    )
