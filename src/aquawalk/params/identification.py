"""Parameters of hydrodynamic identification (paper section 2.5.1-2.5.2, Eq 19-23, Table 1).

``[identification]`` holds, in one place:

* the hip's volume and box for Table 1's geometric cross-check (``[identification.hip]``); the
  hip's mass and measured added mass come from ``[body]``, the legs and axes are the twin's
  (``[robot.leg]``, ``[robot.boom]``);
* the free-decay rig of Fig 14 (``[identification.rig]``) and the towing sweep
  (``[identification.towing]``) simulated by ``aquawalk identify rig``.

The rig's defaults reproduce Fig 15 (zeta = 0.0339, omega_d = 4.36 rad/s with K = 120 N/m);
the arithmetic, and where the paper's numbers disagree, is in ``docs/identification.md``.
"""

from __future__ import annotations

from .base import Section, section, spec


@section
class HipGeometryParams(Section):
    """The hip (trunk) as a box for the geometric C_m estimate; mass and m' are ``[body]``'s."""

    SECTION = "identification.hip"

    volume: float = spec(
        4.2 / (1.89 * 1000.0),
        unit="m^3",
        doc="displaced volume V of the hip; default 4.2/(1.89*1000): the paper's m' and C_m (Eq 19)",
        low=1.0e-6,
        high=10.0,
    )
    box_length_x: float = spec(
        0.065,
        unit="m",
        doc="box side along the walking direction x (the direction of motion)",
        low=0.001,
        high=10.0,
    )
    box_width_y: float = spec(
        0.222, unit="m", doc="box side along y (the robot's width, 22.2 cm)", low=0.001, high=10.0
    )
    box_height_z: float = spec(0.16, unit="m", doc="box side along z (vertical)", low=0.001, high=10.0)


@section
class RigParams(Section):
    """The free-decay rig of Fig 14: scale model plus a weight on a vertical spring, in water."""

    SECTION = "identification.rig"

    spring_stiffness: float = spec(120.0, unit="N/m", doc="spring stiffness K", low=0.01, high=1.0e6)
    mass: float = spec(
        4.2, unit="kg", doc="m of Eq 23: scale model (3.7 kg) plus the 0.5 kg weight", low=0.01, high=1.0e4
    )
    volume: float = spec(
        1.111e-3, unit="m^3", doc="displaced volume V of the model and weight", low=1.0e-6, high=10.0
    )
    added_mass_coefficient: float = spec(
        1.89, doc="true C_m of the model (Fig 16's mean); m' = C_m rho V (Eq 19)", low=0.0, high=10.0
    )
    damping_ratio: float = spec(
        0.0339,
        doc="true damping ratio zeta (Fig 15), as linear damping 2 zeta sqrt(K (m+m'))",
        low=0.0,
        high=0.9,
    )
    quadratic_damping: float = spec(
        0.0,
        unit="N s^2/m^2",
        doc="extra quadratic damping on the model (0: a pure exponential decay)",
        low=0.0,
        high=1.0e5,
    )
    initial_displacement: float = spec(
        0.03, unit="m", doc="mean release displacement from equilibrium", low=1.0e-4, high=0.5
    )
    duration: float = spec(15.0, unit="s", doc="recorded length of one trial", low=1.0, high=600.0)
    sample_rate: float = spec(100.0, unit="Hz", doc="linear-encoder sample rate", low=5.0, high=10000.0)
    noise_std: float = spec(2e-4, unit="m", doc="encoder noise standard deviation", low=0.0, high=0.1)
    timestep: float = spec(1e-3, unit="s", doc="MuJoCo time step", low=1e-5, high=0.01)


@section
class TowingParams(Section):
    """A towing sweep of the hip in the simulator (the role of Fig 18's CFD series).

    The true damping is ``[body]``'s ``linear_damping`` and ``quadratic_damping``.
    """

    SECTION = "identification.towing"

    max_speed: float = spec(
        0.5, unit="m/s", doc="largest towing speed (both signs are run)", low=0.01, high=5.0
    )
    speeds: int = spec(10, doc="number of towing speeds per sign", low=2, high=200)
    settle_time: float = spec(1.0, unit="s", doc="time before the force is averaged", low=0.0, high=60.0)
    average_time: float = spec(1.0, unit="s", doc="averaging window of the force", low=0.01, high=60.0)
    force_noise_std: float = spec(0.5, unit="N", doc="force-sensor noise per sample", low=0.0, high=100.0)
    servo_gain: float = spec(
        2000.0, unit="N s/m", doc="gain of the velocity servo that tows the body", low=1.0, high=1.0e6
    )


@section
class IdentificationParams(Section):
    """Bodies for Table 1, the free-decay rig and the towing sweep."""

    SECTION = "identification"

    hip: HipGeometryParams = spec(HipGeometryParams(), doc="the hip's volume and box")
    rig: RigParams = spec(RigParams(), doc="the free-decay rig of Fig 14")
    towing: TowingParams = spec(TowingParams(), doc="the towing sweep")
