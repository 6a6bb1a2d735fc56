"""Thrusters on the twin's trunk: MJCF actuators on sites, with the lag as actuator dynamics.

Each thruster ``i`` of ``[robot.thrusters]`` is a site ``thruster{i}`` on the trunk at its
position and a ``<general>`` actuator ``thruster{i}`` on that site (site transmission, gear
``(cos a, 0, sin a, 0, 0, 0)`` for the direction ``a`` in the sagittal plane). Its control is the
thrust command in N, clamped to ``[-max_reverse_n, max_forward_n]``; its activation follows it
through a first-order lag (``dyntype="filter"``, ``dynprm = time_constant_s``) and is the thrust
(``gainprm = 1``). The force acts at the site, so a thruster off the centre of mass also gives a
moment (carried by the boom on the boom mount).

They are written into the MJCF only when ``[thrust] enabled`` is true: with it off (the default,
the paper's robot) the model is the same file as without this module. The actuators come after
the four cylinders, so ``ctrl[0:4]`` stays ``Q1, Q2, L1, L2``.

Electrical power of thruster ``i`` at thrust ``T``: ``P = k_i |T|^p`` (``power_coefficient``,
``power_exponent``; see :mod:`aquawalk.params.thrust` for the class of thruster the defaults
describe).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..params import Params
from ..thrusters import allocate, direction_vectors, electrical_power_w, thrust_box

FloatArray = NDArray[np.float64]


def _f(x: float) -> str:
    return f"{x:.9g}"


def thrusters_enabled(params: Params) -> bool:
    """Whether the twin and the controller use thrusters (``[thrust] enabled``)."""
    return bool(params.thrust.enabled)


def site_lines(params: Params, indent: str = "      ") -> list[str]:
    """The thrusters' sites, to go inside the trunk body (none when thrust is off)."""
    if not thrusters_enabled(params):
        return []
    th = params.robot.thrusters
    return [
        f'{indent}<site name="thruster{i + 1}" pos="{_f(x)} 0 {_f(z)}" size="0.015" group="4"/>'
        for i, (x, z) in enumerate(zip(th.position_x, th.position_z, strict=True))
    ]


def actuator_lines(params: Params, indent: str = "    ") -> list[str]:
    """The thrusters' actuators, to go last in ``<actuator>`` (none when thrust is off)."""
    if not thrusters_enabled(params):
        return []
    th = params.robot.thrusters
    out = []
    for i, (d, tau) in enumerate(zip(direction_vectors(th), th.time_constant_s, strict=True)):
        fwd, rev = th.max_forward_n[i], th.max_reverse_n[i]
        out.append(
            f'{indent}<general name="thruster{i + 1}" site="thruster{i + 1}" '
            f'gear="{_f(d[0])} 0 {_f(d[1])} 0 0 0" dyntype="filter" dynprm="{_f(tau)}" '
            f'gaintype="fixed" gainprm="1" biastype="none" ctrllimited="true" '
            f'ctrlrange="{_f(-rev)} {_f(fwd)}"/>'
        )
    return out


class ThrusterBank:
    """The thrusters of a compiled twin: commands in, thrust and power out (SI units)."""

    def __init__(self, params: Params, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        th = params.robot.thrusters
        self.params = params
        self.n = th.count
        ids = [
            int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"thruster{i + 1}"))
            for i in range(self.n)
        ]
        if min(ids) < 0:
            raise ParameterError(
                "thrust.enabled", params.thrust.enabled, "the model has no thruster actuators"
            )
        self.ids = np.array(ids)
        self.data = data
        self.directions = direction_vectors(th)
        self.lower = -np.asarray(th.max_reverse_n, dtype=float)
        self.upper = np.asarray(th.max_forward_n, dtype=float)

    def set_command(self, thrust_n: ArrayLike) -> None:
        """Thrust commands (N, one per thruster; clamped to the limits by MuJoCo)."""
        t = np.asarray(thrust_n, dtype=float).reshape(self.n)
        if not np.all(np.isfinite(t)):
            raise ParameterError("thrust_command", t.tolist(), "must be finite")
        self.data.ctrl[self.ids] = t

    def thrust(self) -> FloatArray:
        """The thrust each thruster gives now (its lagged activation), N."""
        return np.asarray(self.data.actuator_force[self.ids], dtype=float)

    def force_trunk_frame(self) -> FloatArray:
        """Total thrust (x, z) in the trunk frame, N."""
        return np.asarray(self.thrust() @ self.directions, dtype=float)

    def power_w(self) -> float:
        """Electrical power of all thrusters now, W."""
        return electrical_power_w(self.params, self.thrust())


__all__ = [
    "ThrusterBank",
    "actuator_lines",
    "allocate",
    "direction_vectors",
    "electrical_power_w",
    "site_lines",
    "thrust_box",
    "thrusters_enabled",
]
