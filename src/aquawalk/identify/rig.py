"""The identification rigs in MuJoCo, with known added mass and damping (Fig 14; Fig 18).

Free-decay rig (Fig 14): one body (the scale model plus its weight, mass m) on a vertical slide
joint; the spring is the joint's stiffness K; gravity acts on m and buoyancy ``rho V g`` lifts it
through ``gravcomp = rho V / m``; the added mass ``m' = C_m rho V`` (Eq 19) is the joint's
``armature``, so it adds inertia and no weight (MuJoCo's own fluid model is off). The damping
``c v + c2 |v| v`` with ``c = 2 zeta sqrt(K (m + m'))`` is applied by us on the current
velocity through ``qfrc_applied`` before each step. A linear encoder samples the displacement
with Gaussian noise and an unknown zero, from a random time after release.

Towing rig (the role of the paper's CFD series, Fig 18): the hip (mass m, added mass m' in
``armature``) on a horizontal slide, towed by a velocity servo at a set of speeds in still
water; the damping of Eq 4 is applied on the velocity as above. In steady state the servo's
force is the drag; a noisy force sensor is averaged over a window at each speed, giving the
``v,force`` table (v the towing speed, force the towing force: the flow's force along the
flow for a flow of speed v on the body at rest).

Everything is seeded by one integer: the same seed writes the same files.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..errors import SimulationError
from ..params import Params
from ..water.law import drag
from .damping_fit import DampingFit, fit_damping
from .free_decay import AddedMassResult, identify_added_mass
from .io import DecayRecord, ForceVelocityRecord, decay_record, force_velocity_record

_DECAY_XML = """
<mujoco model="free_decay_rig">
  <option timestep="{dt}" gravity="0 0 -{g}" integrator="Euler"/>
  <worldbody>
    <body name="model" gravcomp="{gravcomp}">
      <joint name="y" type="slide" axis="0 0 1" stiffness="{k}" springref="0" armature="{armature}"/>
      <geom type="box" size="0.05 0.1 0.05" mass="{mass}" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
"""

_TOWING_XML = """
<mujoco model="towing_rig">
  <option timestep="{dt}" gravity="0 0 0" integrator="Euler"/>
  <worldbody>
    <body name="hip">
      <joint name="x" type="slide" axis="1 0 0" armature="{armature}"/>
      <geom type="box" size="0.05 0.1 0.08" mass="{mass}" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="tow" joint="x" kv="{kv}"/>
  </actuator>
</mujoco>
"""


@dataclasses.dataclass(frozen=True)
class RigTruth:
    """The constants the rigs are simulated with (what identification should recover)."""

    spring_stiffness_n_m: float
    mass_kg: float
    volume_m3: float
    density_kg_m3: float
    added_mass_kg: float
    added_mass_coefficient: float
    damping_ratio: float
    natural_frequency_rad_s: float
    damped_frequency_rad_s: float
    decay_linear_damping: float
    towing_mass_kg: float
    towing_added_mass_kg: float
    linear_damping: float
    quadratic_damping: float

    @classmethod
    def from_params(cls, params: Params) -> RigTruth:
        rig = params.identification.rig
        rho = params.fluid.density
        m_added = rig.added_mass_coefficient * rho * rig.volume
        total = rig.mass + m_added
        wn = math.sqrt(rig.spring_stiffness / total)
        return cls(
            spring_stiffness_n_m=rig.spring_stiffness,
            mass_kg=rig.mass,
            volume_m3=rig.volume,
            density_kg_m3=rho,
            added_mass_kg=m_added,
            added_mass_coefficient=rig.added_mass_coefficient,
            damping_ratio=rig.damping_ratio,
            natural_frequency_rad_s=wn,
            damped_frequency_rad_s=wn * math.sqrt(1.0 - rig.damping_ratio**2),
            decay_linear_damping=2.0 * rig.damping_ratio * math.sqrt(rig.spring_stiffness * total),
            towing_mass_kg=params.body.mass,
            towing_added_mass_kg=params.body.added_mass,
            linear_damping=params.body.linear_damping,
            quadratic_damping=params.body.quadratic_damping,
        )


def simulate_free_decay(params: Params, rng: np.random.Generator, source: str = "<rig>") -> DecayRecord:
    """One free-decay trial of the Fig 14 rig: a random release, start and encoder zero."""
    rig = params.identification.rig
    truth = RigTruth.from_params(params)
    g = params.fluid.gravity
    gravcomp = truth.density_kg_m3 * truth.volume_m3 / truth.mass_kg
    xml = _DECAY_XML.format(
        dt=rig.timestep,
        g=g,
        gravcomp=gravcomp,
        k=rig.spring_stiffness,
        armature=truth.added_mass_kg,
        mass=truth.mass_kg,
    )
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    y_eq = -(truth.mass_kg - truth.density_kg_m3 * truth.volume_m3) * g / rig.spring_stiffness
    release = rig.initial_displacement * rng.uniform(0.7, 1.3) * rng.choice([-1.0, 1.0])
    data.qpos[0] = y_eq + release
    start_delay = rng.uniform(0.0, 1.0)
    every = max(1, round(1.0 / (rig.sample_rate * rig.timestep)))
    n_samples = int(rig.duration * rig.sample_rate)
    first = round(start_delay / rig.timestep)
    n_steps = first + n_samples * every
    t = np.empty(n_samples)
    y = np.empty(n_samples)
    c1 = truth.decay_linear_damping
    c2 = rig.quadratic_damping
    k = 0
    for step in range(n_steps + 1):
        if step >= first and (step - first) % every == 0 and k < n_samples:
            t[k] = data.time
            y[k] = data.qpos[0]
            k += 1
        v = float(data.qvel[0])
        data.qfrc_applied[0] = drag(-v, c1, c2)  # still water: the flow relative to the body is -v
        mujoco.mj_step(model, data)
    if not np.all(np.isfinite(y)):
        raise SimulationError("free-decay rig diverged", float(data.time), {"qpos": data.qpos.copy()})
    zero = rng.uniform(-0.05, 0.05)
    y_meas = y - zero + rng.normal(0.0, rig.noise_std, size=y.size)
    t_meas = t - t[0] + rng.uniform(0.0, 10.0)  # the logger's clock starts anywhere
    return decay_record(np.round(t_meas, 9), y_meas, source)


def simulate_towing(
    params: Params, rng: np.random.Generator, source: str = "<towing>"
) -> ForceVelocityRecord:
    """A towing sweep of the hip at ±``speeds`` speeds up to ``max_speed`` (Eq 4 damping)."""
    tow = params.identification.towing
    dt = params.identification.rig.timestep
    truth = RigTruth.from_params(params)
    xml = _TOWING_XML.format(
        dt=dt, armature=truth.towing_added_mass_kg, mass=truth.towing_mass_kg, kv=tow.servo_gain
    )
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    magnitudes = np.linspace(tow.max_speed / tow.speeds, tow.max_speed, tow.speeds)
    speeds = np.concatenate([-magnitudes[::-1], magnitudes])
    settle = round(tow.settle_time / dt)
    window = max(1, round(tow.average_time / dt))
    v_out = np.empty(speeds.size)
    f_out = np.empty(speeds.size)
    force = np.empty(window)
    vel = np.empty(window)
    for i, target in enumerate(speeds):
        mujoco.mj_resetData(model, data)
        data.ctrl[0] = target
        for step in range(settle + window):
            v = float(data.qvel[0])
            data.qfrc_applied[0] = drag(-v, truth.linear_damping, truth.quadratic_damping)  # flow -v
            mujoco.mj_step(model, data)
            if step >= settle:
                force[step - settle] = data.actuator_force[0]
                vel[step - settle] = data.qvel[0]
        if not (np.all(np.isfinite(force)) and np.all(np.isfinite(vel))):
            raise SimulationError("towing rig diverged", float(data.time), {"qvel": data.qvel.copy()})
        v_out[i] = float(np.mean(vel))
        f_out[i] = float(np.mean(force + rng.normal(0.0, tow.force_noise_std, size=window)))
    return force_velocity_record(v_out, f_out, source)


@dataclasses.dataclass(frozen=True)
class RigRoundTrip:
    """Simulated with ``truth``, identified back: the added mass and the damping, with errors."""

    truth: RigTruth
    added_mass: AddedMassResult
    damping: DampingFit
    trial_files: tuple[str, ...]
    towing_file: str

    @property
    def added_mass_error_kg(self) -> float:
        return self.added_mass.mean_added_mass_kg - self.truth.added_mass_kg

    @property
    def linear_damping_error(self) -> float:
        return self.damping.linear_damping - self.truth.linear_damping

    @property
    def quadratic_damping_error(self) -> float:
        return self.damping.quadratic_damping - self.truth.quadratic_damping

    def to_json_dict(self) -> dict[str, Any]:
        tr = self.truth
        am = self.added_mass
        zeta = np.array([t.fit.damping_ratio for t in am.trials])
        wd = np.array([t.fit.damped_frequency_rad_s for t in am.trials])
        d = self.damping
        return {
            "trial_files": list(self.trial_files),
            "towing_file": self.towing_file,
            "true_added_mass_kg": tr.added_mass_kg,
            "mean_added_mass_kg": am.mean_added_mass_kg,
            "std_added_mass_kg": am.std_added_mass_kg,
            "added_mass_error_kg": self.added_mass_error_kg,
            "added_mass_relative_error": self.added_mass_error_kg / tr.added_mass_kg,
            "true_added_mass_coefficient": tr.added_mass_coefficient,
            "mean_added_mass_coefficient": am.mean_added_mass_coefficient,
            "true_damping_ratio": tr.damping_ratio,
            "mean_damping_ratio": float(np.mean(zeta)),
            "true_damped_frequency_rad_s": tr.damped_frequency_rad_s,
            "mean_damped_frequency_rad_s": float(np.mean(wd)),
            "true_linear_damping": tr.linear_damping,
            "linear_damping": d.linear_damping,
            "linear_damping_ci": list(d.linear_damping_ci),
            "linear_damping_relative_error": self.linear_damping_error / tr.linear_damping,
            "true_quadratic_damping": tr.quadratic_damping,
            "quadratic_damping": d.quadratic_damping,
            "quadratic_damping_ci": list(d.quadratic_damping_ci),
            "quadratic_damping_relative_error": self.quadratic_damping_error / tr.quadratic_damping,
            "damping_truth_in_ci": bool(
                d.linear_damping_ci[0] <= tr.linear_damping <= d.linear_damping_ci[1]
                and d.quadratic_damping_ci[0] <= tr.quadratic_damping <= d.quadratic_damping_ci[1]
            ),
        }


def run_rig(
    out_dir: str | Path, trials: int = 10, seed: int = 0, params: Params | None = None
) -> RigRoundTrip:
    """Simulate ``trials`` free decays and one towing sweep, write their CSVs, identify them back.

    Files: ``trial_01.csv`` ... (columns ``t,y``) and ``towing.csv`` (columns ``v,force``).
    """
    params = params if params is not None else Params()
    if trials < 1:
        from ..errors import ParameterError

        raise ParameterError("--trials", trials, "must be an integer >= 1")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    truth = RigTruth.from_params(params)
    records = []
    files = []
    for i in range(trials):
        path = out / f"trial_{i + 1:02d}.csv"
        rec = simulate_free_decay(params, rng, str(path))
        rec.to_csv(path)
        records.append(rec)
        files.append(str(path))
    tow_path = out / "towing.csv"
    tow = simulate_towing(params, rng, str(tow_path))
    tow.to_csv(tow_path)
    am = identify_added_mass(
        records, truth.spring_stiffness_n_m, truth.mass_kg, truth.volume_m3, truth.density_kg_m3
    )
    damping = fit_damping(tow)
    return RigRoundTrip(truth, am, damping, tuple(files), str(tow_path))
