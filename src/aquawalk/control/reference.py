"""The gait sampled on the controller's clock: feet, contacts and Uzmp reference, with derivatives.

:class:`~aquawalk.planning.gait.Gait` evaluates a footstep plan at any time; the controller
needs the same values every period, so the plan is sampled once on a uniform grid. Past the end
of the plan every value holds. Velocities and accelerations of the feet are central differences
on the grid.

The grid is built in time linear in its length: each swing is evaluated only over its own window
(from lift-off to touch-down), a foot holds its position between swings, and the values are the
same, bit for bit, as :meth:`Gait.sample <aquawalk.planning.gait.Gait.sample>` on the whole grid
(whose cost is swings x samples). A reaction step (:meth:`GaitGrid.add_steps`) recomputes the
grid only from its lift-off on.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from ..planning.gait import LEFT, RIGHT, Footstep, Gait, min_jerk, swing_height_profile

FloatArray = NDArray[np.float64]


class GaitGrid:
    """``gait`` sampled every ``dt`` seconds over ``[0, duration + margin]``."""

    def __init__(self, gait: Gait, dt: float, margin_s: float) -> None:
        self.gait = gait
        self.dt = dt
        self.margin_s = margin_s
        n = self._length(gait)
        self.n = n
        self.t: FloatArray = np.arange(n, dtype=np.float64) * dt
        self.uzmp_ref = np.empty(n)
        self.support_lower = np.empty(n)
        self.support_upper = np.empty(n)
        # feet indexed by the robot's legs: leg 1 = left (+y), leg 2 = right
        self.foot_x = np.empty((2, n))
        self.foot_z = np.empty((2, n))
        self.contact = np.empty((2, n), dtype=bool)
        self.foot_vx = np.empty((2, n))
        self.foot_vz = np.empty((2, n))
        self.foot_ax = np.empty((2, n))
        self.foot_az = np.empty((2, n))
        self._fill(0)
        assert (LEFT, RIGHT) == (0, 1)

    def _length(self, gait: Gait) -> int:
        return int(np.ceil((gait.duration_s + self.margin_s) / self.dt)) + 3

    def copy(self) -> GaitGrid:
        """An independent copy (its arrays are copied)."""
        other = object.__new__(GaitGrid)
        other.__dict__.update(
            {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in vars(self).items()}
        )
        return other

    def add_steps(self, extra: tuple[Footstep, ...]) -> None:
        """Add swings to the plan (as :meth:`Gait.with_steps`) and recompute the grid from the
        earliest one's lift-off on; the grid grows if the plan now lasts longer."""
        if not extra:
            return
        gait = self.gait.with_steps(extra)
        n = self._length(gait)
        i0 = int(np.searchsorted(self.t, min(s.t_lift_s for s in extra), side="left"))
        if n > self.n:
            for name in ("uzmp_ref", "support_lower", "support_upper"):
                old = getattr(self, name)
                new = np.empty(n)
                new[: self.n] = old
                setattr(self, name, new)
            for name in ("foot_x", "foot_z", "contact", "foot_vx", "foot_vz", "foot_ax", "foot_az"):
                old = getattr(self, name)
                new = np.empty((2, n), dtype=old.dtype)
                new[:, : self.n] = old
                setattr(self, name, new)
            self.t = np.arange(n, dtype=np.float64) * self.dt
            i0 = min(i0, self.n)
            self.n = n
        self.gait = gait
        self._fill(i0)

    def _fill(self, i0: int) -> None:
        """Compute every array from index ``i0`` to the end from :attr:`gait` (indices before
        ``i0`` must already hold the plan's values)."""
        gait, t, n = self.gait, self.t, self.n
        i0 = max(0, min(i0, n - 1))
        starts = (gait.start_left_x, gait.start_right_x)
        for foot in (LEFT, RIGHT):
            steps = [s for s in gait.steps if s.foot == foot]
            if any(b.t_lift_s < a.t_lift_s for a, b in itertools.pairwise(steps)):
                self._fill_sampled(i0)  # swings of a foot out of time order: evaluate the whole plan
                return
            fx, fz, contact = self.foot_x[foot], self.foot_z[foot], self.contact[foot]
            fz[i0:] = 0.0
            contact[i0:] = True
            lifts = np.searchsorted(t, [s.t_lift_s for s in steps], side="left")
            lands = np.searchsorted(t, [s.t_land_s for s in steps], side="right")
            first = int(lifts[0]) if steps else n
            if first > i0:
                fx[i0:first] = starts[foot]
            for j, st in enumerate(steps):
                a, b = int(lifts[j]), int(lands[j])
                nxt = int(lifts[j + 1]) if j + 1 < len(steps) else n
                lo = max(a, i0)
                if b > lo:  # the swing's own window: tau in [0, 1] (Gait.sample's arithmetic)
                    tau: FloatArray = (t[lo:b] - st.t_lift_s) / (st.t_land_s - st.t_lift_s)
                    fz[lo:b] += gait.swing_height * swing_height_profile(tau)
                    ts = t[lo:b]
                    contact[lo:b] &= ~((ts > st.t_lift_s) & (ts < st.t_land_s))
                    stop = min(b, nxt)
                    if stop > lo:
                        fx[lo:stop] = st.from_x + (st.to_x - st.from_x) * min_jerk(tau[: stop - lo])
                tail0 = max(b, lo)
                if nxt > tail0:  # landed: held until the next swing of this foot
                    fx[tail0:nxt] = st.from_x + (st.to_x - st.from_x) * min_jerk(np.ones(1))[0]
        self._derive(i0)

    def _fill_sampled(self, i0: int) -> None:
        s = self.gait.sample(self.t)
        self.foot_x[:] = np.vstack([s.foot_left_x, s.foot_right_x])
        self.foot_z[:] = np.vstack([s.foot_left_z, s.foot_right_z])
        self.contact[:] = np.vstack([s.left_contact, s.right_contact])
        self._derive(0)

    def _derive(self, i0: int) -> None:
        """Support bounds, Uzmp reference and the feet's derivatives from index ``i0`` on."""
        fx, contact, dt = self.foot_x, self.contact, self.dt
        half = 0.5 * self.gait.foot_length
        big = np.inf
        lx, rx = fx[LEFT, i0:], fx[RIGHT, i0:]
        lc, rc = contact[LEFT, i0:], contact[RIGHT, i0:]
        self.support_lower[i0:] = np.minimum(np.where(lc, lx, big), np.where(rc, rx, big)) - half
        self.support_upper[i0:] = np.maximum(np.where(lc, lx, -big), np.where(rc, rx, -big)) + half
        self.uzmp_ref[:] = self.gait.uzmp_reference(self.t)
        _gradient_from(self.foot_x, self.foot_vx, max(0, i0 - 1), dt)
        _gradient_from(self.foot_z, self.foot_vz, max(0, i0 - 1), dt)
        _gradient_from(self.foot_vx, self.foot_ax, max(0, i0 - 2), dt)
        _gradient_from(self.foot_vz, self.foot_az, max(0, i0 - 2), dt)

    def index(self, t_s: float) -> int:
        """Grid index of time ``t_s`` (clamped to the grid)."""
        k = round(t_s / self.dt)
        return 0 if k < 0 else (self.n - 1 if k >= self.n else k)


def _gradient_from(src: FloatArray, dst: FloatArray, start: int, dt: float) -> None:
    """``dst[:, start:]`` = ``np.gradient(src, dt, axis=1)[:, start:]``, reading only what it needs."""
    if start == 0:
        dst[:] = np.gradient(src, dt, axis=1)
        return
    dst[:, start:] = np.gradient(src[:, start - 1 :], dt, axis=1)[:, 1:]
