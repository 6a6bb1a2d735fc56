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
  the twin), ``C qdot`` the Coriolis terms, ``g`` gravity less buoyancy (``gravcomp``): all from
  ``mj_inverse`` with contacts switched off;
- ``Q_h`` is the hydrodynamic force on each body from its velocity relative to the fluid,
  computed with :class:`aquawalk.sim.hydrodynamics.FluidForces` from the *measured* fluid
  velocity and mapped to joint space with ``mj_applyFT`` (:meth:`InverseDynamics.hydrodynamic_force`);
- the trunk's two slides (x, z) carry no actuator (``tau = 0`` there): their rows are supplied
  by ``J_c^T f``, the wrench of Eq 16-17 that :class:`~aquawalk.control.force_qp.ContactForceQP`
  distributes over the soles as a force and a moment per foot (the moment bounded by the loaded
  sole's extent times its normal force, :mod:`~aquawalk.control.foot_wrench_qp`) inside the friction
  cone; the moment row asks for the centre of pressure at the planner's Uzmp held inside the
  loaded soles. On the boom mount the rig holds the pitch; on the free mount the pitch row is
  one more unactuated row, which the ground wrench leaves as ``pitch_residual_nm`` (the
  difference between the moment the reference motion needs and the one the planner's Uzmp
  gives) for the controller's pitch loop;
- the actuator efforts are then ``tau = (M qddot + C qdot + g - Q_h) - J_c^T f`` on the legs' rows,
  and each cylinder's force is its joint effort over its moment arm (the hip's slider of Fig 10).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..params import Params
from ..sim.hydrodynamics import make_fluid_forces
from ..sim.model import actuator_names, compile_model, joint_names
from .foot_wrench_qp import FootWrenchQP, FootWrenchSolution

FloatArray = NDArray[np.float64]

#: contact points in the order heel1, toe1, heel2, toe2 (sites of the model)
CONTACT_SITES: tuple[str, ...] = ("leg1_heel", "leg1_toe", "leg2_heel", "leg2_toe")


@dataclasses.dataclass(frozen=True)
class InverseDynamicsResult:
    """Actuator forces (N; N m for the ankles; the model's actuator order), contact wrenches and the
    Eq 15 terms."""

    actuator_force_n: FloatArray  # (n_actuators,)
    joint_effort: FloatArray  # (n_actuators,) N m for Q and the ankles, N for L
    generalized_force: FloatArray  # (nv,) M qdd + C + g - D, before contacts
    contact: FootWrenchSolution
    #: the foot wrenches as forces at the heel and toe points (heel1, toe1, heel2, toe2), ``[f_x, f_z]``
    forces: FloatArray
    #: centre of pressure the feet were asked for (m) and the one they give
    cop_target_x: float
    cop_x: float
    #: Eq 15's pitch row the ground wrench leaves unbalanced (free mount), N m; 0 on the boom mount
    pitch_residual_nm: float


class InverseDynamics:
    """Eq 15-17 for reference motions, on a model compiled from the believed ``params``."""

    def __init__(self, params: Params, *, moment_weight: float = 100.0) -> None:
        self.params = params
        self.model = compile_model(params)
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.data = mujoco.MjData(self.model)
        self.fluid = make_fluid_forces(params, self.model)
        self.qp = FootWrenchQP(2, params.body.friction, moment_weight=moment_weight)
        m = self.model
        self.joint_names = joint_names(params)
        self.actuator_names = actuator_names(params)
        self._sites = [int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s)) for s in CONTACT_SITES]
        #: the body carrying each sole (rigid with the rod on the boom mount, its own body on the free)
        self._foot_body = [int(m.site_bodyid[self._sites[2 * i]]) for i in range(2)]
        self._bodies = [b for b in range(1, m.nbody)]
        self._qfrc_h = np.zeros(m.nv)
        self._ankles = np.zeros((2, 2))
        self._extent = np.zeros((2, 2))
        self._zero3 = np.zeros(3)
        self._f3 = np.zeros(3)
        self._t3 = np.zeros(3)
        dof = {
            n: int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in self.joint_names
        }
        self._pitch_dof = dof.get("pitch", -1)
        self._actuated = np.array(
            [dof[n] for n in ("Q1", "Q2", "L1", "L2", "ankle1", "ankle2") if n in self.actuator_names]
        )

    def hydrodynamic_force(self, v_fluid_world: FloatArray) -> FloatArray:
        """``Q_h = -D(q, qdot) qdot`` of Eq 15 in joint space (N, N m) for the state in ``self.data``."""
        d = self.data
        d.xfrc_applied[:] = 0.0
        self.fluid.apply(d, v_fluid_world, self._zero3)
        q = self._qfrc_h
        q[:] = 0.0
        for b in self._bodies:
            f = d.xfrc_applied[b]
            if f[0] != 0.0 or f[2] != 0.0 or f[4] != 0.0:
                mujoco.mj_applyFT(self.model, d, f[:3], f[3:6], d.xipos[b], b, q)
        return q

    def generalized_force(
        self, qpos: FloatArray, qvel: FloatArray, qacc: FloatArray, v_fluid_world: FloatArray
    ) -> FloatArray:
        """``M qddot + C qdot + g - Q_h`` of Eq 15 (N, N m; the model's qvel order).

        What actuators and ground together must supply for the motion; the state is left in
        ``self.data`` (positions, sites and actuator moment arms of ``qpos``).
        """
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        d.qacc[:] = qacc
        mujoco.mj_inverse(self.model, d)
        return np.asarray(d.qfrc_inverse - self.hydrodynamic_force(v_fluid_world))

    def sole_extent(self, contact_active: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Fill the feet's ankle points and loaded extents (from the heel and toe points whose
        switches are closed) for the state in ``self.data``; returns which feet are loaded."""
        d = self.data
        feet = np.zeros(2, dtype=bool)
        for i in range(2):
            ax = float(d.xpos[self._foot_body[i], 0])
            self._ankles[i, 0] = ax
            self._ankles[i, 1] = float(d.xpos[self._foot_body[i], 2])
            xs = [
                float(d.site_xpos[self._sites[2 * i + k], 0]) - ax
                for k in (0, 1)
                if contact_active[2 * i + k]
            ]
            feet[i] = bool(xs)
            self._extent[i] = (min(xs), max(xs)) if xs else (0.0, 0.0)
        return feet

    def solve(
        self,
        qpos: FloatArray,
        qvel: FloatArray,
        qacc: FloatArray,
        v_fluid_world: FloatArray,
        contact_active: NDArray[np.bool_],
        cop_x_m: float,
    ) -> InverseDynamicsResult:
        """Actuator forces for the reference ``qpos, qvel, qacc`` (the model's qpos/qvel order).

        ``v_fluid_world``: (3,) fluid velocity estimate (m/s); ``contact_active``: (4,) which of
        heel1, toe1, heel2, toe2 bear load; ``cop_x_m``: where the centre of pressure should be
        (Eq 16's moment row: the planner's Uzmp), held inside the loaded soles.
        """
        m, d = self.model, self.data
        tau = self.generalized_force(qpos, qvel, qacc, v_fluid_world)
        com_x, com_z = float(qpos[0]), float(qpos[1])
        feet = self.sole_extent(contact_active)
        lo = [self._ankles[i, 0] + self._extent[i, 0] for i in range(2) if feet[i]]
        hi = [self._ankles[i, 0] + self._extent[i, 1] for i in range(2) if feet[i]]
        cop = min(max(cop_x_m, min(lo)), max(hi)) if lo else cop_x_m
        fx, fz = float(tau[0]), float(tau[1])
        # moment about the CoM of (fx, fz) applied at (cop, 0): r_z fx - r_x fz
        w = np.array([fx, fz, -com_z * fx - (cop - com_x) * fz])
        rel = self._ankles - np.array([com_x, com_z])
        sol = self.qp.solve(rel, self._extent, feet, w)
        # tau - J_c^T f: mj_applyFT adds J^T of a wrench, so apply minus the ground's wrench on each foot
        effort = tau.copy()
        f3, t3 = self._f3, self._t3
        forces = np.zeros((4, 2))
        for i in range(2):
            if not feet[i]:
                continue
            wx, wz, mom = sol.wrenches[i]
            f3[0], f3[2] = -wx, -wz
            t3[1] = mom  # the ground's pure moment about +y is -m
            mujoco.mj_applyFT(m, d, f3, t3, d.xpos[self._foot_body[i]], self._foot_body[i], effort)
            # the same wrench as heel and toe forces (for logs and the light-foot rule)
            r, t = self._extent[i]
            share_toe = (mom / wz - r) / (t - r) if wz > 0 and t > r else 0.5
            forces[2 * i, :] = (wx * (1 - share_toe), wz * (1 - share_toe))
            forces[2 * i + 1, :] = (wx * share_toe, wz * share_toe)
        joint = effort[self._actuated]
        force = np.empty(len(self._actuated))
        for j in range(len(self._actuated)):
            arm = self._moment_arm(j, int(self._actuated[j]))
            force[j] = joint[j] / arm if arm != 0.0 else 0.0
        residual = float(effort[self._pitch_dof]) if self._pitch_dof >= 0 else 0.0
        return InverseDynamicsResult(
            actuator_force_n=force,
            joint_effort=joint,
            generalized_force=tau,
            contact=sol,
            forces=forces,
            cop_target_x=cop,
            cop_x=sol.cop_x(self._ankles[:, 0]),
            pitch_residual_nm=residual,
        )

    def _moment_arm(self, actuator: int, dof: int) -> float:
        """Moment arm of ``actuator`` on ``dof`` (sparse ``actuator_moment`` row)."""
        d = self.data
        start = int(d.moment_rowadr[actuator])
        for k in range(start, start + int(d.moment_rownnz[actuator])):
            if int(d.moment_colind[k]) == dof:
                return float(d.actuator_moment[k])
        return 0.0
