"""Inverse dynamics of the biped in water (Eq 15) on the controller's own model.

The controller builds a MuJoCo model from the parameters *it believes* (``compile_model``), not
from the plant, so that model errors (added mass, damping, buoyancy) can be studied. For a
reference motion ``(q, qdot, qddot)`` it evaluates Eq 15::

    M(q) qddot + C(q, qdot) qdot + D(q, qdot) qdot + g(q, B) = tau - J^T f_r

Signs, once: ``f_r`` is the force the robot's feet exert on the ground (the paper's reaction
force), so the ground's force on the robot is ``f = -f_r`` and ``-J^T f_r = +J_c^T f``;
``D(q, qdot) qdot`` is the drag the robot feels moved to the left-hand side, i.e. minus the
hydrodynamic generalized force ``Q_h`` (which, in still water, opposes the motion). Hence

    M qddot + C qdot + g - Q_h = tau + J_c^T f                                  (Eq 15)

- ``M`` holds the rigid-body inertia plus the added mass (joint armature and leg masses, as in
  the twin), ``C qdot`` the Coriolis terms, ``g`` gravity less buoyancy (``gravcomp``), and
  ``Q_h`` the water's force on each body from its velocity relative to the *measured* fluid
  velocity: all from one ``mj_inverse`` on the watered model (:mod:`aquawalk.water`: the water's
  generalized force is a passive force, which ``mj_inverse`` takes off ``qfrc_inverse``), with
  contacts switched off;
- the trunk's slides carry no actuator (``tau = 0`` there): their rows are supplied by
  ``J_c^T f``, the sole wrenches of Eq 16-17 (:mod:`~aquawalk.control.sole_qp`); the moment row
  asks for the centre of pressure at the planner's Uzmp held inside the loaded soles. On the boom
  mount the rig holds the pitch; on the free mount the pitch row is one more unactuated row,
  which the ground wrench leaves as ``pitch_residual`` for the controller's pitch loop;
- the actuator efforts are then ``tau = (M qddot + C qdot + g - Q_h) - J_c^T f`` on the legs' rows,
  and each cylinder's force is its joint effort over its moment arm (the hip's slider of Fig 10).

The controller's tick (:mod:`~aquawalk.control.tick`) runs this on :attr:`InverseDynamics.data`
every period; :meth:`InverseDynamics.generalized_force` is the same call for one motion.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import water
from ..params import Params
from ..sim.model import compile_model, joint_dof_index, joint_names

FloatArray = NDArray[np.float64]


class InverseDynamics:
    """Eq 15 on a watered model compiled from the believed ``params`` (no contacts, no sensors)."""

    def __init__(self, params: Params, *, compiled: bool | None = None) -> None:
        self.params = params
        m = compile_model(params)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
            mujoco.mjtDisableBit.mjDSBL_SENSOR
        )
        self.model, self.data = m, mujoco.MjData(m)
        self.compiled = bool(params.control.compiled if compiled is None else compiled)
        water.attach(m, self.data, self.compiled)
        wm = water.model_water(m)
        assert wm is not None, "the twin's model carries its water"
        #: the water the controller believes in (its bodies' records) and its state (the sensed flow)
        self.water = wm
        self.water_state = water.water_state(self.data)
        self.joint_names = joint_names(params)
        #: each joint's qvel address, by name
        self.dof = {n: joint_dof_index(m, n) for n in self.joint_names}

    def generalized_force(
        self, qpos: ArrayLike, qvel: ArrayLike, qacc: ArrayLike, v_fluid_world: ArrayLike
    ) -> FloatArray:
        """``M qddot + C qdot + g - Q_h`` of Eq 15 (N, N m; the model's qvel order) for a motion in
        a flow of velocity ``v_fluid_world`` (3,: m/s, world) and no acceleration: what actuators
        and ground together must supply. The state is left in :attr:`data`."""
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        d.qacc[:] = qacc
        w = self.water_state[0]
        w["given"], w["velocity"], w["acceleration"] = 1.0, np.asarray(v_fluid_world, dtype=float), 0.0
        mujoco.mj_inverse(self.model, d)
        water.raise_pending()
        return np.array(d.qfrc_inverse)


__all__ = ["InverseDynamics"]
