"""The hydrodynamic forces of :mod:`.hydrodynamics` (Eq 4 and the Morison inertia term) as compiled
helpers: the one compiled form of the law, used by the simulator's compiled step
(:mod:`.step_kernel`, the current's acceleration included) and by the controller's compiled tick
(:mod:`aquawalk.control.tick`, with ``a_fluid = 0``).

They are :func:`~aquawalk.compiled.jitable`: plain Python when called from Python, compiled into
the kernel that calls them. :class:`.hydrodynamics.FluidForces` and
:class:`.hydrodynamics.FreeFluidForces` are their oracle: the same operations in the same order,
so that the two agree bit for bit (``tests/test_compiled_step.py``).

``coef`` (20,) holds the coefficients in the order of ``FluidForces._coef``: trunk (linear,
quadratic, Morison mass) along x then z, the boom likewise, then the upper and the lower leg part
(cross-flow linear, quadratic, Morison mass x, Morison mass z). Forces and torques (N, N m) go
into ``xfrc`` (nbody, 6: force x, y, z, torque x, y, z, world frame, at each body's centre of
mass); ``trunk_out`` (3,) receives the trunk's own hydrodynamic force (x, z, N) and pitch moment
(N m, 0 on the boom mount).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable
from ..native import mj_comPos, mj_comVel, mj_kinematics, mj_objectVelocity

FloatArray = NDArray[np.float64]

MJOBJ_BODY = 1  # mujoco.mjtObj.mjOBJ_BODY


@jitable
def boom_fluid_forces(
    coef: FloatArray, upper_com: float, lower_com: float, qpos: FloatArray, qvel: FloatArray,
    vfx: float, vfz: float, afx: float, afz: float, ext: FloatArray, xfrc: FloatArray,
    trunk_out: FloatArray,
) -> None:  # fmt: skip
    """:meth:`.hydrodynamics.FluidForces.apply_state` on the boom mount (bodies 1..6: trunk, boom,
    leg 1 upper, lower, leg 2 upper, lower): the leg parts' velocities from the planar kinematics.

    ``vfx, vfz`` (m/s), ``afx, afz`` (m/s^2): the current's velocity and acceleration; ``ext``
    (3,): the external force on the trunk (N); ``upper_com``, ``lower_com``: the leg parts'
    centres of mass below the hip and above the sole (m). Only the entries written are changed.
    """
    xd, zd = qvel[0], qvel[1]
    rx, rz = vfx - xd, vfz - zd
    fx = (coef[0] + coef[1] * abs(rx)) * rx + coef[2] * afx
    fz = (coef[3] + coef[4] * abs(rz)) * rz + coef[5] * afz
    trunk_out[0], trunk_out[1], trunk_out[2] = fx, fz, 0.0
    xfrc[1, 0] = fx + ext[0]
    xfrc[1, 1] = ext[1]
    xfrc[1, 2] = fz + ext[2]
    xfrc[2, 0] = (coef[6] + coef[7] * abs(rx)) * rx + coef[8] * afx
    xfrc[2, 2] = (coef[9] + coef[10] * abs(rz)) * rz + coef[11] * afz
    au, al = upper_com, lower_com
    for leg in range(2):
        q, ell, qd, elld = qpos[2 + 2 * leg], qpos[3 + 2 * leg], qvel[2 + 2 * leg], qvel[3 + 2 * leg]
        s, c = math.sin(q), math.cos(q)
        body = 3 + 2 * leg
        # normal to the leg (direction of motion for a positive Qdot): (cos Q, sin Q)
        # upper part: centre of mass at hip + a_u (sin Q, -cos Q)
        wn = (vfx - xd - au * qd * c) * c + (vfz - zd - au * qd * s) * s
        fn = (coef[12] + coef[13] * abs(wn)) * wn
        xfrc[body, 0] = fn * c + coef[14] * afx
        xfrc[body, 2] = fn * s + coef[15] * afz
        # lower part: centre of mass at hip + (L - a_l) (sin Q, -cos Q)
        arm = ell - al
        wn = (vfx - xd - elld * s - arm * qd * c) * c + (vfz - zd + elld * c - arm * qd * s) * s
        fn = (coef[16] + coef[17] * abs(wn)) * wn
        xfrc[body + 1, 0] = fn * c + coef[18] * afx
        xfrc[body + 1, 2] = fn * s + coef[19] * afz


@jitable
def free_fluid_forces(
    m: int, d: int, coef: FloatArray, pitch_linear: float, pitch_quadratic: float,
    bodies: NDArray[np.int64], vfx: float, vfz: float, afx: float, afz: float, ext: FloatArray,
    xfrc: FloatArray, xmat: FloatArray, v6: FloatArray, trunk_out: FloatArray,
) -> None:  # fmt: skip
    """:meth:`.hydrodynamics.FreeFluidForces.apply_state` on the free mount: the body velocities
    from MuJoCo (``m``, ``d``: the model's and data's addresses; ``xmat`` the data's, ``v6`` a
    scratch of 6), the trunk's pitch damping (``pitch_linear`` N m s, ``pitch_quadratic``
    N m s^2), cross-flow drag normal to each leg part's axis. ``bodies`` (6,): the ids of trunk,
    boom, leg 1 upper, lower, leg 2 upper, lower. ``xfrc`` is zeroed first."""
    mj_kinematics(m, d)
    mj_comPos(m, d)
    mj_comVel(m, d)
    xfrc[:, :] = 0.0
    v6p = v6.ctypes.data
    trunk, boom = bodies[0], bodies[1]
    mj_objectVelocity(m, d, MJOBJ_BODY, trunk, v6p, 0)
    vx, vz, wy = v6[3], v6[5], v6[1]
    rx, rz = vfx - vx, vfz - vz
    fx = (coef[0] + coef[1] * abs(rx)) * rx + coef[2] * afx
    fz = (coef[3] + coef[4] * abs(rz)) * rz + coef[5] * afz
    tau = -(pitch_linear + pitch_quadratic * abs(wy)) * wy
    trunk_out[0], trunk_out[1], trunk_out[2] = fx, fz, tau
    xfrc[trunk, 0], xfrc[trunk, 1], xfrc[trunk, 2], xfrc[trunk, 4] = fx + ext[0], ext[1], fz + ext[2], tau
    mj_objectVelocity(m, d, MJOBJ_BODY, boom, v6p, 0)
    rx, rz = vfx - v6[3], vfz - v6[5]
    xfrc[boom, 0] = (coef[6] + coef[7] * abs(rx)) * rx + coef[8] * afx
    xfrc[boom, 2] = (coef[9] + coef[10] * abs(rz)) * rz + coef[11] * afz
    for k in range(4):
        body = bodies[2 + k]
        c0 = 12 if k % 2 == 0 else 16  # upper, lower part
        mj_objectVelocity(m, d, MJOBJ_BODY, body, v6p, 0)
        nx, nz = xmat[body, 8], -xmat[body, 2]  # normal to the axis (a_x, a_z) in the x-z plane
        wn = (vfx - v6[3]) * nx + (vfz - v6[5]) * nz
        fn = (coef[c0] + coef[c0 + 1] * abs(wn)) * wn
        xfrc[body, 0] = fn * nx + coef[c0 + 2] * afx
        xfrc[body, 2] = fn * nz + coef[c0 + 3] * afz
