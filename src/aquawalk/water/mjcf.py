"""The water as a MuJoCo model carries it: custom numeric fields and ``mjData.userdata``.

A watered model (the twin's ``robot.xml`` and ``scene.xml``, or any MJCF written by
:func:`water_elements`) holds, in its ``<custom>`` section,

- ``aquawalk_water_<body>``: one body's coefficients, the floats of
  :data:`~aquawalk.water.law.WATER_COEFFICIENTS` in order (one such field per body the water acts
  on; bodies without one feel no drag);
- ``aquawalk_current``: the current, ``vx vy vz`` (m/s) and then six numbers per plate-push
  pulse, ``start rise duration peak_x peak_y peak_z`` (s, s, s, m/s);

and ``<size nuserdata>`` large enough for the water's state of each simulation (see
:data:`STATE_HEAD` and :func:`userdata_size`): the flow the bodies see and each water body's last
wrench. MuJoCo keeps these fields with the model and copies ``userdata`` with the data, so a
saved model or a copied ``MjData`` carries its water.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..kinematics import fill_chain
from ..records import record_type
from .law import COEFFICIENT_NAMES, PULSE, WATER_BODY, WATER_COEFFICIENTS, WATER_STATE_HEAD

FloatArray = NDArray[np.float64]

#: name prefix of a body's coefficients in ``<custom>``
BODY_FIELD_PREFIX = "aquawalk_water_"
#: name of the current's field in ``<custom>``
CURRENT_FIELD = "aquawalk_current"
#: the head of the water's state in ``userdata`` (the flow; the wrenches follow, 6 a body)
STATE_HEAD = record_type(WATER_STATE_HEAD)
#: doubles of the head
HEAD_SIZE = STATE_HEAD.itemsize // 8
#: the number of floats of one body's coefficients
COEFFICIENT_SIZE = sum(int(np.prod(s.shape)) if s.shape else 1 for s in WATER_COEFFICIENTS)


def userdata_size(n_bodies: int) -> int:
    """``nuserdata`` for the water of ``n_bodies`` bodies: the head and a wrench (6) per body."""
    return HEAD_SIZE + 6 * n_bodies


def _floats(xs: Sequence[float]) -> str:
    return " ".join(f"{float(x):.17g}" for x in xs)


def coefficient_floats(coefficients: Mapping[str, Any]) -> list[float]:
    """A body's coefficients (field name -> value, see :data:`WATER_COEFFICIENTS`; missing fields
    are 0) as the floats of its ``<custom>`` field, in order."""
    unknown = set(coefficients) - set(COEFFICIENT_NAMES)
    if unknown:
        raise KeyError(f"unknown water coefficients: {', '.join(sorted(unknown))}")
    out: list[float] = []
    for slot in WATER_COEFFICIENTS:
        size = int(np.prod(slot.shape)) if slot.shape else 1
        value = np.asarray(coefficients.get(slot.name, 0.0), dtype=float).reshape(-1)
        if value.size == 1 and size > 1:
            value = np.full(size, value[0])
        if value.size != size:
            raise ValueError(f"water coefficient {slot.name}: {value.size} values for {size}")
        out.extend(float(v) for v in value)
    return out


def current_floats(velocity: Sequence[float], pulses: Sequence[Sequence[float]]) -> list[float]:
    """The current's ``<custom>`` floats: the steady ``velocity`` (3) and per pulse
    ``start rise duration peak_x peak_y peak_z``."""
    out = [float(v) for v in velocity]
    if len(out) != 3:
        raise ValueError("the current's velocity needs 3 components")
    for p in pulses:
        if len(p) != 6:
            raise ValueError("a pulse is start, rise, duration and a peak of 3 components")
        out.extend(float(v) for v in p)
    return out


def body_elements(bodies: Mapping[str, Mapping[str, Any]], indent: str = "  ") -> list[str]:
    """MJCF lines (``<size>`` and ``<custom>``) that carry the water of ``bodies`` (body name ->
    its coefficients); they go directly inside ``<mujoco>``."""
    lines = [f'{indent}<size nuserdata="{userdata_size(len(bodies))}"/>', f"{indent}<custom>"]
    lines.append(
        f"{indent}  <!-- the water on each body (aquawalk.water; call aquawalk.water.install() before "
        f"stepping): {' '.join(COEFFICIENT_NAMES)} -->"
    )
    for name, coefficients in bodies.items():
        data = _floats(coefficient_floats(coefficients))
        lines.append(f'{indent}  <numeric name="{BODY_FIELD_PREFIX}{name}" data="{data}"/>')
    lines.append(f"{indent}</custom>")
    return lines


def current_elements(
    velocity: Sequence[float] = (0.0, 0.0, 0.0), pulses: Sequence[Sequence[float]] = (), indent: str = "  "
) -> list[str]:
    """MJCF lines (a ``<custom>`` section) that carry the current: its steady ``velocity`` (m/s) and
    its plate-push ``pulses`` (``start rise duration peak_x peak_y peak_z`` each)."""
    return [
        f"{indent}<custom>",
        f"{indent}  <!-- the current (aquawalk.water): vx vy vz, then per pulse start rise duration "
        "peak_x peak_y peak_z -->",
        f'{indent}  <numeric name="{CURRENT_FIELD}" data="{_floats(current_floats(velocity, pulses))}"/>',
        f"{indent}</custom>",
    ]


def water_elements(
    bodies: Mapping[str, Mapping[str, Any]],
    velocity: Sequence[float] = (0.0, 0.0, 0.0),
    pulses: Sequence[Sequence[float]] = (),
    indent: str = "  ",
) -> list[str]:
    """:func:`body_elements` and :func:`current_elements` together."""
    return body_elements(bodies, indent) + current_elements(velocity, pulses, indent)


@dataclass(frozen=True)
class WaterModel:
    """The water a compiled model carries: the bodies' records, the current, and where the state
    lives in ``userdata``."""

    bodies: NDArray[np.void]  # WATER_BODY records, one per water body
    names: tuple[str, ...]
    constant: FloatArray  # (3,) m/s
    pulses: NDArray[np.void]  # PULSE records

    @property
    def userdata_size(self) -> int:
        return userdata_size(self.bodies.size)


def read_water(model: mujoco.MjModel) -> WaterModel | None:
    """The water ``model`` carries (None: it has none)."""
    names: list[str] = []
    rows: list[FloatArray] = []
    current: FloatArray | None = None
    for k in range(model.nnumeric):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_NUMERIC, k) or ""
        adr, size = int(model.numeric_adr[k]), int(model.numeric_size[k])
        data = np.array(model.numeric_data[adr : adr + size], dtype=float)
        if name == CURRENT_FIELD:
            if size < 3 or (size - 3) % 6:
                raise ValueError(f"{CURRENT_FIELD}: {size} numbers, not 3 + 6 per pulse")
            current = data
        elif name.startswith(BODY_FIELD_PREFIX):
            if size != COEFFICIENT_SIZE:
                raise ValueError(f"{name}: {size} numbers, not {COEFFICIENT_SIZE}")
            names.append(name[len(BODY_FIELD_PREFIX) :])
            rows.append(data)
    if current is None and not names:
        return None
    bodies = np.zeros(len(names), dtype=WATER_BODY)
    for k, (name, data) in enumerate(zip(names, rows, strict=True)):
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body < 0:
            raise ValueError(f"{BODY_FIELD_PREFIX}{name}: the model has no body {name!r}")
        at = 0
        for slot in WATER_COEFFICIENTS:
            size = int(np.prod(slot.shape)) if slot.shape else 1
            bodies[k][slot.name] = data[at] if not slot.shape else data[at : at + size]
            at += size
        fill_chain(model, body, bodies[k])
    if model.nuserdata < userdata_size(len(names)):
        raise ValueError(
            f"the model's nuserdata = {model.nuserdata} is below the {userdata_size(len(names))} "
            "its water needs"
        )
    cur = current if current is not None else np.zeros(3)
    pulses = np.zeros((cur.size - 3) // 6, dtype=PULSE)
    for k in range(pulses.size):
        p = cur[3 + 6 * k : 9 + 6 * k]
        pulses[k]["start"], pulses[k]["rise"], pulses[k]["duration"] = p[0], p[1], p[2]
        pulses[k]["peak"] = p[3:6]
    return WaterModel(bodies, tuple(names), np.array(cur[:3]), pulses)


__all__ = [
    "BODY_FIELD_PREFIX",
    "CURRENT_FIELD",
    "HEAD_SIZE",
    "STATE_HEAD",
    "WaterModel",
    "body_elements",
    "coefficient_floats",
    "current_elements",
    "current_floats",
    "read_water",
    "userdata_size",
    "water_elements",
]
