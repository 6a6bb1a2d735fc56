"""Added mass from free-decay tests: the small-oscillation method of paper section 2.5.1.

A body of mass m hangs on a spring of stiffness K in water and is released. Its displacement is
a damped cosine (Eq 20, written here with the natural frequency in the exponent; the paper
prints ``e^(-zeta w_d t)``, which differs from it by the factor sqrt(1 - zeta^2))::

    y(t) = A exp(-zeta w_n t) cos(w_d t + phi) + c                       (Eq 20)
    w_d  = w_n sqrt(1 - zeta^2)                                          (Eq 21)
    w_n  = sqrt(K / (m + m'))   =>   m' = K / w_n^2 - m                  (Eq 23)
    C_m  = m' / (rho V)                                                  (Eq 19)

The fit is robust to an unknown offset ``c``, phase ``phi``, start time and noise:

1. the frequency from zero crossings of the centred record (with a noise hysteresis), checked
   against the peak of its spectrum;
2. the decay rate from the logarithmic decrement of the half-cycle peaks;
3. amplitude, phase and offset from a linear least-squares fit with those two fixed;
4. all five parameters by :func:`scipy.optimize.least_squares` (soft-L1 loss scaled to the
   noise, so a few outliers do not pull the fit), standard errors from its Jacobian.

A record that does not oscillate, holds fewer than two cycles, grows, or is overdamped is a
:class:`~aquawalk.errors.DataError` naming the file.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from ..errors import DataError, ParameterError
from ..files import write_text_atomic
from .io import DecayRecord

FloatArray = NDArray[np.float64]

#: Fewest full cycles a record must hold.
MIN_CYCLES = 2.0
#: Largest damping ratio accepted: above it the record is treated as overdamped.
MAX_DAMPING_RATIO = 0.9
#: Smallest share of the variance of y the damped cosine must explain.
MIN_R_SQUARED = 0.5


@dataclasses.dataclass(frozen=True)
class FreeDecayFit:
    """The fitted damped cosine of one record (Eq 20-21); time measured from ``start_time_s``."""

    amplitude_m: float
    damping_ratio: float
    damped_frequency_rad_s: float
    phase_rad: float
    offset_m: float
    start_time_s: float
    r_squared: float
    residual_std_m: float
    damping_ratio_stderr: float
    damped_frequency_stderr_rad_s: float
    cycles: float
    n_samples: int

    @property
    def natural_frequency_rad_s(self) -> float:
        """w_n = w_d / sqrt(1 - zeta^2) (Eq 21)."""
        return self.damped_frequency_rad_s / math.sqrt(1.0 - self.damping_ratio**2)

    @property
    def natural_frequency_stderr_rad_s(self) -> float:
        """Standard error of w_n, dominated by that of w_d for small zeta."""
        z = self.damping_ratio
        s = math.sqrt(1.0 - z * z)
        dwd = self.damped_frequency_stderr_rad_s / s
        dz = self.damped_frequency_rad_s * z / s**3 * self.damping_ratio_stderr
        return math.hypot(dwd, dz)

    def evaluate(self, t_s: ArrayLike) -> FloatArray:
        """The fitted y(t) in m at times ``t_s`` (s, same clock as the record)."""
        t = np.asarray(t_s, dtype=float) - self.start_time_s
        sigma = self.damping_ratio * self.natural_frequency_rad_s
        out: FloatArray = (
            self.amplitude_m * np.exp(-sigma * t) * np.cos(self.damped_frequency_rad_s * t + self.phase_rad)
            + self.offset_m
        )
        return out

    def envelope(self, t_s: ArrayLike) -> FloatArray:
        """The decay envelope A exp(-zeta w_n t) in m (about the offset)."""
        t = np.asarray(t_s, dtype=float) - self.start_time_s
        out: FloatArray = self.amplitude_m * np.exp(-self.damping_ratio * self.natural_frequency_rad_s * t)
        return out


def added_mass_from_frequency(
    natural_frequency_rad_s: float, spring_stiffness_n_m: float, mass_kg: float
) -> float:
    """m' = K / w_n^2 - m (Eq 23), in kg."""
    return spring_stiffness_n_m / natural_frequency_rad_s**2 - mass_kg


def added_mass_coefficient(added_mass_kg: float, density_kg_m3: float, volume_m3: float) -> float:
    """C_m = m' / (rho V) (Eq 19)."""
    return added_mass_kg / (density_kg_m3 * volume_m3)


def fit_free_decay(record: DecayRecord) -> FreeDecayFit:
    """Fit y = A exp(-zeta w_n t) cos(w_d t + phi) + c to one free-decay record (Eq 20-21)."""
    src = record.source
    t0 = float(record.t_s[0])
    t = record.t_s - t0
    y = record.y_m
    duration = float(t[-1])
    span = float(np.ptp(y))
    if span == 0.0:
        raise DataError(src, "y is constant: the record does not oscillate")
    noise = _noise_std(t, y)
    c0 = float(np.mean(y))
    crossings = _zero_crossings(t, y - c0, 3.0 * noise)
    n_cross = crossings.size
    if n_cross <= 1:
        raise DataError(
            src,
            f"the record does not oscillate (overdamped or no free vibration): y crosses its mean "
            f"{n_cross} time(s); a free decay needs at least 4 crossings (two cycles)",
        )
    if n_cross < 4:
        raise DataError(
            src,
            f"fewer than two cycles: y crosses its mean {n_cross} times in {duration:.3g} s; "
            f"record at least two full cycles (4 crossings)",
        )
    half_period = float(crossings[-1] - crossings[0]) / (n_cross - 1)
    wd0 = math.pi / half_period
    sigma0 = _log_decrement_rate(t, y - c0, crossings)
    params0 = _linear_start(t, y, sigma0, wd0)
    lower = np.array([0.0, -0.5, 0.3 * wd0, -np.inf, -np.inf])
    upper = np.array([np.inf, 0.999, 3.0 * wd0, np.inf, np.inf])
    params0 = np.clip(params0, lower + 1e-12, upper - 1e-12)
    f_scale = max(3.0 * noise, 1e-9 * span)
    try:
        sol = least_squares(
            _residual,
            params0,
            jac=_jacobian,
            bounds=(lower, upper),
            args=(t, y),
            loss="soft_l1",
            f_scale=f_scale,
            x_scale="jac",
            max_nfev=2000,
        )
    except (ValueError, np.linalg.LinAlgError) as err:
        raise DataError(src, f"the damped-cosine fit failed ({err})") from err
    if not sol.success:
        raise DataError(src, f"the damped-cosine fit did not converge ({sol.message})")
    amp, zeta, wd, phi, c = (float(v) for v in sol.x)
    resid = _residual(sol.x, t, y)
    ss_res = float(resid @ resid)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot
    if r2 < MIN_R_SQUARED:
        raise DataError(
            src,
            f"non-oscillating record: a damped cosine explains only {100 * r2:.0f} % of the variance of y "
            f"(need at least {100 * MIN_R_SQUARED:.0f} %)",
        )
    if zeta <= 0.0:
        raise DataError(
            src, f"the amplitude does not decay (fitted zeta = {zeta:.4g}): not a free-decay record"
        )
    if zeta >= MAX_DAMPING_RATIO:
        raise DataError(
            src,
            f"overdamped record: fitted zeta = {zeta:.3g} (a free decay needs zeta < {MAX_DAMPING_RATIO})",
        )
    cycles = wd * duration / (2.0 * math.pi)
    if cycles < MIN_CYCLES:
        raise DataError(
            src, f"fewer than two cycles: {cycles:.2f} cycles of w_d = {wd:.4g} rad/s in {duration:.3g} s"
        )
    dof = max(t.size - 5, 1)
    s2 = ss_res / dof
    jac = _jacobian(sol.x, t, y)
    try:
        cov = np.linalg.inv(jac.T @ jac) * s2
        se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        se = np.full(5, math.nan)
    phi = math.atan2(math.sin(phi), math.cos(phi))
    return FreeDecayFit(
        amplitude_m=amp,
        damping_ratio=zeta,
        damped_frequency_rad_s=wd,
        phase_rad=phi,
        offset_m=c,
        start_time_s=t0,
        r_squared=r2,
        residual_std_m=math.sqrt(s2),
        damping_ratio_stderr=float(se[1]),
        damped_frequency_stderr_rad_s=float(se[2]),
        cycles=cycles,
        n_samples=int(t.size),
    )


def _model_parts(p: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    _, zeta, wd, phi, _ = p
    s = math.sqrt(1.0 - zeta * zeta)
    sigma = zeta * wd / s
    env = np.exp(-sigma * t)
    arg = wd * t + phi
    return env, np.cos(arg), np.sin(arg), sigma


def _residual(p: FloatArray, t: FloatArray, y: FloatArray) -> FloatArray:
    env, cos, _, _ = _model_parts(p, t)
    out: FloatArray = p[0] * env * cos + p[4] - y
    return out


def _jacobian(p: FloatArray, t: FloatArray, y: FloatArray) -> FloatArray:
    amp, zeta, wd, _, _ = p
    env, cos, sin, _ = _model_parts(p, t)
    s = math.sqrt(1.0 - zeta * zeta)
    dsigma_dzeta = wd / s**3
    dsigma_dwd = zeta / s
    j = np.empty((t.size, 5))
    j[:, 0] = env * cos
    j[:, 1] = -amp * t * dsigma_dzeta * env * cos
    j[:, 2] = -amp * t * dsigma_dwd * env * cos - amp * env * sin * t
    j[:, 3] = -amp * env * sin
    j[:, 4] = 1.0
    return j


def _noise_std(t: FloatArray, y: FloatArray) -> float:
    """Noise level from the second differences (a smooth signal barely moves them)."""
    if y.size < 5:
        return 0.0
    d2 = y[2:] - 2.0 * y[1:-1] + y[:-2]
    mad = float(np.median(np.abs(d2 - np.median(d2))))
    return 1.4826 * mad / math.sqrt(6.0)


def _zero_crossings(t: FloatArray, yc: FloatArray, band: float) -> FloatArray:
    """Times where ``yc`` changes sign, counting a change only once it leaves the band ±``band``."""
    state = 0
    last_zero = 0.0
    times = np.empty(yc.size)
    n = 0
    for i in range(yc.size):
        v = yc[i]
        if i > 0 and (yc[i - 1] <= 0.0) != (v <= 0.0):
            # linear interpolation of the zero between samples i-1 and i
            a, b = yc[i - 1], v
            last_zero = float(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b)) if a != b else float(t[i])
        if v > band and state <= 0:
            if state < 0:
                times[n] = last_zero
                n += 1
            state = 1
        elif v < -band and state >= 0:
            if state > 0:
                times[n] = last_zero
                n += 1
            state = -1
    return times[:n].copy()


def _log_decrement_rate(t: FloatArray, yc: FloatArray, crossings: FloatArray) -> float:
    """Decay rate sigma = zeta w_n (1/s) from the peaks of |y| between crossings."""
    peaks_t = np.empty(crossings.size - 1)
    peaks_a = np.empty(crossings.size - 1)
    for k in range(crossings.size - 1):
        sel = (t >= crossings[k]) & (t < crossings[k + 1])
        i = int(np.argmax(np.abs(yc[sel])))
        peaks_t[k] = t[sel][i]
        peaks_a[k] = abs(yc[sel][i])
    good = peaks_a > 0.0
    if good.sum() < 2:
        return 0.0
    slope = float(np.polyfit(peaks_t[good], np.log(peaks_a[good]), 1)[0])
    return max(-slope, 0.0)


def _linear_start(t: FloatArray, y: FloatArray, sigma: float, wd: float) -> FloatArray:
    """Amplitude, phase and offset by linear least squares with sigma and w_d fixed."""
    env = np.exp(-sigma * t)
    design = np.column_stack([env * np.cos(wd * t), env * np.sin(wd * t), np.ones_like(t)])
    (a, b, c), *_ = np.linalg.lstsq(design, y, rcond=None)
    zeta = sigma / math.hypot(sigma, wd)
    # a cos + b sin = A cos(wd t + phi) with A cos phi = a, -A sin phi = b
    return np.array([math.hypot(a, b), zeta, wd, math.atan2(-b, a), c])


# ---------------------------------------------------------------------------------------------
# Several trials: Eq 23 and Eq 19 per trial, and their statistics (Fig 16)


@dataclasses.dataclass(frozen=True)
class AddedMassTrial:
    """One trial: its fit, m' (Eq 23) and, with a volume, C_m (Eq 19)."""

    file: str
    fit: FreeDecayFit
    added_mass_kg: float
    added_mass_stderr_kg: float
    added_mass_coefficient: float | None

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "damping_ratio": self.fit.damping_ratio,
            "damped_frequency_rad_s": self.fit.damped_frequency_rad_s,
            "natural_frequency_rad_s": self.fit.natural_frequency_rad_s,
            "added_mass_kg": self.added_mass_kg,
            "added_mass_coefficient": self.added_mass_coefficient,
            "r_squared": self.fit.r_squared,
        }


@dataclasses.dataclass(frozen=True)
class AddedMassResult:
    """Added mass identified from several free-decay trials (Eq 19-23, Figs 15-16).

    Standard deviations are over trials (ddof = 1): ``nan`` (JSON null) for one trial.
    """

    trials: tuple[AddedMassTrial, ...]
    spring_stiffness_n_m: float
    mass_kg: float
    volume_m3: float | None
    density_kg_m3: float

    @property
    def added_mass_kg(self) -> FloatArray:
        return np.array([tr.added_mass_kg for tr in self.trials])

    @property
    def added_mass_coefficients(self) -> FloatArray | None:
        if self.volume_m3 is None:
            return None
        return np.array([tr.added_mass_coefficient for tr in self.trials], dtype=float)

    @property
    def mean_added_mass_kg(self) -> float:
        return float(np.mean(self.added_mass_kg))

    @property
    def std_added_mass_kg(self) -> float:
        return _std(self.added_mass_kg)

    @property
    def mean_added_mass_coefficient(self) -> float | None:
        c = self.added_mass_coefficients
        return None if c is None else float(np.mean(c))

    @property
    def std_added_mass_coefficient(self) -> float | None:
        c = self.added_mass_coefficients
        return None if c is None else _std(c)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "trials": [tr.to_json_dict() for tr in self.trials],
            "mean_added_mass_kg": self.mean_added_mass_kg,
            "std_added_mass_kg": self.std_added_mass_kg,
            "mean_added_mass_coefficient": self.mean_added_mass_coefficient,
            "std_added_mass_coefficient": self.std_added_mass_coefficient,
        }

    def to_csv(self, path: str | Path) -> Path:
        """One row per trial, every fitted quantity with its unit in the column name."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        header = (
            "file,damping_ratio,damping_ratio_stderr,damped_frequency_rad_s,damped_frequency_stderr_rad_s,"
            "natural_frequency_rad_s,added_mass_kg,added_mass_stderr_kg,added_mass_coefficient,"
            "amplitude_m,phase_rad,offset_m,r_squared,residual_std_m,cycles"
        )
        lines = [header]
        for tr in self.trials:
            f = tr.fit
            cm = "" if tr.added_mass_coefficient is None else f"{tr.added_mass_coefficient:.9g}"
            values = [
                f.damping_ratio,
                f.damping_ratio_stderr,
                f.damped_frequency_rad_s,
                f.damped_frequency_stderr_rad_s,
                f.natural_frequency_rad_s,
                tr.added_mass_kg,
                tr.added_mass_stderr_kg,
            ]
            tail = [f.amplitude_m, f.phase_rad, f.offset_m, f.r_squared, f.residual_std_m, f.cycles]
            row = [_csv_text(tr.file), *(f"{v:.9g}" for v in values), cm, *(f"{v:.9g}" for v in tail)]
            lines.append(",".join(row))
        write_text_atomic(p, "\n".join(lines) + "\n")
        return p


def check_rig_constants(
    spring_stiffness_n_m: float, mass_kg: float, volume_m3: float | None = None, density_kg_m3: float = 1000.0
) -> None:
    """Raise :class:`ParameterError` unless K > 0, m > 0, V > 0 (if given) and rho > 0, all finite."""
    checks: list[tuple[str, float | None, str]] = [
        ("spring stiffness K", spring_stiffness_n_m, "N/m"),
        ("mass m", mass_kg, "kg"),
        ("volume V", volume_m3, "m^3"),
        ("density rho", density_kg_m3, "kg/m^3"),
    ]
    for name, value, unit in checks:
        if value is None:
            continue
        if not (math.isfinite(value) and value > 0.0):
            raise ParameterError(name, value, f"must be a finite number > 0 ({unit})")


def identify_added_mass(
    records: Sequence[DecayRecord],
    spring_stiffness_n_m: float,
    mass_kg: float,
    volume_m3: float | None = None,
    density_kg_m3: float = 1000.0,
) -> AddedMassResult:
    """Fit every trial and apply Eq 23 (and Eq 19 with a volume); a bad trial names its file."""
    check_rig_constants(spring_stiffness_n_m, mass_kg, volume_m3, density_kg_m3)
    if not records:
        raise ParameterError("records", [], "at least one free-decay record is needed")
    trials = []
    for rec in records:
        fit = fit_free_decay(rec)
        wn = fit.natural_frequency_rad_s
        m_added = added_mass_from_frequency(wn, spring_stiffness_n_m, mass_kg)
        if m_added < 0.0:
            raise DataError(
                rec.source,
                f"fitted added mass m' = {m_added:.4g} kg < 0: "
                f"K/w_n^2 = {spring_stiffness_n_m / wn**2:.4g} kg "
                f"(w_n = {wn:.4g} rad/s) is less than the mass m = {mass_kg:.4g} kg; "
                "check the spring stiffness and the mass",
            )
        se = 2.0 * spring_stiffness_n_m / wn**3 * fit.natural_frequency_stderr_rad_s
        cm = None if volume_m3 is None else added_mass_coefficient(m_added, density_kg_m3, volume_m3)
        trials.append(AddedMassTrial(rec.source, fit, m_added, se, cm))
    return AddedMassResult(tuple(trials), spring_stiffness_n_m, mass_kg, volume_m3, density_kg_m3)


def _std(x: FloatArray) -> float:
    return float(np.std(x, ddof=1)) if x.size > 1 else math.nan


def _csv_text(s: str) -> str:
    return '"' + s.replace('"', '""') + '"' if ("," in s or '"' in s) else s
