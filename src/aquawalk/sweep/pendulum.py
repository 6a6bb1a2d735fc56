"""A reduced-model push-recovery scenario: the Underwater Inverted Pendulum under one push.

It answers the same question as the closed-loop ``recover`` scenario, in milliseconds instead of
seconds, so that sweeps and their tests stay fast. Everything is along x, SI units.

Plant and push
    The trunk is the UIP of :class:`~aquawalk.hydro.UnderwaterPendulum` with the *true* parameters
    (Eq 5-6, physical damping sign), its ground point ``p`` (the Uzmp, Eq 8) the input. The push is
    a smooth pulse of the fluid velocity ``v(t) = peak sin^2(pi t / T)`` for ``0 <= t <= T`` (zero
    after), ``peak = case.peak_velocity_mps``, ``T = case.duration_s``; the run lasts
    ``T + case.duration_after_s``. The plant is integrated by RK4 at :data:`PHYSICS_DT_S`.

Sensors
    The controller reads the CoM position and velocity exactly and the fluid velocity with white
    Gaussian noise of :data:`FLUID_SENSOR_NOISE_MPS` (seeded by ``case.seed``), every
    :data:`CONTROL_DT_S`; its ground point is held between samples.

Controller (on the believed model)
    The controller's pendulum has ``m' = added_mass_scale m'_true``, ``X_u, X_u|u| = damping_scale``
    times the true ones and ``lambda = buoyancy_scale lambda_true`` (a believed ``lambda > 1`` is
    impossible, ``1 - rho/rho_body <= 1``, and raises :class:`~aquawalk.errors.ParameterError`).
    It asks for the CoM acceleration ``a* = -KP (x - x_target) - KD xdot`` and commands the ground
    point that produces it on its own model, i.e. the believed Uzmp of that motion (Eq 8)::

        p = x - z (m + m'_b) a* / (m g lambda_b) + z D_b(v_seen - xdot) / (m g lambda_b)

    clipped to the support interval ``[support_min, support_max]``: the stance foot,
    ``+- FOOT_HALF_LENGTH_M`` about x = 0, until a reaction step adds the second foot.

    * ``reaction = false``: the controller ignores the fluid sensor (``v_seen = 0``) and keeps
      ``x_target = 0`` (the nominal point, the foot's centre); the Uzmp reference is 0; no step.
    * ``reaction = true`` (Sec 2.3): once ``|v_meas| > DETECTION_THRESHOLD_MPS`` the controller takes
      the signed extreme of ``v_meas`` over the next :data:`REACTION_WINDOW_S` (0.5 s, as the paper),
      and the Uzmp reference becomes ``Uzmp_aux(v_extreme)`` (Eq 14, believed model): a running
      extreme inside the window, frozen after. At the end of the window the robot steps back once:
      the other foot lands centred on the reference, at most :data:`MAX_STEP_M` from the stance
      foot, and the robot stays in double support, so the support interval spans both feet. With
      the reaction on, the controller uses the sensed current throughout: ``v_seen = v_meas`` and
      ``x_target = ref - Uzmp_aux(v_meas)``, the CoM position that puts the Uzmp on the reference
      under the current it sees (Eq 13); once the push is over the CoM settles over the reference.

Outcome
    ``fell`` when the CoM leaves the capture region, the support interval widened by
    :data:`CAPTURE_MARGIN_M` on each side (past it the ground point can no longer stop the CoM
    before the legs run out of reach); ``fall_reason = "capture_region"``. ``recovered_at_s``: the
    first time (from the start of the push) after which, to the end of the run,
    ``|xdot| < RECOVERED_SPEED_MPS`` and ``|Uzmp - ref| < RECOVERED_UZMP_ERROR_M``; None if never.
    ``step_back_m``: signed x position of the stepping foot's centre relative to the stance foot
    (negative: a step back along -x; 0 without a step). ``max_uzmp_error_m``: largest
    ``|Uzmp - ref|``, the plant's Uzmp being the ground point it stands on. The pendulum has no foot
    to slide: ``max_slip_m = 0``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..compiled import kernel
from ..errors import ParameterError, SimulationError
from ..files import write_columns_csv
from ..hydro import UnderwaterPendulum
from ..params import Params
from ..water.law import drag
from .case import Case

FloatArray = NDArray[np.float64]

PHYSICS_DT_S = 0.002
CONTROL_DT_S = 0.01
FLUID_SENSOR_NOISE_MPS = 0.005
DETECTION_THRESHOLD_MPS = 0.02
REACTION_WINDOW_S = 0.5
FOOT_HALF_LENGTH_M = 0.05
MAX_STEP_M = 0.25
CAPTURE_MARGIN_M = 0.1
RECOVERED_SPEED_MPS = 0.01
RECOVERED_UZMP_ERROR_M = 0.02
#: CoM feedback gains of the controller: a critically damped 2 rad/s loop (1/s^2, 1/s).
KP_PER_S2 = 4.0
KD_PER_S = 4.0


@dataclasses.dataclass(frozen=True)
class PushTrajectory:
    """One push on the pendulum, sampled at the control rate: named arrays, SI units."""

    t: FloatArray
    x: FloatArray
    xd: FloatArray
    uzmp: FloatArray
    uzmp_ref: FloatArray
    support_min: FloatArray
    support_max: FloatArray
    v_fluid: FloatArray
    v_measured: FloatArray
    fell: bool
    fall_time_s: float | None
    step_back_m: float

    def to_csv(self, path: str | Path) -> Path:
        cols = ("t", "x", "xd", "uzmp", "uzmp_ref", "support_min", "support_max", "v_fluid", "v_measured")
        return write_columns_csv(path, cols, [getattr(self, c) for c in cols])


def believed_model(true: UnderwaterPendulum, case: Case) -> UnderwaterPendulum:
    """The controller's pendulum: true parameters times the case's scales."""
    lam = true.buoyancy_factor * case.buoyancy_scale
    if lam > 1.0:
        raise ParameterError(
            "sweep.buoyancy_scale",
            case.buoyancy_scale,
            f"gives a believed buoyancy factor {lam:.4g} > 1 (true {true.buoyancy_factor:g}); "
            f"must be <= {1.0 / true.buoyancy_factor:.4g}",
        )
    return dataclasses.replace(
        true,
        added_mass=true.added_mass * case.added_mass_scale,
        linear_damping=true.linear_damping * case.damping_scale,
        quadratic_damping=true.quadratic_damping * case.damping_scale,
        buoyancy_factor=lam,
    )


def push_velocity(t: float, peak_mps: float, duration_s: float) -> float:
    """The push: ``peak sin^2(pi t / T)`` on ``[0, T]``, zero elsewhere (m/s)."""
    if 0.0 <= t <= duration_s:
        return peak_mps * math.sin(math.pi * t / duration_s) ** 2
    return 0.0


def simulate_push(case: Case, params: Params) -> PushTrajectory:
    """Run one push on the UIP with the controller described in the module docstring."""
    true = UnderwaterPendulum.from_params(params)
    bel = believed_model(true, case)
    z = true.com_height
    m_t, w_t = true.apparent_mass_kg, true.net_weight_n
    xu_t, xuu_t = true.linear_damping, true.quadratic_damping
    m_b, w_b = bel.apparent_mass_kg, bel.net_weight_n
    xu_b, xuu_b = bel.linear_damping, bel.quadratic_damping
    peak, dur = case.peak_velocity_mps, case.duration_s

    t_end = dur + case.duration_after_s
    n = math.ceil(t_end / CONTROL_DT_S - 1e-9) + 1
    sub = round(CONTROL_DT_S / PHYSICS_DT_S)
    h = CONTROL_DT_S / sub
    rng = np.random.default_rng(case.seed)
    noise = rng.normal(0.0, FLUID_SENSOR_NOISE_MPS, size=n)

    t_log = np.arange(n, dtype=np.float64) * CONTROL_DT_S
    logs = np.zeros((8, n))
    f = float
    status, last, fall_k, step_back, bad = _push_loop(
        f(z),
        f(m_t),
        f(w_t),
        f(xu_t),
        f(xuu_t),
        f(m_b),
        f(w_b),
        f(xu_b),
        f(xuu_b),
        f(peak),
        f(dur),
        bool(case.reaction),
        int(sub),
        f(h),
        noise,
        logs,
    )
    if status == _NOT_FINITE:
        x, xd, p = (float(v) for v in bad)
        raise SimulationError("pendulum state is not finite", last * CONTROL_DT_S, {"x": x, "xd": xd, "p": p})
    fell = status == _FELL
    fall_time = fall_k * CONTROL_DT_S if fell else None
    x_log, xd_log, p_log, ref_log, lo_log, hi_log, v_log, vm_log = logs
    s = slice(0, last + 1)
    return PushTrajectory(
        t=t_log[s],
        x=x_log[s],
        xd=xd_log[s],
        uzmp=p_log[s],
        uzmp_ref=ref_log[s],
        support_min=lo_log[s],
        support_max=hi_log[s],
        v_fluid=v_log[s],
        v_measured=vm_log[s],
        fell=fell,
        fall_time_s=fall_time,
        step_back_m=step_back,
    )


_RUNNING, _FELL, _NOT_FINITE = 0, 1, 2


@kernel
def _push_loop(
    z: float,
    m_t: float,
    w_t: float,
    xu_t: float,
    xuu_t: float,
    m_b: float,
    w_b: float,
    xu_b: float,
    xuu_b: float,
    peak: float,
    dur: float,
    reaction: bool,
    sub: int,
    h: float,
    noise: FloatArray,
    logs: FloatArray,
) -> tuple[int, int, int, float, tuple[float, float, float]]:
    """The control loop of :func:`simulate_push` (module docstring), compiled (:mod:`aquawalk.compiled`).

    ``m_*`` apparent masses (kg), ``w_*`` net weights (N), ``xu_*``/``xuu_*`` the damping of Eq 5
    (kg/s, kg/m), ``_t`` the true plant's, ``_b`` the believed model's; ``z`` the CoM height (m); the
    push ``peak`` (m/s) over ``dur`` (s); ``sub`` RK4 steps of ``h`` (s) a control period; ``noise`` the
    fluid sensor's noise per period (m/s). Fills ``logs`` (x, xd, Uzmp, its reference, support min
    and max, true and measured fluid velocity, one column per period) and returns ``(status, last
    period, fall period, step back (m), (x, xd, p) at a non-finite state)``.
    """
    n = noise.shape[0]
    x, xd, ref = 0.0, 0.0, 0.0
    h2, h6, zm = h / 2, h / 6, z * m_t
    lo, hi = -FOOT_HALF_LENGTH_M, FOOT_HALF_LENGTH_M
    detected = False
    detected_at = 0.0
    v_extreme = 0.0
    stepped = False
    step_back = 0.0
    for k in range(n):
        t = k * CONTROL_DT_S
        v_true = peak * math.sin(math.pi * t / dur) ** 2 if 0.0 <= t <= dur else 0.0  # push_velocity()
        v_meas = v_true + noise[k]
        v_seen = 0.0
        x_target = 0.0
        if reaction:
            if not detected and abs(v_meas) > DETECTION_THRESHOLD_MPS:
                detected, detected_at = True, t
            if detected and t <= detected_at + REACTION_WINDOW_S + 1e-12:
                if abs(v_meas) > abs(v_extreme):
                    v_extreme = v_meas
                ref = z * drag(v_extreme, xu_b, xuu_b) / w_b  # Uzmp_aux, Eq 14
            if detected and not stepped and t >= detected_at + REACTION_WINDOW_S - 1e-12:
                step_back = max(-MAX_STEP_M, min(MAX_STEP_M, ref))
                lo, hi = min(lo, step_back - FOOT_HALF_LENGTH_M), max(hi, step_back + FOOT_HALF_LENGTH_M)
                stepped = True
            v_seen = v_meas
            x_target = ref - z * drag(v_seen, xu_b, xuu_b) / w_b
        a_star = -KP_PER_S2 * (x - x_target) - KD_PER_S * xd
        vr_b = v_seen - xd
        p_des = x - z * m_b * a_star / w_b + z * drag(vr_b, xu_b, xuu_b) / w_b
        p = max(lo, min(hi, p_des))

        logs[0, k], logs[1, k], logs[2, k], logs[3, k] = x, xd, p, ref
        logs[4, k], logs[5, k], logs[6, k], logs[7, k] = lo, hi, v_true, v_meas
        if not (math.isfinite(x) and math.isfinite(xd)):
            return _NOT_FINITE, k, k, step_back, (x, xd, p)
        if x < lo - CAPTURE_MARGIN_M or x > hi + CAPTURE_MARGIN_M:
            return _FELL, k, k, step_back, (x, xd, p)
        if k == n - 1:
            break
        # RK4 on the true plant (Eq 5-6), ground point held; its acceleration
        #   xdd = (W (x - p) + z D(v - xd)) / (z (m + m')),  D(u) = (X_u + X_u|u| |u|) u (Eq 4: drag)
        # with push_velocity() written inline (the same arithmetic, in the same order)
        for j in range(sub):
            tj = t + j * h
            tb, tc = tj + h2, tj + h
            va = peak * math.sin(math.pi * tj / dur) ** 2 if 0.0 <= tj <= dur else 0.0
            vb = peak * math.sin(math.pi * tb / dur) ** 2 if 0.0 <= tb <= dur else 0.0
            vc = peak * math.sin(math.pi * tc / dur) ** 2 if 0.0 <= tc <= dur else 0.0
            k1x = xd
            vr = va - xd
            k1v = (w_t * (x - p) + z * drag(vr, xu_t, xuu_t)) / zm
            k2x = xd + h2 * k1v
            vr = vb - k2x
            k2v = (w_t * ((x + h2 * k1x) - p) + z * drag(vr, xu_t, xuu_t)) / zm
            k3x = xd + h2 * k2v
            vr = vb - k3x
            k3v = (w_t * ((x + h2 * k2x) - p) + z * drag(vr, xu_t, xuu_t)) / zm
            k4x = xd + h * k3v
            vr = vc - k4x
            k4v = (w_t * ((x + h * k3x) - p) + z * drag(vr, xu_t, xuu_t)) / zm
            x += h6 * (k1x + 2 * k2x + 2 * k3x + k4x)
            xd += h6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return _RUNNING, n - 1, -1, step_back, (x, xd, 0.0)


def recovered_time(traj: PushTrajectory) -> float | None:
    """First time after which speed and Uzmp error stay under the thresholds to the end (s)."""
    if traj.fell:
        return None
    ok = (np.abs(traj.xd) < RECOVERED_SPEED_MPS) & (
        np.abs(traj.uzmp - traj.uzmp_ref) < RECOVERED_UZMP_ERROR_M
    )
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    first = 0 if bad.size == 0 else int(bad[-1]) + 1
    return float(traj.t[first])


def run_pendulum_case(case: Case, params: Params) -> dict[str, Any]:
    """Scenario function ``(case, params) -> outcome columns`` of the reduced model."""
    start = time.perf_counter()
    traj = simulate_push(case, params)
    return {
        "fell": traj.fell,
        "fall_reason": "capture_region" if traj.fell else None,
        "recovered_at_s": recovered_time(traj),
        "step_back_m": traj.step_back_m,
        "max_uzmp_error_m": float(np.max(np.abs(traj.uzmp - traj.uzmp_ref))),
        "max_slip_m": 0.0,
        "wall_time_s": time.perf_counter() - start,
    }


def check_pendulum_sweep(config: Any) -> None:
    """Raise now what every case of some model setting of the sweep ``config`` would raise.

    The true pendulum and each believed one (every added-mass, damping and buoyancy scale swept)
    are built as :func:`simulate_push` builds them.
    """
    if any(v != 0.0 for v in config.walk_speed_mps):
        raise ParameterError(
            "sweep.walk_speed_mps", list(config.walk_speed_mps), "must be [0.0] for scenario 'pendulum'"
        )
    if any(config.thrust):
        raise ParameterError(
            "sweep.thrust", list(config.thrust), "must be [false] for scenario 'pendulum' (no thrusters)"
        )
    true = UnderwaterPendulum.from_params(config.params)
    template = Case("pendulum", 0.0, 1.0, 1.0, 1.0, 1.0, False, 0, 0.0, "")
    for ms in config.added_mass_scale:
        for ds in config.damping_scale:
            for bs in config.buoyancy_scale:
                case = dataclasses.replace(template, added_mass_scale=ms, damping_scale=ds, buoyancy_scale=bs)
                believed_model(true, case)
