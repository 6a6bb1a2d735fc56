"""Run a pattern generator over a whole reference: the offline plan (Fig 20, 26).

:func:`run_planner` drives a :class:`~aquawalk.planning.planner.Planner` sample by sample,
exactly as a control loop would (state in, jerk out, exact zero-order-hold step), into
preallocated arrays; the reference is held at its last value past the end.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from ..files import write_columns_csv
from .planner import FloatArray, Planner

#: columns always written by :meth:`Plan.to_csv`, in order
BASE_COLUMNS = ("t", "x", "xd", "xdd", "jerk", "uzmp", "uzmp_ref")
GAIT_COLUMNS = (
    "foot_1_x",
    "foot_1_z",
    "foot_2_x",
    "foot_2_z",
    "support_lower",
    "support_upper",
)
FLUID_COLUMNS = ("v_fluid", "uzmp_aux", "uzmp_aux_ref")


@dataclasses.dataclass(frozen=True)
class Plan:
    """A planned CoM trajectory with its Uzmp and reference, SI units, sampled at ``t``.

    ``uzmp`` is the planner model's linearized Uzmp (Eq 9 with its affine term) of the planned
    state; ``update_latency_us`` the wall time of each planner update; ``violation`` the largest
    constraint violation of each update (0 when unconstrained or satisfied).
    """

    method: str
    dt_s: float
    t: FloatArray
    x: FloatArray
    xd: FloatArray
    xdd: FloatArray
    jerk: FloatArray
    uzmp: FloatArray
    uzmp_ref: FloatArray
    update_latency_us: FloatArray
    violation: FloatArray
    extra: dict[str, FloatArray] = dataclasses.field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    def columns(self) -> dict[str, FloatArray]:
        cols = {c: np.asarray(getattr(self, c)) for c in BASE_COLUMNS}
        for group in (GAIT_COLUMNS, FLUID_COLUMNS):
            for c in group:
                if c in self.extra:
                    cols[c] = self.extra[c]
        for c, v in self.extra.items():
            cols.setdefault(c, v)
        return cols

    def to_csv(self, path: str | Path) -> Path:
        cols = self.columns()
        return write_columns_csv(path, list(cols), list(cols.values()))

    def summary(self) -> dict[str, float | int | str]:
        """The numbers of ``aquawalk plan --json`` (SI units in the key names)."""
        err = self.uzmp - self.uzmp_ref
        speed = np.abs(self.xd)
        return {
            "method": self.method,
            "dt_s": self.dt_s,
            "n_samples": self.n_samples,
            "uzmp_rms_error_m": float(np.sqrt(np.mean(err * err))),
            "max_abs_uzmp_error_m": float(np.max(np.abs(err))),
            "mean_com_speed_mps": float(np.mean(speed)),
            "max_com_speed_mps": float(np.max(speed)),
            "step_latency_us_median": float(np.median(self.update_latency_us)),
        }


def padded(values: FloatArray, length: int) -> FloatArray:
    """``values`` followed by its last value up to ``length`` samples (one allocation)."""
    out = np.empty(max(length, values.size))
    out[: values.size] = values
    out[values.size :] = values[-1]
    return out


def run_planner(
    planner: Planner,
    t: FloatArray,
    uzmp_ref: FloatArray,
    support_lower: FloatArray | None = None,
    support_upper: FloatArray | None = None,
    start_state: FloatArray | None = None,
    extra: dict[str, FloatArray] | None = None,
) -> Plan:
    """Plan over the reference ``uzmp_ref`` sampled at ``t`` (spacing ``planner.dt``).

    Starts from ``start_state`` (default: at rest at ``x = 0``) after ``planner.reset``;
    the support bounds, when given, feed the constrained MPC.
    """
    n = t.size
    w = planner.window_length
    ref = padded(uzmp_ref, n + w)
    lo = padded(support_lower, n + w) if support_lower is not None else None
    hi = padded(support_upper, n + w) if support_upper is not None else None
    states = np.empty((n, 3))
    jerk = np.empty(n)
    uzmp = np.empty(n)
    latency = np.empty(n)
    violation = np.empty(n)
    s = np.zeros(3) if start_state is None else np.array(start_state, dtype=float)
    planner.reset(s)
    clock = time.perf_counter_ns
    for k in range(n):
        states[k] = s
        uzmp[k] = planner.output(s)
        win = ref[k : k + w]
        t0 = clock()
        if lo is None or hi is None:
            u = planner.update(s, win)
        else:
            u = planner.update(s, win, lo[k : k + w], hi[k : k + w])
        latency[k] = (clock() - t0) * 1e-3
        violation[k] = planner.last_violation
        jerk[k] = u
        planner.propagate(s, u, s)
    return Plan(
        method=planner.method,
        dt_s=planner.dt,
        t=t,
        x=states[:, 0].copy(),
        xd=states[:, 1].copy(),
        xdd=states[:, 2].copy(),
        jerk=jerk,
        uzmp=uzmp,
        uzmp_ref=np.asarray(uzmp_ref, dtype=float),
        update_latency_us=latency,
        violation=violation,
        extra=dict(extra or {}),
    )


def time_grid(t_start_s: float, t_end_s: float, dt: float) -> FloatArray:
    """Samples ``t_start, t_start + dt, ...`` up to and including ``t_end`` (within dt/1000)."""
    n = int(np.floor((t_end_s - t_start_s) / dt + 1e-3)) + 1
    return np.asarray(t_start_s + dt * np.arange(n))
