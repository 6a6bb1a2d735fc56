"""The quadruped's gait: when each leg swings, where it lands, and the Uzmp reference it makes.

World frame, SI units (m, s, rad). The commanded motion is a unicycle: the trunk's nominal origin
moves at ``speed`` along its heading, which turns at ``yaw_rate`` (``[quadruped.gait]``), from
``start_s`` on; before that the robot stands.

Gaits (the legs ``fl fr hl hr``):

- ``crawl``: one leg at a time in the order hl, fl, hr, fr (the statically stable sequence: each
  hind leg steps before the front leg of its side), each leg's swing ``crawl_swing_s`` at the end
  of its quarter of the cycle ``crawl_cycle_s``, so that three feet are always down and all four
  are down between swings;
- ``trot``: the diagonal pairs (fl, hr) and (fr, hl) in turn, each swing ``trot_swing_s`` at the
  end of its half of ``trot_cycle_s``.

A foot lands where its hip will be, on the nominal path, in the middle of its coming stance (the
neutral foothold: the trunk then passes over it symmetrically); a foothold, once planned, never
moves.

The Uzmp reference (Eq 8's point, in x and y) is the weighted centroid of the feet down,
``r = sum_k w_k p_k / sum_k w_k``: a foot's weight is 1 in stance and 0 in swing, and it ramps
linearly from 1 to 0 over the ``transfer_fraction`` of the four-feet phase before its lift-off
and from 0 to 1 over the same time after its touch-down. In a crawl the reference so moves from
the centroid of one support triangle to the next while all four feet are down and stays in the
triangle while a leg swings; in a trot it is the midpoint of the diagonal pair down.
"""

from __future__ import annotations

import bisect
import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import Params
from .design import LEGS, leg_side

FloatArray = NDArray[np.float64]

#: phase of each leg's quarter (crawl) or half (trot) in the cycle, by gait
PHASES: dict[str, dict[str, float]] = {
    "crawl": {"hl": 0.0, "fl": 0.25, "hr": 0.5, "fr": 0.75},
    "trot": {"fl": 0.0, "hr": 0.0, "fr": 0.5, "hl": 0.5},
}


@dataclasses.dataclass(frozen=True)
class Swing:
    """One swing of one leg: lift-off and touch-down times (s), from and to (world x, y, m)."""

    leg: int
    t_lift: float
    t_land: float
    start: tuple[float, float]
    end: tuple[float, float]


@dataclasses.dataclass(frozen=True)
class Path:
    """The nominal motion of the trunk's origin: still until ``t0``, then ``speed`` m/s along the
    heading, which turns at ``yaw_rate`` rad/s; starts at ``(x0, y0)`` heading ``yaw0``."""

    speed: float
    yaw_rate: float
    t0: float
    x0: float = 0.0
    y0: float = 0.0
    yaw0: float = 0.0

    def at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(x, y, yaw)`` at the times ``t`` (s)."""
        tau = np.maximum(np.asarray(t, dtype=float) - self.t0, 0.0)
        v, w = self.speed, self.yaw_rate
        dyaw = w * tau
        if abs(w) < 1e-12:
            dx, dy = v * tau, np.zeros_like(tau)
        else:
            dx, dy = (v / w) * np.sin(dyaw), (v / w) * (1.0 - np.cos(dyaw))
        c, s = math.cos(self.yaw0), math.sin(self.yaw0)
        return self.x0 + c * dx - s * dy, self.y0 + s * dx + c * dy, self.yaw0 + dyaw

    def velocity(self, t: float) -> tuple[float, float, float]:
        """``(vx, vy, yaw rate)`` of the nominal motion at ``t``."""
        if t < self.t0:
            return 0.0, 0.0, 0.0
        yaw = float(self.at(t)[2])
        return self.speed * math.cos(yaw), self.speed * math.sin(yaw), self.yaw_rate


def nominal_feet(params: Params) -> FloatArray:
    """The feet in the trunk's frame (x, y, m) in the standing pose: under the hips' pitch axes."""
    q = params.quadruped
    out = np.empty((len(LEGS), 2))
    for i, k in enumerate(LEGS):
        sx, sy = leg_side(k)
        out[i] = (sx * q.hip_x, sy * (q.hip_y + q.leg.hip_link_length))
    return out


def gait_timing(params: Params) -> tuple[float, float]:
    """``(cycle, swing)`` of the selected gait, s."""
    g = params.quadruped.gait
    if g.gait == "trot":
        return g.trot_cycle_s, g.trot_swing_s
    return g.crawl_cycle_s, g.crawl_swing_s


class GaitPlan:
    """Every swing of every leg until ``until_s``, and the Uzmp reference they make.

    ``feet0`` (4, 2): where the feet stand at t = 0 (world x, y); ``path``: the nominal motion;
    ``nominal`` (4, 2): the feet in the trunk's frame when standing (default: the built-in
    quadruped's, :func:`nominal_feet`).
    """

    def __init__(
        self,
        params: Params,
        until_s: float,
        path: Path | None = None,
        feet0: ArrayLike | None = None,
        nominal: ArrayLike | None = None,
    ) -> None:
        g = params.quadruped.gait
        self.gait = g.gait
        self.cycle_s, self.swing_s = gait_timing(params)
        share = 0.25 if g.gait == "crawl" else 0.5
        #: the four-feet phase before each swing, s
        self.gap_s = share * self.cycle_s - self.swing_s
        self.transfer_s = g.transfer_fraction * self.gap_s
        self.path = path if path is not None else Path(g.speed, g.yaw_rate, g.start_s)
        self.nominal = (
            nominal_feet(params)
            if nominal is None
            else np.asarray(nominal, dtype=float).reshape(len(LEGS), 2)
        )
        x0, y0, yaw0 = (float(a) for a in self.path.at(0.0))
        rot0 = _rotation(yaw0)
        self.feet0 = (
            np.asarray(feet0, dtype=float) if feet0 is not None else (self.nominal @ rot0.T) + (x0, y0)
        )
        self.until_s = until_s
        self.swings: list[list[Swing]] = [[] for _ in LEGS]
        phases = PHASES[g.gait]
        stance = self.cycle_s - self.swing_s
        for i, k in enumerate(LEGS):
            start = (float(self.feet0[i, 0]), float(self.feet0[i, 1]))
            c = 0
            while True:
                t_lift = self.path.t0 + (c + phases[k]) * self.cycle_s + self.gap_s
                if t_lift > until_s:
                    break
                t_land = t_lift + self.swing_s
                mid = t_land + 0.5 * stance
                x, y, yaw = (float(a) for a in self.path.at(mid))
                end = _rotation(yaw) @ self.nominal[i] + (x, y)
                self.swings[i].append(Swing(i, t_lift, t_land, start, (float(end[0]), float(end[1]))))
                start = (float(end[0]), float(end[1]))
                c += 1

        self._lift = [np.array([s.t_lift for s in sw]) for sw in self.swings]
        self._land = [np.array([s.t_land for s in sw]) for sw in self.swings]
        self._lift_list = [a.tolist() for a in self._lift]
        self._land_list = [a.tolist() for a in self._land]
        self._ends = [np.array([s.end for s in sw]).reshape(-1, 2) for sw in self.swings]

    # ------------------------------------------------------------------------------------------
    def weights(self, t: ArrayLike) -> FloatArray:
        """Each foot's weight in the Uzmp reference at the times ``t``: shape (n, 4)."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        w = np.ones((tt.size, len(LEGS)))
        tr = self.transfer_s
        for i in range(len(LEGS)):
            lift, land = self._lift[i], self._land[i]
            if lift.size == 0:
                continue
            # the one swing whose transfer window can hold t: the last to begin its ramp down by t
            j = np.searchsorted(lift - tr, tt, side="right") - 1
            on = j >= 0
            jj = np.maximum(j, 0)
            lo, la = lift[jj], land[jj]
            if tr > 0.0:
                ramp = np.where(tt < lo, (lo - tt) / tr, np.where(tt < la, 0.0, (tt - la) / tr))
            else:
                ramp = np.where((tt >= lo) & (tt < la), 0.0, 1.0)
            w[:, i] = np.where(on, np.clip(ramp, 0.0, 1.0), 1.0)
        return w

    def footholds(self, t: ArrayLike) -> FloatArray:
        """Where each foot stands (or last stood, in swing) at the times ``t``: shape (n, 4, 2)."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((tt.size, len(LEGS), 2))
        for i in range(len(LEGS)):
            ends = self._ends[i]
            if ends.size == 0:
                out[:, i] = self.feet0[i]
                continue
            j = np.searchsorted(self._land[i], tt, side="right") - 1
            out[:, i] = np.where((j >= 0)[:, None], ends[np.maximum(j, 0)], self.feet0[i])
        return out

    def swinging(self, t: ArrayLike) -> NDArray[np.bool_]:
        """Whether each foot is in swing (lifted) at the times ``t``: shape (n, 4)."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((tt.size, len(LEGS)), dtype=bool)
        for i in range(len(LEGS)):
            lift, land = self._lift[i], self._land[i]
            if lift.size == 0:
                continue
            j = np.searchsorted(lift, tt, side="right") - 1
            out[:, i] = (j >= 0) & (tt < land[np.maximum(j, 0)])
        return out

    def support_box(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The smallest axis-aligned box (world x, y, m) holding the planned footholds of the feet
        down at the times ``t``: ``(lower, upper)``, each of shape (n, 2). The box of a crawl's
        triangle or of a trot's diagonal pair is larger than its support; of four feet standing
        square to the axes, it is the support."""
        p = self.footholds(t)
        down = ~self.swinging(t)[:, :, None]
        return (
            np.asarray(np.where(down, p, np.inf).min(axis=1)),
            np.asarray(np.where(down, p, -np.inf).max(axis=1)),
        )

    def uzmp_reference(self, t: ArrayLike) -> FloatArray:
        """The Uzmp reference (world x, y, m) at the times ``t``: shape (n, 2)."""
        w = self.weights(t)
        p = self.footholds(t)
        return np.asarray(np.einsum("nk,nkc->nc", w, p) / w.sum(axis=1)[:, None])

    def swing_at(self, t: float, leg: int) -> Swing | None:
        """The leg's swing under way at ``t`` (None: the foot is down)."""
        j = bisect.bisect_right(self._lift_list[leg], t) - 1
        if j >= 0 and t < self._land[leg][j]:
            return self.swings[leg][j]
        return None

    def foot_target(
        self, t: float, leg: int, height: float, lift: float
    ) -> tuple[FloatArray, FloatArray, bool]:
        """The foot's planned position and velocity (world, m and m/s) at ``t`` and whether it swings.

        A swing moves the foot along a minimum-jerk curve in x, y and lifts it by ``lift`` (m) at
        mid-swing on ``64 s^3 (1 - s)^3`` (zero velocity and acceleration at both ends); ``height``
        is the foot's centre above the floor when down.
        """
        s = self.swing_at(t, leg)
        if s is not None:
            d = s.t_land - s.t_lift
            u = (t - s.t_lift) / d
            blend = u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
            dblend = 30.0 * u * u * (1.0 - u) ** 2 / d
            a, b = np.asarray(s.start), np.asarray(s.end)
            bump = 64.0 * u**3 * (1.0 - u) ** 3
            dbump = 192.0 * u * u * (1.0 - u) ** 2 * (1.0 - 2.0 * u) / d
            pos = np.array([*(a + (b - a) * blend), height + lift * bump])
            vel = np.array([*((b - a) * dblend), lift * dbump])
            return pos, vel, True
        x, y = self.foothold(t, leg)
        return np.array([x, y, height]), np.zeros(3), False

    def foothold(self, t: float, leg: int) -> tuple[float, float]:
        """Where the leg's foot stands (or last stood, in swing) at ``t`` (world x, y, m)."""
        j = bisect.bisect_right(self._land_list[leg], t) - 1
        if j < 0:
            return float(self.feet0[leg, 0]), float(self.feet0[leg, 1])
        return self.swings[leg][j].end


def _rotation(yaw: float) -> FloatArray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])
