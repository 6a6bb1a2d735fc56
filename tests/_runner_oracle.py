"""The run loop as it was before its log was recorded in raw blocks: one log row filled per tick,
column by column, and the outcome checks read back from that row. Kept verbatim as the oracle that
:mod:`aquawalk.experiments.runner` must match bit for bit (tests/test_runner_oracle.py)."""

# ruff: noqa

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aquawalk.control.controller import REFERENCE_COLUMNS
from aquawalk.control.inverse_dynamics import CONTACT_SITES
from aquawalk.errors import ParameterError, SimulationError, WorkspaceError
from aquawalk.experiments.runner import (
    ENERGY_COLUMNS,
    LOG_COLUMNS,
    MAX_RUN_S,
    MAY_BE_UNDEFINED,
    NO_CONTACT_S,
    SLIP_FOOT_DOWN_M,
    TRUTH_COLUMNS,
    LoopController,
    LoopRun,
    RunLog,
)
from aquawalk.interface import Readings
from aquawalk.params import Params
from aquawalk.robot import ACTUATOR_NAMES, actuator_constants, check_walking
from aquawalk.experiments import runner as _runner
from aquawalk.sim.simulator import measured_cop_x
from aquawalk.experiments.smoothing import smoothed

FloatArray = NDArray[np.float64]


def Simulator(*args: Any, **kwargs: Any) -> Any:
    """The runner's simulator class (a test may replace it there)."""
    return _runner.Simulator(*args, **kwargs)


def run_loop(
    true_params: Params,
    ctrl: LoopController,
    duration_s: float,
    *,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> LoopRun:
    """Run ``ctrl`` on the twin (``true_params``) for ``duration_s`` s: :func:`run_closed_loop`'s loop."""
    if not (math.isfinite(duration_s) and 0.0 < duration_s <= MAX_RUN_S):
        raise ParameterError("duration_s", duration_s, f"must be in (0, {MAX_RUN_S:g}] s")
    sim = Simulator(true_params, seed=seed, n_steps=1, log_every=0, copy_readings=False)
    check_walking(true_params)
    decim = max(1, round(ctrl.period / sim.dt))
    n_ticks = math.floor(duration_s / (decim * sim.dt) + 1e-9) + 1
    log = np.full((n_ticks, len(LOG_COLUMNS)), np.nan)
    energy = np.zeros((n_ticks, len(ENERGY_COLUMNS)))
    thrusters = sim.thrusters
    d = sim.data
    r = sim.reset()
    ctrl.reset(r, com_x=float(d.qpos[0]))
    out = true_params.outcome
    z_min = true_params.body.com_height - out.sink_m
    act = actuator_constants(true_params)
    fmax = np.array([act[n].max_force_n for n in ACTUATOR_NAMES])
    sat_since = np.full(4, np.nan)
    thr = true_params.robot.sensor.contact_threshold
    anchor = np.full(2, np.nan)
    max_slip = 0.0
    rec = _TruthRecorder(sim, true_params)
    uip = rec.uzmp
    col = rec.col
    force_cols = slice(col["force_Q1"], col["force_L2"] + 1)
    foot_z_cols = (col["foot_1_z"], col["foot_2_z"])
    stance_cols = tuple(len(TRUTH_COLUMNS) + REFERENCE_COLUMNS.index(f"foot_{i}_stance") for i in (1, 2))
    foot_x_cols = (col["foot_1_x"], col["foot_2_x"])
    fell, reason, message = False, None, None
    free = true_params.robot.mount == "free"
    rolled = _BalanceWatch(thr)
    progress_every = max(1, round(1.0 / (decim * sim.dt)))
    t0 = time.perf_counter()
    steps = 0
    n_rows = 0
    u = sim.holding_command()
    interrupted = False
    finite = np.array([c not in MAY_BE_UNDEFINED for c in LOG_COLUMNS])
    if not ctrl.references_known:  # a remote controller: its references are NaN
        finite[len(TRUTH_COLUMNS) :] = False
    unloaded_since = math.nan
    # a numerical error anywhere in the loop is a documented fall ("diverged"), never a warning
    old_err = np.seterr(over="raise", divide="raise", invalid="raise")
    try:
        for tick in range(n_ticks):
            try:
                u = ctrl.step(r).copy()
            except WorkspaceError as err:
                fell, reason, message = True, "workspace", str(err)
            if thrusters is not None and ctrl.thrust_command is not None:
                thrusters.set_command(ctrl.thrust_command)
            _energy_row(energy[tick], sim)
            row = log[tick]
            n_rows = tick + 1
            rec.fill(row, r)
            row[len(TRUTH_COLUMNS) :] = ctrl.reference
            if not fell and not np.isfinite(row[finite]).all():
                bad = [
                    c
                    for c, x, checked in zip(LOG_COLUMNS, row, finite, strict=True)
                    if checked and not math.isfinite(x)
                ]
                fell, reason = True, "diverged"
                message = f"non-finite {', '.join(bad[:3])} at t = {row[0]:.4f} s"
            # outcome checks on the plant's state
            if not fell and row[col["z"]] < z_min:
                fell, reason = True, "sank"
                message = f"trunk at z = {row[col['z']]:.3f} m, below {z_min:.3f} m"
            loaded = False
            for i in range(2):
                loaded_i = rec.foot_load(row, i) > thr
                loaded = loaded or loaded_i
                # a stance foot keeps its anchor while it is briefly unloaded: a foot dragged over
                # the floor with the load passing from one foot to the other is still sliding
                # (down: its sole within SLIP_FOOT_DOWN_M of the floor; a foot lifted is re-anchored)
                down = row[foot_z_cols[i]] < SLIP_FOOT_DOWN_M
                if loaded_i or (row[stance_cols[i]] > 0.5 and down and not math.isnan(anchor[i])):
                    if math.isnan(anchor[i]):
                        anchor[i] = row[foot_x_cols[i]]
                    slip = abs(row[foot_x_cols[i]] - anchor[i])
                    max_slip = max(max_slip, slip)
                    if slip > out.slip_m and not fell:
                        fell, reason = True, "slip"
                        message = f"foot {i + 1} slid {slip:.3f} m"
                else:
                    anchor[i] = np.nan
            unloaded_since = (
                math.nan if loaded else (row[0] if math.isnan(unloaded_since) else unloaded_since)
            )
            if not fell and row[0] - unloaded_since >= NO_CONTACT_S:
                fell, reason = True, "no_contact"
                message = (
                    f"no foot has carried more than robot.sensor.contact_threshold = {thr:g} N "
                    f"for {NO_CONTACT_S:g} s"
                )
            if free and not fell:
                fell, reason, message = rolled.check(row, col, out)
            at_limit = np.abs(row[force_cols]) >= 0.999 * fmax
            t = row[col["t"]]
            sat_since = np.where(at_limit, np.where(np.isnan(sat_since), t, sat_since), np.nan)
            if not fell and np.any(t - sat_since >= out.saturation_s):
                j = int(np.nanargmin(sat_since))
                fell, reason = True, "force"
                message = f"actuator {ACTUATOR_NAMES[j]} at its force limit for {out.saturation_s} s"
            if fell or tick == n_ticks - 1:
                break
            if progress is not None and tick % progress_every == 0:
                progress(float(t))
            try:
                # one controller period: the hydrodynamic forces and the fluid sensor are held over it
                # (multi-rate stepping, docs/simulation.md); contacts and actuators run every 1 ms
                r = sim.step(u, decim)
                steps += decim
            except SimulationError as err:
                fell, reason, message = True, "simulation", str(err)
                break
    except KeyboardInterrupt:  # keep what was simulated: the caller writes it
        interrupted = True
    except (FloatingPointError, RuntimeWarning) as err:
        fell, reason, message = (
            True,
            "diverged",
            f"numerical failure at t = {log[max(n_rows - 1, 0), 0]:.4f} s ({err})",
        )
    finally:
        np.seterr(**old_err)
    wall = time.perf_counter() - t0
    data = log[:n_rows]
    if n_rows == 0:  # interrupted before the first period
        return LoopRun(
            fell=False,
            fall_reason=None,
            fall_message=None,
            duration_s=0.0,
            wall_time_s=wall,
            physics_steps=0,
            max_foot_slip_m=0.0,
            log=RunLog(LOG_COLUMNS, data),
            interrupted=interrupted,
            energy=energy[:0],
            mount=true_params.robot.mount,
        )
    _smooth_uzmp(data, uip, true_params.control.period_s)
    return LoopRun(
        fell=fell,
        fall_reason=reason,
        fall_message=message,
        duration_s=float(log[n_rows - 1, 0]),
        wall_time_s=wall,
        physics_steps=steps,
        max_foot_slip_m=max_slip,
        log=RunLog(LOG_COLUMNS, data),
        interrupted=interrupted,
        energy=energy[:n_rows],
        mount=true_params.robot.mount,
    )


def _energy_row(row: FloatArray, sim: Simulator) -> None:
    """Thrust (N), thrusters' electrical and the cylinders' mechanical power (W) now."""
    d = sim.data
    f, v = d.actuator_force, d.actuator_velocity
    row[3] = sum(abs(float(f[j]) * float(v[j])) for j in range(4))
    th = sim.thrusters
    if th is not None:
        row[0], row[1] = th.force_trunk_frame()
        row[2] = th.power_w()


#: the true Uzmp is evaluated with the trunk acceleration averaged over this window (s): the
#: instantaneous MuJoCo acceleration carries the contact solver's chatter (std 0.07 m/s^2)
UZMP_ACCEL_WINDOW_S = 0.05


def _smooth_uzmp(data: FloatArray, uzmp: _TrunkUzmp, period_s: float) -> None:
    if data.shape[0] < 3:
        return
    i = TRUTH_COLUMNS.index
    t, xd = data[:, i("t")], data[:, i("xd")]
    acc = smoothed(np.gradient(xd, t), max(1, round(UZMP_ACCEL_WINDOW_S / period_s)))
    data[:, i("xdd")] = acc
    data[:, i("uzmp_true")] = uzmp.uip.uzmp(data[:, i("x")], xd, acc, data[:, i("current_x")])


class _TrunkUzmp:
    """Eq 8 of the true trunk (physical sign) for the experimenter's view of the Uzmp."""

    def __init__(self, params: Params) -> None:
        from aquawalk.hydro import UnderwaterPendulum

        self.uip = UnderwaterPendulum.from_params(params)

    def __call__(self, x: float, xd: float, xdd: float, v_fluid: float) -> float:
        return float(self.uip.uzmp(x, xd, xdd, v_fluid))


class _BalanceWatch:
    """The free mount's falls by physics: ``"tipped"`` and ``"foot_rolled"`` (see the module docstring)."""

    def __init__(self, threshold_n: float) -> None:
        self.threshold = threshold_n
        self.since = [math.nan, math.nan]

    def check(self, row: FloatArray, col: dict[str, int], out: Any) -> tuple[bool, str | None, str | None]:
        t = float(row[col["t"]])
        pitch, lean = float(row[col["pitch"]]), float(row[col["lean"]])
        if abs(pitch) > out.pitch_limit_rad:
            return True, "tipped", f"trunk pitch {pitch:.3f} rad, past {out.pitch_limit_rad:g} rad"
        if abs(lean) > out.pitch_limit_rad:
            return (
                True,
                "tipped",
                f"robot lean {lean:.3f} rad over its soles, past {out.pitch_limit_rad:g} rad",
            )
        for k in range(2):
            load = float(row[col[f"touch_{k + 1}_heel"]] + row[col[f"touch_{k + 1}_toe"]])
            tilt = float(row[col[f"sole_{k + 1}_tilt"]])
            if load > self.threshold and abs(tilt) > out.foot_roll_rad:
                if math.isnan(self.since[k]):
                    self.since[k] = t
                if t - self.since[k] >= out.foot_roll_s:
                    return (
                        True,
                        "foot_rolled",
                        f"sole {k + 1} tilted {tilt:.3f} rad under load for {out.foot_roll_s:g} s",
                    )
            else:
                self.since[k] = math.nan
        return False, None, None


class _TruthColumns:
    """Positions of :data:`TRUTH_COLUMNS` in a log row, as attributes (looked up once, not per row)."""

    def __init__(self, col: dict[str, int]) -> None:
        self.t, self.x, self.z, self.xd, self.zd, self.xdd = (
            col[n] for n in ("t", "x", "z", "xd", "zd", "xdd")
        )
        self.foot_x = (col["foot_1_x"], col["foot_2_x"])
        self.foot_z = (col["foot_1_z"], col["foot_2_z"])
        self.touch_heel = (col["touch_1_heel"], col["touch_2_heel"])
        self.touch_toe = (col["touch_1_toe"], col["touch_2_toe"])
        self.force = tuple(col[f"force_{n}"] for n in ACTUATOR_NAMES)
        self.current_x, self.current_y, self.current_z = col["current_x"], col["current_y"], col["current_z"]
        self.sensed_x, self.sensed_y = col["sensed_fluid_x"], col["sensed_fluid_y"]
        self.sensed_z, self.uzmp_true, self.cop_x = col["sensed_fluid_z"], col["uzmp_true"], col["cop_x"]
        self.support_lower, self.support_upper = col["support_true_lower"], col["support_true_upper"]
        self.pitch, self.pitch_rate = col["pitch"], col["pitch_rate"]
        self.ankle = (col["ankle1"], col["ankle2"])
        self.sole_tilt = (col["sole_1_tilt"], col["sole_2_tilt"])
        self.lean, self.boom_pitch_moment = col["lean"], col["boom_pitch_moment"]
        self.cop_contact_x = col["cop_contact_x"]


class _TruthRecorder:
    """Fills the experimenter's columns (:data:`TRUTH_COLUMNS`) of a log row from the plant.

    Column positions and sensor addresses are looked up by name once.
    """

    def __init__(self, sim: Simulator, params: Params) -> None:
        import mujoco

        m = sim.model
        self.sim = sim
        self.col = {name: k for k, name in enumerate(TRUTH_COLUMNS)}
        self.uzmp = _TrunkUzmp(params)
        leg = params.robot.leg
        self.heel, self.toe = leg.heel, leg.toe
        self.threshold = params.robot.sensor.contact_threshold
        self.hip_z = params.robot.hip_offset_z

        def adr(name: str) -> int:
            return int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)])

        self.touch = tuple((adr(f"leg{i}_heel_touch"), adr(f"leg{i}_toe_touch")) for i in (1, 2))
        self.force = tuple(adr(f"{n}_force") for n in ACTUATOR_NAMES)
        j = {
            n: int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in sim.joint_names
        }
        self.leg_joints = ((j["Q1"], j["L1"]), (j["Q2"], j["L2"]))
        self.joint_cols = tuple(self.col[n] for n in ACTUATOR_NAMES)
        self.joint_adr = tuple(j[n] for n in ACTUATOR_NAMES)
        names = sim.joint_names
        self.pitch_adr = names.index("pitch") if "pitch" in names else -1
        self.pitch_dof = self.pitch_adr
        self.ankle_adr = tuple(names.index(f"ankle{i}") if f"ankle{i}" in names else -1 for i in (1, 2))
        site = {n: int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n)) for n in CONTACT_SITES}
        self.sites = tuple((site[f"leg{i}_heel"], site[f"leg{i}_toe"]) for i in (1, 2))
        self._heel_x = np.zeros(2)
        self._toe_x = np.zeros(2)
        self._c = _TruthColumns(self.col)

    def fill(self, row: FloatArray, readings: Readings) -> None:
        c, d = self._c, self.sim.data
        qp, qv, qa, sd = d.qpos, d.qvel, d.qacc, d.sensordata
        row[c.t] = d.time
        row[c.x], row[c.z], row[c.xd], row[c.zd], row[c.xdd] = qp[0], qp[1], qv[0], qv[1], qa[0]
        for col, a in zip(self.joint_cols, self.joint_adr, strict=True):
            row[col] = qp[a]
        th = float(qp[self.pitch_adr]) if self.pitch_adr >= 0 else 0.0
        for k, (iq, il) in enumerate(self.leg_joints):
            phi = qp[iq] - th  # the leg's angle in the world
            s, co = math.sin(phi), math.cos(phi)
            ankle_x = qp[0] + self.hip_z * math.sin(th) + qp[il] * s
            row[c.foot_x[k]] = ankle_x
            row[c.foot_z[k]] = qp[1] + self.hip_z * math.cos(th) - qp[il] * co
            nh, nt = float(sd[self.touch[k][0]]), float(sd[self.touch[k][1]])
            row[c.touch_heel[k]], row[c.touch_toe[k]] = nh, nt
        for col, a in zip(c.force, self.force, strict=True):
            row[col] = sd[a]
        self._fill_balance(row, readings)
        vx, vy, vz = self.sim.current.at(float(d.time))[:3]  # the plant's current (experimenter's view)
        row[c.current_x], row[c.current_y], row[c.current_z] = vx, vy, vz
        f = readings.fluid_velocity
        row[c.sensed_x], row[c.sensed_y], row[c.sensed_z] = f[0], f[1], f[2]
        row[c.uzmp_true] = self.uzmp(qp[0], qv[0], qa[0], vx)

    def _fill_balance(self, row: FloatArray, readings: Readings) -> None:
        """Measured centre of pressure, the soles really in contact, pitch, ankles, lean, boom moment.

        ``cop_x`` is measured: the heel and toe load cells (:attr:`Readings.foot_force`, with their
        noise) at the heel and toe contact points; ``cop_contact_x`` the same from MuJoCo's contact
        forces (the experimenter's check). The support is the span of the heel and toe points
        whose normal force exceeds the contact threshold: a sole rolled onto its toe supports
        only at its toe.
        """
        c, d, sd = self._c, self.sim.data, self.sim.data.sensordata
        sx = d.site_xpos
        lo, hi = math.inf, -math.inf
        heel_x, toe_x = self._heel_x, self._toe_x
        mid = n_loaded = 0.0
        for k in range(2):
            heel_x[k], toe_x[k] = float(sx[self.sites[k][0], 0]), float(sx[self.sites[k][1], 0])
            nh, nt = float(sd[self.touch[k][0]]), float(sd[self.touch[k][1]])
            if nh > self.threshold:
                lo, hi = min(lo, heel_x[k]), max(hi, heel_x[k])
            if nt > self.threshold:
                lo, hi = min(lo, toe_x[k]), max(hi, toe_x[k])
            if nh + nt > self.threshold:
                mid += 0.5 * (heel_x[k] + toe_x[k])
                n_loaded += 1.0
        cop, _load = measured_cop_x(readings, heel_x, toe_x)
        row[c.cop_x] = cop
        row[c.support_lower], row[c.support_upper] = (lo, hi) if math.isfinite(lo) else (math.nan, math.nan)
        qp = d.qpos
        row[c.pitch] = float(qp[self.pitch_adr]) if self.pitch_adr >= 0 else 0.0
        row[c.pitch_rate] = float(d.qvel[self.pitch_dof]) if self.pitch_dof >= 0 else 0.0
        for col, a in zip(c.ankle, self.ankle_adr, strict=True):
            row[col] = float(qp[a]) if a >= 0 else 0.0
        tilt = self.sim.sole_tilt()
        row[c.sole_tilt[0]], row[c.sole_tilt[1]] = tilt
        if n_loaded == 0.0:
            mid, n_loaded = 0.5 * float(heel_x.sum() + toe_x.sum()) / 2.0, 1.0
        row[c.lean] = math.atan2(float(qp[0]) - mid / n_loaded, float(qp[1]))
        row[c.boom_pitch_moment] = self.sim.boom_pitch_moment()
        row[c.cop_contact_x] = self.sim.contact_cop_x()[0]

    def foot_load(self, row: FloatArray, k: int) -> float:
        """Normal force (N) on foot ``k`` (0 or 1) recorded in ``row``."""
        c = self._c
        return float(row[c.touch_heel[k]] + row[c.touch_toe[k]])
