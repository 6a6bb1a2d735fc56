"""One case of a sweep: its inputs and its stable ``case_id``.

``case_id`` is the first 16 hex digits of the SHA-256 of the case's inputs written as
canonical JSON (sorted keys, floats by ``repr``), so the same inputs give the same id on every
run and every machine. The inputs include the scenario name and a digest of the full parameter
set: changing the robot's constants changes every id. An input added after sweeps were stored
(:data:`LATER_INPUTS`) is left out of the hash while it has its default value, so that the cases
of those sweeps keep their ids (and resume).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from typing import Any

#: Input columns of a case, in table order (``case_id`` comes first in the stored rows).
INPUT_COLUMNS: tuple[str, ...] = (
    "scenario",
    "peak_velocity_mps",
    "duration_s",
    "added_mass_scale",
    "damping_scale",
    "buoyancy_scale",
    "reaction",
    "mount",
    "planner_model",
    "seed",
    "duration_after_s",
    "params_digest",
    "strategy",
    "walk_speed_mps",
    "thrust",
    "current_heading_deg",
)

#: Inputs added after sweeps were stored, with their default: hashed only when not the default.
LATER_INPUTS: dict[str, Any] = {"current_heading_deg": 0.0}


@dataclasses.dataclass(frozen=True)
class Case:
    """One push on one believed model: the inputs a scenario function receives.

    ``peak_velocity_mps`` is the signed peak fluid velocity along x (negative: water along -x),
    ``duration_s`` the length of the push, the three ``*_scale`` the controller's believed
    parameter over the true one, ``reaction`` whether the reaction step (Eq 14) is on,
    ``seed`` the sensor-noise seed, ``duration_after_s`` the time simulated after the push and
    ``strategy`` the balance strategy (:mod:`aquawalk.control.strategies`).
    """

    scenario: str
    peak_velocity_mps: float
    duration_s: float
    added_mass_scale: float
    damping_scale: float
    buoyancy_scale: float
    reaction: bool
    seed: int
    duration_after_s: float
    params_digest: str
    strategy: str = "paper"
    #: ``robot.mount`` of the twin and the planner's model (``"full"``, ``"damping-only"``, ``"terrestrial"``)
    mount: str = "boom"
    planner_model: str = "full"
    #: the ``walk`` scenario's gait speed (m/s, 0: standing) and ``[thrust] enabled``
    walk_speed_mps: float = 0.0
    thrust: bool = False
    #: when the push reaches the robot (s; scenario ``recover``); in the case id through the
    #: parameter digest when it is not the default
    push_start_s: float = 1.0
    #: the heading the current flows toward (deg; 0: +x, the walking direction; 90: +y), scenario
    #: ``quadruped-current``
    current_heading_deg: float = 0.0

    def inputs(self) -> dict[str, Any]:
        """The inputs as a plain dict in :data:`INPUT_COLUMNS` order (the row's input columns)."""
        return {name: getattr(self, name) for name in INPUT_COLUMNS}

    def hashed_inputs(self) -> dict[str, Any]:
        """The inputs :attr:`case_id` hashes: :meth:`inputs` without the :data:`LATER_INPUTS` that
        have their default value."""
        return {
            name: value
            for name, value in self.inputs().items()
            if not (name in LATER_INPUTS and value == LATER_INPUTS[name])
        }

    @functools.cached_property
    def case_id(self) -> str:
        """Stable id: a hash of :meth:`hashed_inputs` (the same across runs and machines; computed once)."""
        text = json.dumps(self.hashed_inputs(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]
