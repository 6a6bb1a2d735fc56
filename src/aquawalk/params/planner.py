"""Parameters of the walking pattern generators (MPC on the linearized Uzmp, preview control)."""

from __future__ import annotations

from ..errors import ParameterError
from .base import Section, section, spec

#: the longest MPC horizon, samples (:class:`MpcParams`)
MAX_HORIZON = 500


@section
class MpcParams(Section):
    """Model predictive control of the linearized Uzmp (Eq 9-12), jerk input.

    ``dt`` is the MPC sample time. The paper gives the horizons (Np 90, Nc 20) but not dt; the
    default 0.05 s, the weights and the terminal term are chosen in ``docs/planner.md`` so that
    the closed loop is stable (spectral radius < 1, checked when a planner is built).
    """

    SECTION = "mpc"

    dt: float = spec(0.05, unit="s", doc="MPC sample time", low=0.005, high=0.2)
    #: at most :data:`MAX_HORIZON` samples: building an MPC costs about Np^2 Nc, and a
    #: parameter check builds seven (``params --check`` takes about a second at 500 / 500,
    #: six at 1000 / 1000)
    prediction_horizon: int = spec(90, doc="Np, samples predicted", low=2, high=MAX_HORIZON)
    control_horizon: int = spec(20, doc="Nc, free input samples (held after); <= Np", low=1, high=MAX_HORIZON)
    linearization_speed: float = spec(
        0.02,
        unit="m/s",
        doc="|xdot|_0, the speed the quadratic damping is linearized about (Eq 9)",
        low=0.0,
        high=5.0,
    )
    q_uzmp: float = spec(
        1.0, unit="1/m^2", doc="weight on the Uzmp error at each predicted sample", low=0.0, high=1.0e6
    )
    r_jerk: float = spec(
        1e-5, unit="s^6/m^2", doc="weight on the jerk at each sample of the horizon", low=1.0e-12, high=1000.0
    )
    terminal_weight: float = spec(
        100.0,
        unit="1/m^2",
        doc="weight on the divergent component x + xdot/|s_stable| minus the reference at the horizon end",
        low=0.0,
        high=1.0e8,
    )

    def check(self) -> None:
        if self.control_horizon > self.prediction_horizon:
            raise ParameterError(
                "mpc.control_horizon",
                self.control_horizon,
                f"must be <= mpc.prediction_horizon ({self.prediction_horizon})",
            )
        if self.q_uzmp == 0.0 and self.terminal_weight == 0.0:
            raise ParameterError("mpc.q_uzmp", self.q_uzmp, "must be > 0 when mpc.terminal_weight is 0")


@section
class PreviewParams(Section):
    """Kajita et al. (2003) preview control, with the underwater output matrix (Eq 12)."""

    SECTION = "preview"

    dt: float = spec(0.01, unit="s", doc="preview-control sample time", low=0.001, high=0.2)
    preview_steps: int = spec(160, doc="samples of future reference used", low=1, high=5000)
    q_error: float = spec(1.0, doc="weight on the integral of the Uzmp error", low=1.0e-9, high=1.0e9)
    q_state: tuple[float, ...] = spec(
        (0.0, 0.0, 0.0), doc="weights on the state increments [x, xdot, xddot]", length=3, low=0.0, high=1.0e9
    )
    r: float = spec(1e-6, doc="weight on the jerk increment", low=1.0e-15, high=1.0e6)


@section
class GaitParams(Section):
    """The footstep plan of a planar biped walking along +x (feet side by side at the start).

    Foot positions are the centres of the soles; a foot in contact supports the Uzmp over
    ``[centre - foot_length/2, centre + foot_length/2]``. The first step moves a foot by one
    ``step_length`` ahead of the other, the following ones by two, the last brings the trailing
    foot alongside: ``n_steps`` swings cover ``(n_steps - 1) step_length``.
    """

    SECTION = "gait"

    step_length: float = spec(0.07, unit="m", doc="distance between successive footholds", low=0.0, high=0.4)
    single_support_s: float = spec(
        2.5, unit="s", doc="duration of a swing (single support)", low=0.05, high=20.0
    )
    double_support_s: float = spec(
        1.0, unit="s", doc="duration of a double support, the Uzmp moves foot to foot", low=0.05, high=20.0
    )
    n_steps: int = spec(8, doc="number of swings (the last one closes the feet)", low=1, high=1000)
    swing_height: float = spec(0.04, unit="m", doc="peak height of the swing foot", low=0.0, high=0.3)
    foot_length: float = spec(0.1, unit="m", doc="sole length, heel to toe", low=0.01, high=0.5)
    settle_s: float = spec(
        1.5, unit="s", doc="standing time before the first and after the last step", low=0.0, high=60.0
    )


@section
class ReactionParams(Section):
    """The reaction step (Eq 13-14) from the fluid velocity measured at the trunk."""

    SECTION = "reaction"

    threshold_mps: float = spec(
        0.05, unit="m/s", doc="|v| above this starts a disturbance", low=0.001, high=5.0
    )
    window_s: float = spec(
        0.5,
        unit="s",
        doc="the signed extreme of v over this first part of a disturbance is used",
        low=0.01,
        high=10.0,
    )
    rearm_s: float = spec(
        0.5,
        unit="s",
        doc="|v| must stay under the threshold this long before a new disturbance",
        low=0.0,
        high=60.0,
    )
    swing_s: float = spec(1.0, unit="s", doc="duration of the reaction step's swing", low=0.05, high=10.0)
    max_step_m: float = spec(
        0.3, unit="m", doc="longest reaction step from the stance foot", low=0.01, high=1.0
    )


@section
class FootstepParams(Section):
    """The footstep MPC (strategies ``footstep-mpc``, ``upstream``, ``oracle``; beyond the paper).

    Two free footholds in the horizon (Herdt et al. 2010): the step timing is fixed by these
    durations, the positions are the MPC's; see ``docs/planner.md``.
    """

    SECTION = "footstep"

    swing_s: float = spec(1.0, unit="s", doc="duration of a step's swing", low=0.2, high=10.0)
    double_support_s: float = spec(
        0.5, unit="s", doc="double support between the two planned steps", low=0.05, high=10.0
    )
    prep_s: float = spec(
        0.1, unit="s", doc="shortest time from the decision to step to the lift-off", low=0.0, high=2.0
    )
    max_step_m: float = spec(
        0.3, unit="m", doc="longest step from the stance foot (step reach)", low=0.01, high=1.0
    )
    max_foot_speed_mps: float = spec(
        0.4,
        unit="m/s",
        doc="peak speed of the swing foot (step time: a step of l over swing_s peaks at 1.875 l / swing_s)",
        low=0.01,
        high=5.0,
    )
    reach_m: float = spec(
        0.4,
        unit="m",
        doc="largest horizontal distance from the CoM to a stance ankle (leg reach)",
        low=0.05,
        high=1.0,
    )
    support_margin_m: float = spec(
        0.01, unit="m", doc="the Uzmp is kept this far inside each sole's edges", low=0.0, high=0.04
    )
    step_weight: float = spec(
        1.0,
        unit="1/m^2",
        doc="cost of moving a foot (keeps steps to what the constraints ask)",
        low=1e-6,
        high=1e6,
    )
    soft_weight: float = spec(
        1e4,
        doc="cost of a support or reach violation relative to the largest entry of the MPC's Hessian",
        low=1.0,
        high=1e9,
    )
    retarget_fraction: float = spec(
        0.5, doc="a committed foothold is re-optimized until this fraction of its swing", low=0.0, high=0.9
    )
    commit_m: float = spec(
        0.02, unit="m", doc="a planned foothold this far from the foot is stepped to", low=0.001, high=0.2
    )
    capture_forecast: str = spec(
        "held",
        doc="strategy capture: the flow over its MPC's horizon, held (the on-board sensor's, now) or "
        "upstream (the upstream sensor's readings advected to the robot, [sensor.upstream])",
        choices=("held", "upstream"),
    )
    capture_steps: int = spec(
        1,
        doc="strategy capture: steps of a reaction, 1 (the downstream foot only) or 2 (the upstream "
        "foot may follow, past it)",
        low=1,
        high=2,
    )
    capture_trigger: str = spec(
        "proposed",
        doc="strategy capture: a step starts where its MPC proposes one (proposed) or only where no "
        "plan without a step keeps the Uzmp in the support, the CoM within reach and the slip limit "
        "(needed: the ankles alone cannot hold it)",
        choices=("proposed", "needed"),
    )
    capture_freeze: str = spec(
        "commit",
        doc="strategy capture: a step's foothold is frozen when the step is committed, prep_s before "
        "its lift-off (commit), or re-optimized every period until the foot lifts (lift-off); "
        "never moved in flight either way",
        choices=("commit", "lift-off"),
    )
