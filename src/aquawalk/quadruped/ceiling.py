"""The quadruped's ceilings in a steady current from any heading (``analyze --robot quadruped
--push-ceiling``; docs/quadruped.md, Ceilings).

The robot stands on its four feet in the standing pose, the whole robot as the Underwater
Inverted Pendulum of :func:`aquawalk.quadruped.control.whole_robot` (net weight ``W``, CoM height
``z``, every body's drag per world axis). A current of speed ``s`` toward heading ``h`` is the
flow ``v = s u``, ``u = (cos h, sin h)``; the drag is Eq 4 as a vector, ``D = (L + Q |v|) ∘ v``
(``L``, ``Q`` the per-axis magnitudes), so ``D_i = (L_i + Q_i s) s u_i``.

- **Slip** (Eq 24 in 3-D): the feet hold while ``|D| <= mu W``
  (:meth:`~aquawalk.hydro.UnderwaterPendulum.slip_velocity_limit_heading`). The walking
  controller shares its contact forces within ``friction_margin`` of the cone: its own slip
  limit is at ``|D| = friction_margin mu W``.
- **Tip** (Eq 8 at rest): standing still, the Uzmp is ``p = c + a`` with ``a = z D / W``
  (Eq 14 per axis, Uzmp_aux); the robot stands while ``p`` is in the support rectangle of the
  feet, ``|x| <= h_x``, ``|y| <= h_y`` about its centre. With the CoM anywhere over the support
  (``c`` in the rectangle) the ceiling is ``a`` in the rectangle's difference set,
  ``|a_x| <= 2 h_x`` and ``|a_y| <= 2 h_y`` (the CoM at the upstream edge, the Uzmp at the
  downstream one): ``tip_mps``. With the Uzmp held at the support's centre and the CoM leaned
  upstream by ``-a`` (what the walking controller plans), or with the CoM over the centre and
  no lean, it is ``|a_i| <= h_i``: ``tip_lean_mps``. Per axis ``(L_i + Q_i s) s = lim_i W /
  (z |u_i|)`` is Eq 24's quadratic; the ceiling is the smaller root over the two axes.

These are the standing robot's: a crawl stands on three feet and a trot on two for part of
every cycle, with lower ceilings.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..hydro import UnderwaterPendulum
from ..hydro.uip import heading_unit
from ..params import Params
from .control import WholeRobot, whole_robot
from .gait import nominal_feet
from .model import standing_model

#: the headings of the table, deg (0: +x, the walking direction; 90: +y)
HEADINGS_DEG: tuple[float, ...] = tuple(float(h) for h in range(0, 360, 30))


@dataclasses.dataclass(frozen=True)
class CurrentCeiling:
    """The strongest steady current (m/s) toward ``heading_deg`` the standing robot holds."""

    heading_deg: float
    slip_mps: float
    slip_at_friction_margin_mps: float
    tip_mps: float
    tip_lean_mps: float

    def to_json_dict(self) -> dict[str, Any]:
        return {"duration_s": None, **dataclasses.asdict(self)}


def standing_pendulum(params: Params) -> WholeRobot:
    """The whole robot's pendulum in the standing pose (the model's keyframe ``standing``)."""
    model, data = standing_model(params)
    return whole_robot(model, data, params)


def support_half_extents(params: Params) -> tuple[float, float]:
    """``(h_x, h_y)``: half the length and half the width of the feet's rectangle, m."""
    feet = nominal_feet(params)
    return float(np.max(np.abs(feet[:, 0]))), float(np.max(np.abs(feet[:, 1])))


def tip_speed(uip: UnderwaterPendulum, heading_deg: float, limits: tuple[float, float]) -> float:
    """The speed (m/s) of a current toward ``heading_deg`` at which ``|a_i| = z |D_i| / W``
    reaches ``limits[i]`` (m) on the first axis (infinite if on neither)."""
    u = heading_unit(heading_deg)
    out = float("inf")
    for axis, pend in enumerate((uip, uip.along_y())):
        ui = abs(float(u[axis]))
        if ui < 1e-12:
            continue
        # (L_i + Q_i s) s |u_i| = lim_i W / z: the planar Eq 24 quadratic along the axis
        force = limits[axis] * uip.net_weight_n / (uip.com_height * ui)
        out = min(out, pend.speed_for_drag(force))
    return out


def current_ceilings(params: Params, headings_deg: tuple[float, ...] = HEADINGS_DEG) -> dict[str, Any]:
    """The ceilings at each heading and the model they come from (JSON-ready, SI units)."""
    robot = standing_pendulum(params)
    uip = robot.pendulum
    hx, hy = support_half_extents(params)
    margin = params.quadruped.gait.friction_margin
    rows = []
    for h in headings_deg:
        rows.append(
            CurrentCeiling(
                heading_deg=h,
                slip_mps=uip.slip_velocity_limit_heading(h),
                slip_at_friction_margin_mps=uip.speed_for_drag_heading(
                    margin * uip.friction * uip.net_weight_n, h
                ),
                tip_mps=tip_speed(uip, h, (2 * hx, 2 * hy)),
                tip_lean_mps=tip_speed(uip, h, (hx, hy)),
            ).to_json_dict()
        )
    return {
        "push_ceiling": rows,
        "push_ceiling_model": {
            "robot": "quadruped",
            "net_weight_n": uip.net_weight_n,
            "apparent_mass_x_kg": float(uip.apparent_mass_xy[0]),
            "apparent_mass_y_kg": float(uip.apparent_mass_xy[1]),
            "com_height_m": uip.com_height,
            "linear_damping_x": float(uip.linear_damping_xy[0]),
            "linear_damping_y": float(uip.linear_damping_xy[1]),
            "quadratic_damping_x": float(uip.quadratic_damping_xy[0]),
            "quadratic_damping_y": float(uip.quadratic_damping_xy[1]),
            "friction": uip.friction,
            "friction_margin": margin,
            "support_half_length_m": hx,
            "support_half_width_m": hy,
        },
    }
