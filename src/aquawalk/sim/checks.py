"""Physics checks of the generated model (``aquawalk sim-check``), each against its expectation.

- ``net_weight_n``: the robot stands still, the leg valves at the holding command; the floor's
  normal forces summed after 2 s. Expected ``g sum m_i lambda_i`` (Eq 3 per body).
- ``tow_drag_n``: legs lifted (L = ``robot.leg.min_length``) and locked vertical, z locked; the
  trunk towed along x by a PI force servo at 0.1 m/s through still water; the tow force averaged
  over the last 0.5 s of 4 s. Expected: the trunk's ``X_u 0.1 + X_u|u| 0.01`` plus the boom's and
  the four leg parts' cross-flow drag (:func:`~aquawalk.sim.hydrodynamics.locked_drag_n`).
- ``apparent_mass_x_kg``: the same locked robot at rest pushed by 10 N along x; force over the
  acceleration of the first step (velocity zero, so damping zero). Expected: Table 1's sum
  ``sum (m_i + m'_i)`` (10.551 kg with the defaults).
- ``max_energy_gain_j``: 5 s of passive motion in still water (valves at 0: the cylinders act as
  their own leak dampers), away from the floor (contacts off), started with every joint moving;
  the largest rise of mechanical energy (kinetic with added mass + potential of the net
  weights) above its running minimum. Only integration noise may appear.
- ``warnings``: MuJoCo warnings over all of the above (must be empty).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import mujoco
import numpy as np

from ..params import Params
from ..robot import mass_properties, net_weight_n
from .hydrodynamics import locked_drag_n
from .simulator import Simulator

TOW_SPEED_MPS = 0.1
PUSH_FORCE_N = 10.0


@dataclasses.dataclass(frozen=True)
class SimCheck:
    net_weight_n: float
    expected_net_weight_n: float
    tow_drag_n: float
    expected_tow_drag_n: float
    apparent_mass_x_kg: float
    expected_apparent_mass_x_kg: float
    max_energy_gain_j: float
    warnings: list[str]

    def to_json_dict(self) -> dict[str, Any]:
        """The keys of ``aquawalk sim-check --json``, in order."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def _locked_sim(params: Params, dt: float) -> Simulator:
    lo = params.robot.leg.min_length
    z0 = params.body.com_height
    locked = {"z": z0, "Q1": 0.0, "Q2": 0.0, "L1": lo, "L2": lo}
    if params.robot.mount == "free":  # the pitch and the ankles too: the robot is towed rigid
        locked.update(pitch=0.0, ankle1=0.0, ankle2=0.0)
    sim = Simulator(params, dt=dt, n_steps=1, log_every=0, copy_readings=False, locked=locked)
    sim.reset({"L1": lo, "L2": lo}, hold=False)
    return sim


def check_net_weight(params: Params, dt: float = 0.001) -> tuple[float, list[str]]:
    sim = Simulator(params, dt=dt, n_steps=1, log_every=0, copy_readings=False)
    u = sim.holding_command()
    sim.reset()
    sim.run(u, round(2.0 / dt))
    return float(sim.foot_contact_forces()[:, 1].sum()), sim.warnings()


def check_tow_drag(
    params: Params, speed: float = TOW_SPEED_MPS, dt: float = 0.001
) -> tuple[float, list[str]]:
    sim = _locked_sim(params, dt)
    mass = mass_properties(params).apparent_mass_x_kg
    kp, ki = 20.0 * mass, 100.0 * mass  # closed loop: s^2 + 20 s + 100, critically damped at 10 1/s
    integral = 0.0
    n = round(4.0 / dt)
    n_avg = round(0.5 / dt)
    total = 0.0
    zero = np.zeros(len(sim.actuator_names))
    for k in range(n):
        err = speed - float(sim.data.qvel[0])
        integral += err * dt
        force = kp * err + ki * integral
        sim.set_external_force((force, 0.0, 0.0))
        sim.step(zero)
        if k >= n - n_avg:
            total += force
    return total / n_avg, sim.warnings()


def check_apparent_mass(
    params: Params, force: float = PUSH_FORCE_N, dt: float = 0.001
) -> tuple[float, list[str]]:
    sim = _locked_sim(params, dt)
    sim.set_external_force((force, 0.0, 0.0))
    sim.step(np.zeros(len(sim.actuator_names)))
    return force / float(sim.data.qacc[0]), sim.warnings()


def check_energy(
    params: Params, duration: float = 5.0, dt: float = 0.001, *, substeps: int = 1
) -> tuple[float, list[str]]:
    """Largest rise (J) of the mechanical energy of the passive robot falling in still water.

    ``substeps``: the multi-rate option of :meth:`Simulator.step` (energy read once per call).
    """
    sim = Simulator(params, dt=dt, n_steps=1, log_every=0, copy_readings=False)
    sim.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    sim.reset(
        {
            "z": params.body.com_height + 1.0,
            "xd": 0.2,
            "zd": 0.1,
            "Q1d": 1.0,
            "Q2d": -0.6,
            "L1d": 0.05,
            "L2d": -0.05,
        },
        hold=False,
    )
    zero = np.zeros(len(sim.actuator_names))
    running_min = sim.mechanical_energy()
    gain = 0.0
    for _ in range(round(duration / dt) // substeps):
        sim.step(zero, substeps)
        e = sim.mechanical_energy()
        gain = max(gain, e - running_min)
        running_min = min(running_min, e)
    return gain, sim.warnings()


def run_checks(params: Params, dt: float = 0.001) -> SimCheck:
    """All checks of the module docstring."""
    w_n, w1 = check_net_weight(params, dt)
    tow, w2 = check_tow_drag(params, dt=dt)
    mass, w3 = check_apparent_mass(params, dt=dt)
    gain, w4 = check_energy(params, dt=dt)
    warnings = [
        f"{name}: {w}" for name, ws in (("stand", w1), ("tow", w2), ("push", w3), ("passive", w4)) for w in ws
    ]
    return SimCheck(
        net_weight_n=w_n,
        expected_net_weight_n=net_weight_n(params),
        tow_drag_n=tow,
        expected_tow_drag_n=locked_drag_n(params, TOW_SPEED_MPS),
        apparent_mass_x_kg=mass,
        expected_apparent_mass_x_kg=mass_properties(params).apparent_mass_x_kg,
        max_energy_gain_j=gain,
        warnings=warnings,
    )
