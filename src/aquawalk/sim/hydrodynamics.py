"""Hydrodynamic forces on the twin: damping on the velocity relative to the current, Morison inertia.

Per body ``b`` (trunk, boom, the two parts of each leg), with ``v_rel = v_fluid - v_b`` at the
body's centre of mass (Eq 4, physical sign, see :mod:`aquawalk.hydro.uip`)::

    F_b = D_b(v_rel) + (rho V_b + m'_b) dv_fluid/dt

- Trunk: ``D = (X_u + X_u|u| |v_rel|) v_rel`` per axis, X_u and X_u|u| from ``[body]`` along x,
  scaled by ``robot.trunk_damping_z_ratio`` along z.
- Boom and leg parts: cylinders in cross-flow. Quadratic coefficient ``1/2 rho C_d d l``; linear
  coefficient that times ``v_c = X_u / X_u|u|`` of the trunk (the speed at which the trunk's
  CFD fit has equal linear and quadratic parts, 0.138 m/s), for want of a measured value. For a
  leg only the component of ``v_rel`` normal to the leg axis is damped; the boom (along y) sees
  all of x and z.
- Morison inertia term ``(rho V + m') a_fluid``: Froude-Krylov (``rho V = m (1 - lambda)``) plus
  added mass, zero in a steady current; x and z components.

The added mass itself is in the model's inertia (see :mod:`aquawalk.sim.model`); buoyancy is
``gravcomp``. Forces go into ``data.xfrc_applied`` at each body's centre of mass and are
evaluated from the state at the start of the step (explicit). In still water every term is
``-c |v| v`` or ``-c v`` with ``c >= 0``: the fluid never adds energy.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..compiled import jitable
from ..native import mj_comPos, mj_comVel, mj_kinematics, mj_objectVelocity
from ..params import Params
from ..robot import mass_properties
from ._buffers import float_view

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class DampingCoefficients:
    """Linear (N s/m) and quadratic (N s^2/m^2) damping and Morison mass (kg) of one body."""

    linear_x: float
    quadratic_x: float
    linear_z: float
    quadratic_z: float
    morison_mass_x_kg: float
    morison_mass_z_kg: float


def crossover_speed(params: Params) -> float:
    """``v_c = X_u / X_u|u|`` of the trunk, m/s (0 when the trunk has no quadratic damping)."""
    b = params.body
    return b.linear_damping / b.quadratic_damping if b.quadratic_damping > 0.0 else 0.0


def body_coefficients(params: Params) -> dict[str, DampingCoefficients]:
    """Coefficients by part: ``trunk``, ``boom``, ``leg_upper``, ``leg_lower`` (each leg alike).

    For the leg parts ``*_x`` are the cross-flow coefficients (normal to the leg axis) and
    ``*_z`` are zero (no axial drag).
    """
    rho = params.fluid.density
    b, r, leg = params.body, params.robot, params.robot.leg
    mp = mass_properties(params)
    vc = crossover_speed(params)
    zr = r.trunk_damping_z_ratio
    trunk = DampingCoefficients(
        linear_x=b.linear_damping,
        quadratic_x=b.quadratic_damping,
        linear_z=zr * b.linear_damping,
        quadratic_z=zr * b.quadratic_damping,
        morison_mass_x_kg=b.mass * (1.0 - b.buoyancy_factor) + mp.trunk_added_mass_x_kg,
        morison_mass_z_kg=b.mass * (1.0 - b.buoyancy_factor) + mp.trunk_added_mass_z_kg,
    )
    qb = 0.5 * rho * r.boom.drag_coefficient * r.boom.diameter * r.boom.wetted_length
    boom_m = r.boom.mass * (1.0 - r.boom.buoyancy_factor) + r.boom.added_mass
    boom = DampingCoefficients(qb * vc, qb, qb * vc, qb, boom_m, boom_m)
    q_per_m = 0.5 * rho * leg.drag_coefficient * leg.diameter
    q_up = q_per_m * leg.upper_length
    q_lo = q_per_m * leg.lower_length
    m_up = mp.upper_leg_mass_kg * (1.0 - leg.buoyancy_factor) + mp.upper_leg_added_mass_kg
    m_lo = mp.lower_leg_mass_kg * (1.0 - leg.buoyancy_factor) + mp.lower_leg_added_mass_kg
    return {
        "trunk": trunk,
        "boom": boom,
        "leg_upper": DampingCoefficients(q_up * vc, q_up, 0.0, 0.0, m_up, m_up),
        "leg_lower": DampingCoefficients(q_lo * vc, q_lo, 0.0, 0.0, m_lo, m_lo),
    }


def locked_drag_n(params: Params, speed_mps: float) -> float:
    """Drag (N) on the whole robot, legs vertical and locked, towed along x at ``speed`` in still water.

    Sum over trunk, boom and the four leg parts of ``(X_lin + X_quad |u|) u`` (all move at u).
    """
    c = body_coefficients(params)
    u = abs(speed_mps)
    total = 0.0
    for name, n in (("trunk", 1), ("boom", 1), ("leg_upper", 2), ("leg_lower", 2)):
        total += n * (c[name].linear_x + c[name].quadratic_x * u) * u
    return math.copysign(total, speed_mps)


class FluidForces:
    """Writes the hydrodynamic forces of the module docstring into ``data.xfrc_applied``.

    Leg part centre-of-mass velocities are computed from the planar kinematics (qpos/qvel):
    cheaper than MuJoCo's per-body velocity queries and exact for this tree.
    """

    def __init__(self, params: Params, model: mujoco.MjModel) -> None:
        c = body_coefficients(params)
        self.trunk, self.boom = c["trunk"], c["boom"]
        self.upper, self.lower = c["leg_upper"], c["leg_lower"]
        leg = params.robot.leg
        self.upper_com_m = leg.upper_length / 2.0  # below the hip along the leg
        self.lower_com_m = leg.lower_length / 2.0  # above the sole along the leg

        def bid(name: str) -> int:
            return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name))

        ids = (
            bid("trunk"),
            bid("boom"),
            bid("leg1_upper"),
            bid("leg1_lower"),
            bid("leg2_upper"),
            bid("leg2_lower"),
        )
        if ids != (1, 2, 3, 4, 5, 6):
            raise RuntimeError(f"unexpected body layout {ids}")
        #: extra force (N, world x, y, z) on the trunk's centre of mass, e.g. a tow or a push
        self.external_trunk_force = np.zeros(3)
        #: last computed hydrodynamic force on the trunk alone (N, x and z)
        self.trunk_force = np.zeros(2)
        self._data: mujoco.MjData | None = None
        self._xfrc: memoryview[float] | None = None

    # The coefficients (assignable, e.g. to study a modified fluid) are kept also as a tuple of
    # plain floats in the order apply_state unpacks them, rebuilt whenever one is assigned.
    @property
    def trunk(self) -> DampingCoefficients:
        return self._trunk

    @trunk.setter
    def trunk(self, value: DampingCoefficients) -> None:
        self._trunk = value
        self._pack()

    @property
    def boom(self) -> DampingCoefficients:
        return self._boom

    @boom.setter
    def boom(self, value: DampingCoefficients) -> None:
        self._boom = value
        self._pack()

    @property
    def upper(self) -> DampingCoefficients:
        return self._upper

    @upper.setter
    def upper(self, value: DampingCoefficients) -> None:
        self._upper = value
        self._pack()

    @property
    def lower(self) -> DampingCoefficients:
        return self._lower

    @lower.setter
    def lower(self, value: DampingCoefficients) -> None:
        self._lower = value
        self._pack()

    def _pack(self) -> None:
        parts = self.__dict__
        if not all(f"_{n}" in parts for n in ("trunk", "boom", "upper", "lower")):
            return  # still being built
        t, b, up, lo = self._trunk, self._boom, self._upper, self._lower
        self._coef = (
            t.linear_x, t.quadratic_x, t.morison_mass_x_kg,
            t.linear_z, t.quadratic_z, t.morison_mass_z_kg,
            b.linear_x, b.quadratic_x, b.morison_mass_x_kg,
            b.linear_z, b.quadratic_z, b.morison_mass_z_kg,
            up.linear_x, up.quadratic_x, up.morison_mass_x_kg, up.morison_mass_z_kg,
            lo.linear_x, lo.quadratic_x, lo.morison_mass_x_kg, lo.morison_mass_z_kg,
        )  # fmt: skip

    def apply(self, data: mujoco.MjData, v_fluid: FloatArray, a_fluid: FloatArray) -> None:
        """Compute and store all forces for the current state (qpos/qvel) and current."""
        vfx, _vfy, vfz = np.asarray(v_fluid, dtype=float).tolist()
        afx, _afy, afz = np.asarray(a_fluid, dtype=float).tolist()
        self.apply_state(data, data.qpos.tolist(), data.qvel.tolist(), vfx, vfz, afx, afz)

    def apply_state(
        self,
        data: mujoco.MjData,
        qpos: Sequence[float],
        qvel: Sequence[float],
        vfx: float,
        vfz: float,
        afx: float,
        afz: float,
    ) -> None:
        """:meth:`apply` from ``qpos``/``qvel`` already read as floats and the current's x, z parts.

        The simulator's fast path: forces are written element by element through a memoryview of
        ``data.xfrc_applied`` (no temporary arrays).
        """
        if data is not self._data:
            self._data = data
            self._xfrc = float_view(data.xfrc_applied)
        _x, _z, q1, l1, q2, l2 = qpos
        xd, zd, q1d, l1d, q2d, l2d = qvel
        e0, e1, e2 = self.external_trunk_force.tolist()
        (
            tlx, tqx, tmx, tlz, tqz, tmz,
            blx, bqx, bmx, blz, bqz, bmz,
            ulx, uqx, umx, umz, llx, lqx, lmx, lmz,
        ) = self._coef  # fmt: skip
        au, al = self.upper_com_m, self.lower_com_m
        f = self._xfrc
        assert f is not None
        # rows of 6 (force x, y, z, torque x, y, z); bodies 1..6
        rx, rz = vfx - xd, vfz - zd
        fx = (tlx + tqx * abs(rx)) * rx + tmx * afx
        fz = (tlz + tqz * abs(rz)) * rz + tmz * afz
        tf = self.trunk_force
        tf[0] = fx
        tf[1] = fz
        f[6] = fx + e0
        f[7] = e1
        f[8] = fz + e2
        f[12] = (blx + bqx * abs(rx)) * rx + bmx * afx
        f[14] = (blz + bqz * abs(rz)) * rz + bmz * afz
        row = 18
        for q, ell, qd, elld in ((q1, l1, q1d, l1d), (q2, l2, q2d, l2d)):
            s, c = math.sin(q), math.cos(q)
            # normal to the leg (direction of motion for a positive Qdot): (cos Q, sin Q)
            # upper part: centre of mass at hip + a_u (sin Q, -cos Q)
            wn = (vfx - xd - au * qd * c) * c + (vfz - zd - au * qd * s) * s
            fn = (ulx + uqx * abs(wn)) * wn
            f[row] = fn * c + umx * afx
            f[row + 2] = fn * s + umz * afz
            # lower part: centre of mass at hip + (L - a_l) (sin Q, -cos Q)
            arm = ell - al
            wn = (vfx - xd - elld * s - arm * qd * c) * c + (vfz - zd + elld * c - arm * qd * s) * s
            fn = (llx + lqx * abs(wn)) * wn
            f[row + 6] = fn * c + lmx * afx
            f[row + 8] = fn * s + lmz * afz
            row += 12


class FreeFluidForces(FluidForces):
    """The same forces on the free mount, where the trunk pitches and each foot has its ankle.

    Body velocities come from MuJoCo (``mj_objectVelocity`` at each centre of mass, after
    ``mj_kinematics``/``mj_comPos``/``mj_comVel`` for the state at the start of the step), since
    the planar shortcut of :class:`FluidForces` assumes a trunk that does not rotate. Per body:

    - trunk: the x, z damping and Morison terms of :class:`FluidForces`, plus the pitch damping of
      :func:`aquawalk.robot.trunk_pitch_hydrodynamics`, ``tau_y = -(c_1 + c_2 |w|) w`` on the
      trunk's angular velocity relative to the water (a uniform current does not rotate);
    - boom: as on the boom mount (it rotates with the trunk about its own axis);
    - leg parts: cross-flow drag normal to the leg's axis (the body's z axis in the world);
    - the two sole plates (``leg{i}_foot``, 50 g each): no damping and no Morison term (2 % of a
      leg's mass, 0.1 m long next to the floor).
    """

    def __init__(self, params: Params, model: mujoco.MjModel) -> None:
        from ..robot import trunk_pitch_hydrodynamics

        self._model = model
        c = body_coefficients(params)
        self._trunk = c["trunk"]
        self._boom = c["boom"]
        self._upper = c["leg_upper"]
        self._lower = c["leg_lower"]
        self._pack()
        pitch = trunk_pitch_hydrodynamics(params)
        self.pitch_linear, self.pitch_quadratic = pitch.linear_nms, pitch.quadratic_nms2
        leg = params.robot.leg
        self.upper_com_m = leg.upper_length / 2.0
        self.lower_com_m = leg.lower_length / 2.0

        def bid(name: str) -> int:
            return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name))

        self._trunk_id, self._boom_id = bid("trunk"), bid("boom")
        self._legs = tuple((bid(f"leg{i}_upper"), bid(f"leg{i}_lower")) for i in (1, 2))
        self.external_trunk_force = np.zeros(3)
        self.trunk_force = np.zeros(2)
        #: last computed hydrodynamic pitch moment on the trunk, N m (about +y)
        self.trunk_pitch_moment = 0.0
        self._v6 = np.zeros(6)
        self._data = None
        self._xfrc = None

    def _velocity(self, data: mujoco.MjData, body: int) -> tuple[float, float, float]:
        """(v_x, v_z, w_y) of ``body``'s centre of mass, world frame."""
        v = self._v6
        mujoco.mj_objectVelocity(self._model, data, mujoco.mjtObj.mjOBJ_BODY, body, v, 0)
        w = v.tolist()
        return w[3], w[5], w[1]

    def apply_state(
        self,
        data: mujoco.MjData,
        qpos: Sequence[float],
        qvel: Sequence[float],
        vfx: float,
        vfz: float,
        afx: float,
        afz: float,
    ) -> None:
        m = self._model
        mujoco.mj_kinematics(m, data)
        mujoco.mj_comPos(m, data)
        mujoco.mj_comVel(m, data)
        xf = data.xfrc_applied
        xf[:] = 0.0
        (
            tlx, tqx, tmx, tlz, tqz, tmz,
            blx, bqx, bmx, blz, bqz, bmz,
            ulx, uqx, umx, umz, llx, lqx, lmx, lmz,
        ) = self._coef  # fmt: skip
        e0, e1, e2 = self.external_trunk_force.tolist()
        vx, vz, wy = self._velocity(data, self._trunk_id)
        rx, rz = vfx - vx, vfz - vz
        fx = (tlx + tqx * abs(rx)) * rx + tmx * afx
        fz = (tlz + tqz * abs(rz)) * rz + tmz * afz
        tau = -(self.pitch_linear + self.pitch_quadratic * abs(wy)) * wy
        self.trunk_force[0], self.trunk_force[1] = fx, fz
        self.trunk_pitch_moment = tau
        t = self._trunk_id
        xf[t, 0], xf[t, 1], xf[t, 2], xf[t, 4] = fx + e0, e1, fz + e2, tau
        vx, vz, _ = self._velocity(data, self._boom_id)
        rx, rz = vfx - vx, vfz - vz
        b = self._boom_id
        xf[b, 0] = (blx + bqx * abs(rx)) * rx + bmx * afx
        xf[b, 2] = (blz + bqz * abs(rz)) * rz + bmz * afz
        xmat = data.xmat
        for parts in self._legs:
            for body, (lin, quad, mx, mz) in zip(
                parts, ((ulx, uqx, umx, umz), (llx, lqx, lmx, lmz)), strict=True
            ):
                vx, vz, _ = self._velocity(data, body)
                axis = xmat[body].tolist()  # row-major 3x3: the z axis is the third column
                nx, nz = axis[8], -axis[2]  # normal to the axis (a_x, a_z) in the x-z plane
                wn = (vfx - vx) * nx + (vfz - vz) * nz
                fn = (lin + quad * abs(wn)) * wn
                xf[body, 0] = fn * nx + mx * afx
                xf[body, 2] = fn * nz + mz * afz


def make_fluid_forces(params: Params, model: mujoco.MjModel) -> FluidForces:
    """The hydrodynamic forces for ``robot.mount``: :class:`FluidForces` or :class:`FreeFluidForces`."""
    if params.robot.mount == "free":
        return FreeFluidForces(params, model)
    return FluidForces(params, model)


# ---- the same law as compiled helpers (:func:`~aquawalk.compiled.jitable`): plain Python when
# called from Python, compiled into the kernel that calls them. The one compiled form of the law,
# used by the simulator's compiled step (:mod:`.step_kernel`, with the current's acceleration) and
# by the controller's compiled tick (:mod:`aquawalk.control.tick`, with ``a_fluid = 0``). The
# classes above are their oracle: the same operations in the same order, so that the two agree
# bit for bit (``tests/test_compiled_step.py``).
#
# ``coef`` (20,) holds the coefficients in the order of ``FluidForces._coef``: trunk (linear,
# quadratic, Morison mass) along x then z, the boom likewise, then the upper and the lower leg
# part (cross-flow linear, quadratic, Morison mass x, Morison mass z). Forces and torques (N, N m)
# go into ``xfrc`` (nbody, 6: force x, y, z, torque x, y, z, world frame, at each body's centre of
# mass); ``trunk_out`` (3,) receives the trunk's own hydrodynamic force (x, z, N) and pitch moment
# (N m, 0 on the boom mount).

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
