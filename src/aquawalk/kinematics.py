"""MuJoCo's kinematics of one body, on its public arrays, for compiled kernels.

A body's place in the tree is a :data:`CHAIN` record (its id, its tree's root and the degrees
of freedom between it and the world, nearest first: the walk of MuJoCo's ``mj_jac``), made once
from the model (:func:`chain_record`). :func:`body_velocity` and :func:`add_wrench` then do what
MuJoCo's ``mj_objectVelocity`` and ``mj_applyFT`` do, from ``cvel``, ``cdof`` and ``subtree_com``
(``cvel`` and ``cdof`` are spatial vectors about the tree's centre of mass, world axes), so that a
kernel needs no call into MuJoCo. The tests hold both to MuJoCo's own functions.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from .compiled import jitable
from .records import i8, record_type

FloatArray = NDArray[np.float64]

#: the longest chain of degrees of freedom from a body to the world a record can hold
MAX_CHAIN = 32
#: a body's place in the tree (the fields a record needs for :func:`add_wrench`)
CHAIN_SLOTS = (
    i8("body", doc="the body's id"),
    i8("root", doc="the id of the root of the body's tree (its cvel and cdof are about that subtree's CoM)"),
    i8("nchain", doc="the number of degrees of freedom between the body and the world"),
    i8("chain", MAX_CHAIN, "those degrees of freedom (qvel addresses), nearest first"),
)
CHAIN = record_type(CHAIN_SLOTS)


def dof_chain(model: mujoco.MjModel, body: int) -> list[int]:
    """The degrees of freedom from ``body`` to the world, nearest first (``mj_jac``'s walk)."""
    b = body
    while b > 0 and int(model.body_dofnum[b]) == 0:
        b = int(model.body_parentid[b])
    out: list[int] = []
    if b <= 0:
        return out
    j = int(model.body_dofadr[b]) + int(model.body_dofnum[b]) - 1
    while j >= 0:
        out.append(j)
        j = int(model.dof_parentid[j])
    return out


def fill_chain(model: mujoco.MjModel, body: int, rec: NDArray[np.void]) -> None:
    """Fill the chain fields (``body``, ``root``, ``nchain``, ``chain``) of the record element
    ``rec`` for ``body`` of ``model``."""
    chain = dof_chain(model, body)
    if len(chain) > MAX_CHAIN:
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)
        raise ValueError(f"body {name}: {len(chain)} degrees of freedom to the world, at most {MAX_CHAIN}")
    rec["body"], rec["root"], rec["nchain"] = body, int(model.body_rootid[body]), len(chain)
    rec["chain"][: len(chain)] = chain


def chain_records(model: mujoco.MjModel, bodies: list[int]) -> NDArray[np.void]:
    """:data:`CHAIN` records of ``bodies``."""
    out = np.zeros(len(bodies), dtype=CHAIN)
    for k, b in enumerate(bodies):
        fill_chain(model, b, out[k])
    return out


@jitable
def add_wrench(
    b: NDArray[np.void], point: FloatArray, force: FloatArray, torque: FloatArray,
    cdof: FloatArray, subtree_com: FloatArray, qfrc: FloatArray,
) -> None:  # fmt: skip
    """``qfrc += J^T (force, torque)`` for ``force`` (N) at ``point`` (m, world) and ``torque``
    (N m) on the body of record ``b`` (any record with the :data:`CHAIN` fields): MuJoCo's
    ``mj_jac`` columns ``cdof_lin + cdof_ang x (point - subtree_com)``, ``cdof_ang`` over the
    body's chain of degrees of freedom (what ``mj_applyFT`` adds)."""
    root = b["root"]
    ox = point[0] - subtree_com[root, 0]
    oy = point[1] - subtree_com[root, 1]
    oz = point[2] - subtree_com[root, 2]
    chain = b["chain"]
    for k in range(b["nchain"]):
        j = chain[k]
        wx, wy, wz = cdof[j, 0], cdof[j, 1], cdof[j, 2]
        jx = cdof[j, 3] + wy * oz - wz * oy
        jy = cdof[j, 4] + wz * ox - wx * oz
        jz = cdof[j, 5] + wx * oy - wy * ox
        qfrc[j] += jx * force[0] + jy * force[1] + jz * force[2]
        qfrc[j] += wx * torque[0] + wy * torque[1] + wz * torque[2]


@jitable
def body_velocity(
    b: NDArray[np.void], point: FloatArray, cvel: FloatArray, subtree_com: FloatArray, out: FloatArray
) -> None:
    """The velocity of ``point`` (m, world) moving with the body of record ``b`` into ``out`` (6,):
    angular (rad/s) then linear (m/s), world axes (``mj_objectVelocity``'s arithmetic on ``cvel``)."""
    body, root = b["body"], b["root"]
    ox = point[0] - subtree_com[root, 0]
    oy = point[1] - subtree_com[root, 1]
    oz = point[2] - subtree_com[root, 2]
    wx, wy, wz = cvel[body, 0], cvel[body, 1], cvel[body, 2]
    out[0], out[1], out[2] = wx, wy, wz
    out[3] = cvel[body, 3] + wy * oz - wz * oy
    out[4] = cvel[body, 4] + wz * ox - wx * oz
    out[5] = cvel[body, 5] + wx * oy - wy * ox


__all__ = [
    "CHAIN",
    "CHAIN_SLOTS",
    "MAX_CHAIN",
    "add_wrench",
    "body_velocity",
    "chain_records",
    "dof_chain",
    "fill_chain",
]
