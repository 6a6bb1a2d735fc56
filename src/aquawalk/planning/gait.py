"""Footstep plan of a planar biped, its Uzmp reference and support region, and swing trajectories.

The feet start side by side at ``x = 0``. Swing ``i`` (1-based) moves one foot to
``min(i, n_steps - 1) * step_length``, alternating right (first) and left: the first swing puts
a foot one step length ahead, the middle ones move the trailing foot two step lengths, the last
brings it alongside. Phases: ``settle_s`` standing, then for each swing a single support
(``single_support_s``) and a double support (``double_support_s``), then ``settle_s`` standing.

The Uzmp reference is held on the stance foot's centre during single support and moves linearly
to the next stance foot during double support (as in Kajita et al. 2003, Fig 20 of the paper).
A swing foot follows a minimum-jerk curve in x, ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``, and
``z = swing_height * 64 tau^3 (1 - tau)^3`` in z: both with zero velocity and acceleration at
lift-off and touch-down, and the peak height at mid-swing.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..files import write_columns_csv
from ..params import GaitParams
from .planner import FloatArray

LEFT, RIGHT = 0, 1


@dataclasses.dataclass(frozen=True)
class Footstep:
    """One swing: ``foot`` (0 left, 1 right) moves from ``from_x`` to ``to_x`` (m) over [t_lift, t_land]."""

    foot: int
    from_x: float
    to_x: float
    t_lift_s: float
    t_land_s: float


@dataclasses.dataclass(frozen=True)
class GaitSamples:
    """The gait sampled at ``t`` (s): feet (m), contacts, Uzmp reference and support bounds (m)."""

    t: FloatArray
    uzmp_ref: FloatArray
    support_lower: FloatArray
    support_upper: FloatArray
    foot_left_x: FloatArray
    foot_left_z: FloatArray
    foot_right_x: FloatArray
    foot_right_z: FloatArray
    left_contact: NDArrayBool
    right_contact: NDArrayBool

    def to_csv(self, path: str | Path) -> Path:
        cols = [f.name for f in dataclasses.fields(self)]
        return write_columns_csv(path, cols, [getattr(self, c) for c in cols])


NDArrayBool = np.ndarray[tuple[int], np.dtype[np.bool_]]


def min_jerk(tau: FloatArray) -> FloatArray:
    """``10 tau^3 - 15 tau^4 + 6 tau^5`` on [0, 1], clipped outside."""
    s = np.clip(tau, 0.0, 1.0)
    return np.asarray(s**3 * (10.0 - 15.0 * s + 6.0 * s * s))


def swing_height_profile(tau: FloatArray) -> FloatArray:
    """``64 tau^3 (1 - tau)^3``: 0 at the ends with zero slope and curvature, 1 at mid-swing."""
    s = np.clip(tau, 0.0, 1.0)
    return np.asarray(64.0 * s**3 * (1.0 - s) ** 3)


@dataclasses.dataclass(frozen=True)
class Gait:
    """A footstep plan: the swings in time order and the feet's start positions (m)."""

    steps: tuple[Footstep, ...]
    start_left_x: float
    start_right_x: float
    foot_length: float
    swing_height: float
    duration_s: float

    @classmethod
    def from_params(cls, gait: GaitParams, start_x: float = 0.0) -> Gait:
        steps = []
        t = gait.settle_s
        pos = [start_x, start_x]
        for i in range(1, gait.n_steps + 1):
            foot = RIGHT if i % 2 == 1 else LEFT
            to_x = start_x + min(i, gait.n_steps - 1) * gait.step_length
            steps.append(Footstep(foot, pos[foot], to_x, t, t + gait.single_support_s))
            pos[foot] = to_x
            t += gait.single_support_s + gait.double_support_s
        return cls(
            steps=tuple(steps),
            start_left_x=start_x,
            start_right_x=start_x,
            foot_length=gait.foot_length,
            swing_height=gait.swing_height,
            duration_s=t - gait.double_support_s + gait.settle_s if steps else gait.settle_s * 2,
        )

    @classmethod
    def standing(cls, gait: GaitParams, duration_s: float, x: float = 0.0) -> Gait:
        """Feet side by side at ``x`` for ``duration_s``: the base of a reaction step."""
        return cls((), x, x, gait.foot_length, gait.swing_height, duration_s)

    def with_steps(self, extra: tuple[Footstep, ...]) -> Gait:
        """The same plan with more swings (sorted by lift-off); the duration is kept or extended.

        A swing of the plan's that comes after an added one of the same foot starts where that
        foot now is (the added swing's landing, or a later one's): its foothold stays the plan's,
        its start follows the foot, so the foot's reference never jumps at a lift-off."""
        steps = sorted(self.steps + extra, key=lambda s: s.t_lift_s)
        at = {LEFT: self.start_left_x, RIGHT: self.start_right_x}
        moved = {LEFT: False, RIGHT: False}
        for i, st in enumerate(steps):
            if st in extra:
                moved[st.foot] = True
            elif moved[st.foot] and st.from_x != at[st.foot]:
                steps[i] = st = dataclasses.replace(st, from_x=at[st.foot])
            at[st.foot] = st.to_x
        end = max([self.duration_s, *(s.t_land_s for s in extra)])
        return dataclasses.replace(self, steps=tuple(steps), duration_s=end)

    def sample(self, t: ArrayLike) -> GaitSamples:
        """Evaluate the plan at the times ``t`` (s); vectorized, any sampling rate."""
        ts = np.asarray(t, dtype=float)
        n = ts.size
        fx = np.empty((2, n))
        fz = np.zeros((2, n))
        contact = np.ones((2, n), dtype=bool)
        fx[LEFT] = self.start_left_x
        fx[RIGHT] = self.start_right_x
        for st in self.steps:
            tau = (ts - st.t_lift_s) / (st.t_land_s - st.t_lift_s)
            after = ts >= st.t_lift_s
            fx[st.foot] = np.where(after, st.from_x + (st.to_x - st.from_x) * min_jerk(tau), fx[st.foot])
            fz[st.foot] += self.swing_height * swing_height_profile(tau)
            contact[st.foot] &= ~((ts > st.t_lift_s) & (ts < st.t_land_s))
        half = 0.5 * self.foot_length
        big = np.inf
        lower = (
            np.minimum(np.where(contact[LEFT], fx[LEFT], big), np.where(contact[RIGHT], fx[RIGHT], big))
            - half
        )
        upper = np.maximum(np.where(contact[LEFT], fx[LEFT], -big), np.where(contact[RIGHT], fx[RIGHT], -big))
        upper = upper + half
        return GaitSamples(
            t=ts,
            uzmp_ref=self.uzmp_reference(ts),
            support_lower=lower,
            support_upper=upper,
            foot_left_x=fx[LEFT],
            foot_left_z=fz[LEFT],
            foot_right_x=fx[RIGHT],
            foot_right_z=fz[RIGHT],
            left_contact=contact[LEFT],
            right_contact=contact[RIGHT],
        )

    def uzmp_reference(self, t: ArrayLike) -> FloatArray:
        """The Uzmp reference (m) at ``t``: piecewise linear through the stance-foot centres.

        Knots: the midpoint of the feet at the start; the stance foot's centre over each single
        support; the midpoint of the feet after the last landing (it equals the last stance foot
        when the last swing closes the feet).
        """
        ts = np.asarray(t, dtype=float)
        pos = [self.start_left_x, self.start_right_x]
        knots_t = [0.0]
        knots_x = [0.5 * (pos[0] + pos[1])]
        for st in self.steps:
            stance = pos[1 - st.foot]
            knots_t += [st.t_lift_s, st.t_land_s]
            knots_x += [stance, stance]
            pos[st.foot] = st.to_x
        mid = 0.5 * (pos[0] + pos[1])
        if self.steps:
            knots_t.append(self.steps[-1].t_land_s + max(0.0, self._last_double_support()))
            knots_x.append(mid)
        return np.asarray(np.interp(ts, np.asarray(knots_t), np.asarray(knots_x)), dtype=float)

    def _last_double_support(self) -> float:
        if len(self.steps) >= 2:
            return self.steps[-1].t_lift_s - self.steps[-2].t_land_s
        return min(1.0, self.duration_s - self.steps[-1].t_land_s) if self.steps else 0.0
