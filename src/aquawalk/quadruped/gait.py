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
neutral foothold: the trunk then passes over it symmetrically). The controller moves a foothold
once, when its swing lifts off, by the error of the sensed capture point from the plan's
(:func:`aquawalk.quadruped.control.commit_foothold`, ``[quadruped.gait] step_adjustment_gain``);
once committed it never moves.

The Uzmp reference (Eq 8's point, in x and y) is the weighted centroid of the feet down,
``r = sum_k w_k p_k / sum_k w_k``: a foot's weight is 1 in stance and 0 in swing, and it ramps
linearly from 1 to 0 over the ``transfer_fraction`` of the four-feet phase before its lift-off
and from 0 to 1 over the same time after its touch-down. In a crawl the reference so moves from
the centroid of one support triangle to the next while all four feet are down and stays in the
triangle while a leg swings; in a trot it is the midpoint of the diagonal pair down.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import jitable, kernel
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
        """``(x, y, yaw)`` at the times ``t`` (s): :func:`unicycle_pose`."""
        x, y, yaw = unicycle_pose(
            self.speed, self.yaw_rate, self.t0, self.x0, self.y0, self.yaw0, np.asarray(t, dtype=float)
        )
        return np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(yaw, dtype=float)

    def velocity(self, t: float) -> tuple[float, float, float]:
        """``(vx, vy, yaw rate)`` of the nominal motion at ``t``: :func:`unicycle_velocity`."""
        return unicycle_velocity(self.speed, self.yaw_rate, self.t0, self.yaw0, float(t))

    @property
    def constants(self) -> FloatArray:
        """``(speed, yaw_rate, t0, x0, y0, yaw0)``: what :func:`unicycle_pose` reads."""
        return np.array([self.speed, self.yaw_rate, self.t0, self.x0, self.y0, self.yaw0])


@kernel
def gait_at(
    lift: FloatArray, land: FloatArray, end: FloatArray, count: NDArray[np.int64], feet0: FloatArray,
    transfer: float, times: FloatArray, weights: FloatArray, feet: FloatArray, swinging: NDArray[np.uint8],
    reference: FloatArray,
) -> None:  # fmt: skip
    """The gait's tables (:class:`GaitPlan`: per leg its ``count`` swings' lift-off and touch-down
    times, s, and footholds, m) at each of ``times``: each foot's weight in the Uzmp reference
    (ramping over ``transfer`` s before a lift-off and after a touch-down, 0 in swing; the
    module's law), where it stands or last stood (its start ``feet0`` before its first swing)
    and whether it swings, into ``weights`` (n, legs), ``feet`` (n, legs, 2), ``swinging``, and
    the Uzmp reference they make, the weighted centroid of the feet, into ``reference`` (n, 2)."""
    for n in range(times.size):
        t = times[n]
        for i in range(count.size):
            c = count[i]
            w, lifted = 1.0, 0
            feet[n, i, 0], feet[n, i, 1] = feet0[i, 0], feet0[i, 1]
            if c > 0:
                lo_t, la_t = lift[i, :c], land[i, :c]
                # the one swing whose transfer window can hold t: the last to begin its ramp down
                j = np.searchsorted(lo_t, t + transfer, side="right") - 1
                if j >= 0:
                    lo, la = lo_t[j], la_t[j]
                    if transfer > 0.0:
                        ramp = (lo - t) / transfer if t < lo else (0.0 if t < la else (t - la) / transfer)
                    else:
                        ramp = 0.0 if lo <= t < la else 1.0
                    w = min(1.0, max(0.0, ramp))
                under_way, m = swing_phase(lift[i], land[i], c, t)
                lifted = 1 if under_way >= 0 else 0
                if m >= 0:
                    feet[n, i, 0], feet[n, i, 1] = end[i, m, 0], end[i, m, 1]
            weights[n, i] = w
            swinging[n, i] = lifted
        total, rx, ry = 0.0, 0.0, 0.0
        for i in range(count.size):
            total += weights[n, i]
            rx += weights[n, i] * feet[n, i, 0]
            ry += weights[n, i] * feet[n, i, 1]
        reference[n, 0], reference[n, 1] = rx / total, ry / total


@jitable
def unicycle_pose(
    speed: float, yaw_rate: float, t0: float, x0: float, y0: float, yaw0: float, t: Any
) -> tuple[Any, Any, Any]:
    """The unicycle of :class:`Path` at ``t`` (s; a float in a kernel, an array from Python):
    ``(x, y, yaw)``, still until ``t0``, then at ``speed`` (m/s) along the heading turning at
    ``yaw_rate`` (rad/s): the chord ``(v / w) (sin w tau, 1 - cos w tau)`` in the start's frame."""
    tau = np.maximum(t - t0, 0.0)
    dyaw = yaw_rate * tau
    if abs(yaw_rate) < 1e-12:
        dx, dy = speed * tau, 0.0 * tau
    else:
        dx, dy = (speed / yaw_rate) * np.sin(dyaw), (speed / yaw_rate) * (1.0 - np.cos(dyaw))
    c, s = math.cos(yaw0), math.sin(yaw0)
    return x0 + c * dx - s * dy, y0 + s * dx + c * dy, yaw0 + dyaw


@jitable
def unicycle_velocity(
    speed: float, yaw_rate: float, t0: float, yaw0: float, t: float
) -> tuple[float, float, float]:
    """``(vx, vy, yaw rate)`` of :func:`unicycle_pose` at ``t`` (s): zero before ``t0``."""
    if t < t0:
        return 0.0, 0.0, 0.0
    yaw = yaw0 + yaw_rate * (t - t0)
    return speed * math.cos(yaw), speed * math.sin(yaw), yaw_rate


@jitable
def swing_curve(
    u: float, duration: float, ax: float, ay: float, bx: float, by: float, height: float, lift: float,
    pos: FloatArray, vel: FloatArray,
) -> None:  # fmt: skip
    """A swing's foot at the share ``u`` in [0, 1] of its ``duration`` (s) from ``(ax, ay)`` to
    ``(bx, by)`` (world, m): a minimum-jerk curve in x, y, lifted by ``lift`` (m) at mid-swing on
    ``64 u^3 (1 - u)^3`` above ``height`` (zero velocity and acceleration at both ends); position
    (m) and velocity (m/s) into ``pos``, ``vel`` (3,)."""
    blend = u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
    dblend = 30.0 * u * u * (1.0 - u) ** 2 / duration
    bump = 64.0 * u**3 * (1.0 - u) ** 3
    dbump = 192.0 * u * u * (1.0 - u) ** 2 * (1.0 - 2.0 * u) / duration
    pos[0], pos[1], pos[2] = ax + (bx - ax) * blend, ay + (by - ay) * blend, height + lift * bump
    vel[0], vel[1], vel[2] = (bx - ax) * dblend, (by - ay) * dblend, lift * dbump


@jitable
def swing_phase(lift_t: FloatArray, land_t: FloatArray, count: int, t: float) -> tuple[int, int]:
    """Where one leg is in its ``count`` swings (lift-off and touch-down times, s) at ``t`` (s):
    the index of the swing under way (-1: the foot is down) and of the last swing landed by then
    (-1: none yet, the foot on its start)."""
    j = int(np.searchsorted(lift_t[:count], t, side="right")) - 1
    under_way = j if j >= 0 and t < land_t[j] else -1
    return under_way, int(np.searchsorted(land_t[:count], t, side="right")) - 1


@jitable
def foot_target_at(
    lift_t: FloatArray, land_t: FloatArray, start: FloatArray, end: FloatArray, count: int,
    feet0: FloatArray, t: float, height: float, lift: float, pos: FloatArray, vel: FloatArray,
) -> bool:  # fmt: skip
    """One leg's planned foot at ``t`` (s) from its swings (``count`` of them: lift-off and
    touch-down times, from and to; :class:`GaitPlan`'s tables) into ``pos``, ``vel`` (world, m
    and m/s); True when it swings. Down, it stands on its last foothold (``feet0`` before its
    first swing) at ``height``."""
    j, k = swing_phase(lift_t, land_t, count, t)
    if j >= 0:
        d = land_t[j] - lift_t[j]
        swing_curve(
            (t - lift_t[j]) / d, d, start[j, 0], start[j, 1], end[j, 0], end[j, 1], height, lift, pos, vel
        )
        return True
    if k >= 0:
        pos[0], pos[1] = end[k, 0], end[k, 1]
    else:
        pos[0], pos[1] = feet0[0], feet0[1]
    pos[2] = height
    vel[0], vel[1], vel[2] = 0.0, 0.0, 0.0
    return False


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
            np.ascontiguousarray(feet0, dtype=float)
            if feet0 is not None
            else (self.nominal @ rot0.T) + (x0, y0)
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

        #: the swings as tables (legs x swings, padded with +inf times): what the compiled tick reads
        self.swing_count = np.array([len(sw) for sw in self.swings], dtype=np.int64)
        width = max(1, int(self.swing_count.max(initial=0)))
        self.lift_table = np.full((len(LEGS), width), np.inf)
        self.land_table = np.full((len(LEGS), width), np.inf)
        self.start_table = np.zeros((len(LEGS), width, 2))
        self.end_table = np.zeros((len(LEGS), width, 2))
        for i, sw in enumerate(self.swings):
            for j, s in enumerate(sw):
                self.lift_table[i, j], self.land_table[i, j] = s.t_lift, s.t_land
                self.start_table[i, j], self.end_table[i, j] = s.start, s.end
        self._planned = (self.start_table.copy(), self.end_table.copy())

    def restore_footholds(self) -> None:
        """Every foothold back where the gait planned it (the tables in place: a controller
        that moved some in an earlier run holds references to them), :attr:`swings` with them;
        a controller calls it when it starts."""
        self.start_table[:] = self._planned[0]
        self.end_table[:] = self._planned[1]
        self.sync_swings()

    def sync_swings(self) -> None:
        """:attr:`swings` made again from the tables, which the controller writes when it moves a
        foothold at its lift-off (``[quadruped.gait] step_adjustment_gain``)."""
        for i, sw in enumerate(self.swings):
            for j, s in enumerate(sw):
                start = (float(self.start_table[i, j, 0]), float(self.start_table[i, j, 1]))
                end = (float(self.end_table[i, j, 0]), float(self.end_table[i, j, 1]))
                sw[j] = Swing(s.leg, s.t_lift, s.t_land, start, end)

    # ------------------------------------------------------------------------------------------
    def state_at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, NDArray[np.bool_], FloatArray]:
        """Each foot's weight in the Uzmp reference (n, 4), where it stands or last stood (n, 4,
        2: world x, y, m), whether it swings (n, 4) and the Uzmp reference (n, 2: world x, y, m)
        at the times ``t`` (s): :func:`gait_at`."""
        tt = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=float)))
        weights = np.empty((tt.size, len(LEGS)))
        feet = np.empty((tt.size, len(LEGS), 2))
        swinging = np.empty((tt.size, len(LEGS)), dtype=np.uint8)
        reference = np.empty((tt.size, 2))
        gait_at(
            self.lift_table, self.land_table, self.end_table, self.swing_count, self.feet0,
            float(self.transfer_s), tt, weights, feet, swinging, reference,
        )  # fmt: skip
        return weights, feet, swinging.astype(bool), reference

    def weights(self, t: ArrayLike) -> FloatArray:
        """Each foot's weight in the Uzmp reference at the times ``t``: shape (n, 4)."""
        return self.state_at(t)[0]

    def footholds(self, t: ArrayLike) -> FloatArray:
        """Where each foot stands (or last stood, in swing) at the times ``t``: shape (n, 4, 2)."""
        return self.state_at(t)[1]

    def swinging(self, t: ArrayLike) -> NDArray[np.bool_]:
        """Whether each foot is in swing (lifted) at the times ``t``: shape (n, 4)."""
        return self.state_at(t)[2]

    def support_box(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The smallest axis-aligned box (world x, y, m) holding the planned footholds of the feet
        down at the times ``t``: ``(lower, upper)``, each of shape (n, 2). The box of a crawl's
        triangle or of a trot's diagonal pair is larger than its support; of four feet standing
        square to the axes, it is the support."""
        _, p, lifted, _ = self.state_at(t)
        return box_of(p, lifted)

    def uzmp_reference(self, t: ArrayLike) -> FloatArray:
        """The Uzmp reference (world x, y, m) at the times ``t``: shape (n, 2)."""
        return self.state_at(t)[3]

    def swing_at(self, t: float, leg: int) -> Swing | None:
        """The leg's swing under way at ``t`` (None: the foot is down; :func:`swing_phase`)."""
        j, _ = swing_phase(self.lift_table[leg], self.land_table[leg], int(self.swing_count[leg]), float(t))
        return None if j < 0 else self.swings[leg][j]

    def foot_target(
        self, t: float, leg: int, height: float, lift: float
    ) -> tuple[FloatArray, FloatArray, bool]:
        """The foot's planned position and velocity (world, m and m/s) at ``t`` and whether it
        swings (:func:`foot_target_at`, :func:`swing_curve`); ``height`` is the foot's centre above
        the floor when down, ``lift`` the swing's rise at mid-swing (m)."""
        pos, vel = np.empty(3), np.empty(3)
        swinging = foot_target_at(
            self.lift_table[leg], self.land_table[leg], self.start_table[leg], self.end_table[leg],
            int(self.swing_count[leg]), self.feet0[leg], float(t), height, lift, pos, vel,
        )  # fmt: skip
        return pos, vel, bool(swinging)

    def foothold(self, t: float, leg: int) -> tuple[float, float]:
        """Where the leg's foot stands (or last stood, in swing) at ``t`` (world x, y, m)."""
        _, k = swing_phase(self.lift_table[leg], self.land_table[leg], int(self.swing_count[leg]), float(t))
        x, y = self.end_table[leg, k] if k >= 0 else self.feet0[leg]
        return float(x), float(y)


def box_of(feet: FloatArray, lifted: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """The smallest axis-aligned box (``(lower, upper)``, each (n, 2)) holding the ``feet`` (n,
    legs, 2) not ``lifted`` (n, legs): :meth:`GaitPlan.support_box` from :meth:`GaitPlan.state_at`."""
    down = ~lifted[:, :, None]
    return (
        np.asarray(np.where(down, feet, np.inf).min(axis=1)),
        np.asarray(np.where(down, feet, -np.inf).max(axis=1)),
    )


def _rotation(yaw: float) -> FloatArray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])
