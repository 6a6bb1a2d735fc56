"""Measures of a closed-loop run computed from its log (SI units)."""

from __future__ import annotations

import math

import numpy as np

from ..robot import ACTUATOR_NAMES
from .runner import LoopRun, RunLog
from .smoothing import smoothed

__all__ = [
    "joint_rms_error",
    "run_summary",
    "smoothed",
    "touchdowns",
    "uzmp_inside_support_fraction",
    "uzmp_rms_error",
]


def joint_rms_error(log: RunLog) -> dict[str, float]:
    """RMS of reference minus measured position per actuator (rad for Q, m for L)."""
    return {n: float(np.sqrt(np.mean((log[f"{n}_ref"] - log[n]) ** 2))) for n in ACTUATOR_NAMES}


def uzmp_inside_support_fraction(log: RunLog) -> float:
    """Fraction of samples with a foot on the floor whose Uzmp (Eq 8 of the true trunk motion and
    current) lies between the rearmost heel and the foremost toe of the feet in contact."""
    lo, hi, u = log["support_true_lower"], log["support_true_upper"], log["uzmp_true"]
    on = np.isfinite(lo) & np.isfinite(hi) & np.isfinite(u)
    if not np.any(on):
        return math.nan
    return float(np.mean((u[on] >= lo[on]) & (u[on] <= hi[on])))


def uzmp_rms_error(log: RunLog) -> float:
    """RMS of the true Uzmp (Eq 8) minus the controller's Uzmp reference, m."""
    e = log["uzmp_true"] - log["uzmp_ref"]
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e * e))) if e.size else math.nan


def touchdowns(log: RunLog) -> int:
    """Number of swings ended by a touch-down (the controller's stance flag rising)."""
    n = 0
    for i in (1, 2):
        s = log[f"foot_{i}_stance"] > 0.5
        # from the second period on: the first readings after a reset carry no contact force yet
        n += int(np.count_nonzero(s[2:] & ~s[1:-1]))
    return n


def run_summary(run: LoopRun) -> dict[str, object]:
    """The fields every experiment reports about its run."""
    return {
        "fell": run.fell,
        "fall_reason": run.fall_reason,
        "fall_message": run.fall_message,
        "duration_s": run.duration_s,
        "max_foot_slip_m": run.max_foot_slip_m,
        "real_time_factor": run.real_time_factor,
    }


#: the measured centre of pressure counts as inside the soles only this far from their edges, m
COP_EDGE_MARGIN_M = 0.005


def cop_margin(log: RunLog) -> np.ndarray:
    """Per sample: distance (m) of the measured CoP inside the span of the loaded heel and toe
    points (negative outside); NaN where no point is loaded."""
    lo, hi, c = log["support_true_lower"], log["support_true_upper"], log["cop_x"]
    with np.errstate(invalid="ignore"):
        return np.asarray(np.minimum(c - lo, hi - c))


def cop_inside_support_fraction(log: RunLog) -> float:
    """Share of loaded samples whose measured centre of pressure (the load cells) lies inside the
    soles in contact, at least :data:`COP_EDGE_MARGIN_M` from their edges."""
    m = cop_margin(log)
    m = m[np.isfinite(m)]
    return float(np.mean(m >= COP_EDGE_MARGIN_M)) if m.size else math.nan


def min_cop_margin_m(log: RunLog) -> float:
    """Smallest distance of the measured CoP inside the loaded soles over the run, m (negative: outside)."""
    m = cop_margin(log)
    m = m[np.isfinite(m)]
    return float(m.min()) if m.size else math.nan


def com_estimate_rms_error(log: RunLog) -> float:
    """RMS of the controller's estimated centre of mass (``com_x_est``) against the twin's (``x``),
    m, over the periods with an estimate (NaN: none; a remote controller sends none)."""
    e = log["com_x_est"] - log["x"]
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e * e))) if e.size else math.nan


def balance_metrics(log: RunLog, mount: str) -> dict[str, object]:
    """The centre-of-pressure, pitch and (boom mount) boom-moment measures of a run."""
    pitch = log["pitch"]
    pitch = pitch[np.isfinite(pitch)]
    out: dict[str, object] = {
        "mount": mount,
        "cop_inside_support_fraction": cop_inside_support_fraction(log),
        "min_cop_margin_m": min_cop_margin_m(log),
        "pitch_rms_rad": float(np.sqrt(np.mean(pitch**2))) if pitch.size else math.nan,
        "max_abs_pitch_rad": float(np.abs(pitch).max()) if pitch.size else math.nan,
        "com_estimate_rms_error_m": com_estimate_rms_error(log),
    }
    if mount == "boom":
        b = log["boom_pitch_moment"]
        b = b[np.isfinite(b)]
        out["boom_pitch_moment_rms_nm"] = float(np.sqrt(np.mean(b**2))) if b.size else math.nan
        out["boom_pitch_moment_max_nm"] = float(np.abs(b).max()) if b.size else math.nan
    return out
