"""MPC pattern generator on the linearized Uzmp (Eq 9-12), jerk input, input blocking.

The prediction over ``Np`` samples is condensed: with ``s_0`` the current state and the jerk
sequence ``U = M v`` (``v`` the ``Nc`` free values, the last one held to the end of the horizon),

    Y = Px s_0 + Pu M v          (Uzmp at samples 1..Np, without the affine term)
    S_i = A^i s_0 + sum_j A^(i-1-j) B u_j

and the cost is

    J = q ||Y - (R - offset)||^2 + r ||M v||^2 + q_T (xi_Np - (R_Np - offset))^2

with ``xi = x + c xdot`` the divergent component of motion (:attr:`JerkModel.divergent_row`).
Unconstrained, ``v* = -H^-1 f(s_0, R)`` is linear: the first jerk is ``u_0 = k0 + Kr . R - Kx . s_0``,
precomputed once, so that an update is two dot products.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from ..compiled import jitable
from ..errors import ParameterError
from ..params import MpcParams
from .planner import FloatArray, JerkModel, Planner


@dataclasses.dataclass(frozen=True)
class Prediction:
    """Condensed prediction matrices of the jerk model over ``Np`` samples with ``Nc`` free inputs.

    ``Px`` (Np, 3), ``Pu`` (Np, Np): Uzmp at samples 1..Np from the state and the jerks;
    ``Sx`` (Np, 3, 3), ``Su`` (Np, 3, Np): the states; ``M`` (Np, Nc): input blocking.
    """

    Px: FloatArray
    Pu: FloatArray
    Sx: FloatArray
    Su: FloatArray
    M: FloatArray

    @classmethod
    def build(cls, model: JerkModel, np_: int, nc: int) -> Prediction:
        a, b, c = model.A, model.B, model.C
        sx = np.empty((np_, 3, 3))
        su = np.zeros((np_, 3, np_))
        power = np.eye(3)
        powers_b = np.empty((np_, 3))
        for i in range(np_):
            powers_b[i] = power @ b  # A^i B
            power = a @ power
            sx[i] = power  # A^(i+1)
        for i in range(np_):
            for j in range(i + 1):
                su[i, :, j] = powers_b[i - j]
        m = np.zeros((np_, nc))
        m[np.arange(np_), np.minimum(np.arange(np_), nc - 1)] = 1.0
        return cls(Px=sx.transpose(0, 2, 1) @ c, Pu=np.einsum("k,ikj->ij", c, su), Sx=sx, Su=su, M=m)

    @property
    def G(self) -> FloatArray:
        """Uzmp predictions per free input: ``Pu M`` (Np, Nc)."""
        return np.asarray(self.Pu @ self.M)

    def velocity(self) -> tuple[FloatArray, FloatArray]:
        """``(Vx, Vu M)``: CoM velocity at samples 1..Np from the state and the free inputs."""
        return np.asarray(self.Sx[:, 1, :]), np.asarray(self.Su[:, 1, :] @ self.M)


@dataclasses.dataclass(frozen=True)
class CondensedQp:
    """The MPC's quadratic program in the free inputs ``v``: ``min 0.5 v'Hv + f'v``.

    ``f = Fx s_0 - Fr R + f0`` with ``R`` the reference window (samples 0..Np).
    """

    H: FloatArray
    Fx: FloatArray
    Fr: FloatArray
    f0: FloatArray
    prediction: Prediction

    def linear_term(self, state: FloatArray, ref_window: FloatArray) -> FloatArray:
        return np.asarray(self.Fx @ state - self.Fr @ ref_window + self.f0)


def build_qp(model: JerkModel, mpc: MpcParams) -> CondensedQp:
    """The condensed QP of the cost above (weights from ``[mpc]``)."""
    np_, nc = mpc.prediction_horizon, mpc.control_horizon
    pred = Prediction.build(model, np_, nc)
    g = pred.G
    q, r, qt = mpc.q_uzmp, mpc.r_jerk, mpc.terminal_weight
    w = model.divergent_row
    g_t = w @ pred.Su[-1] @ pred.M  # (Nc,)
    p_t = w @ pred.Sx[-1]  # (3,)
    h = 2.0 * (q * g.T @ g + r * pred.M.T @ pred.M + qt * np.outer(g_t, g_t))
    fx = 2.0 * (q * g.T @ pred.Px + qt * np.outer(g_t, p_t))
    fr = np.zeros((nc, np_ + 1))
    fr[:, 1:] = 2.0 * q * g.T
    fr[:, -1] += 2.0 * qt * g_t
    # the affine term: the model's output is C s + offset, so C s tracks R - offset
    f0 = fr.sum(axis=1) * model.offset_m
    return CondensedQp(H=0.5 * (h + h.T), Fx=fx, Fr=fr, f0=f0, prediction=pred)


def closed_loop_matrix(model: JerkModel, gain_state: FloatArray) -> FloatArray:
    """``A - B Kx``: the state matrix of the planner applied to its own model."""
    return np.asarray(model.A - np.outer(model.B, gain_state))


def spectral_radius(matrix: FloatArray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


@jitable
def mpc_jerk(
    gain_const: float, gain_ref: FloatArray, window: FloatArray, gain_state: FloatArray, state: FloatArray
) -> float:
    """The unconstrained MPC's first jerk (m/s^3): ``gain_const + gain_ref . window - gain_state . state``."""
    return float(gain_const + np.dot(gain_ref, window) - np.dot(gain_state, state))


class MpcPlanner(Planner):
    """The paper's MPC (Np, Nc from ``[mpc]``), unconstrained: a precomputed linear gain."""

    method = "mpc"

    def __init__(self, model: JerkModel, mpc: MpcParams, *, check_stability: bool = True) -> None:
        if abs(model.dt - mpc.dt) > 1e-12:
            raise ParameterError("mpc.dt", mpc.dt, f"must equal the model's sample time {model.dt}")
        super().__init__(model, mpc.prediction_horizon)
        self.params = mpc
        self.qp = build_qp(model, mpc)
        sol = np.linalg.solve(self.qp.H, np.column_stack([self.qp.Fx, self.qp.Fr, self.qp.f0]))
        first = sol[0]
        #: u_0 = gain_const + gain_ref . ref_window - gain_state . state
        self.gain_state: FloatArray = np.ascontiguousarray(first[:3])
        self.gain_ref: FloatArray = np.ascontiguousarray(first[3 : 3 + self.window_length])
        self.gain_const = float(-first[-1])
        self._full_state = sol[:, :3]
        self._full_ref = sol[:, 3 : 3 + self.window_length]
        self._full_const = sol[:, -1]
        self.closed_loop_spectral_radius = spectral_radius(closed_loop_matrix(model, self.gain_state))
        if check_stability and not self.closed_loop_spectral_radius < 1.0:
            raise ParameterError(
                "mpc",
                f"dt={mpc.dt}, Np={mpc.prediction_horizon}, Nc={mpc.control_horizon}, "
                f"terminal_weight={mpc.terminal_weight}",
                f"closed loop unstable (spectral radius {self.closed_loop_spectral_radius:.4f} >= 1); "
                "raise mpc.dt, mpc.prediction_horizon or mpc.terminal_weight (see docs/planner.md)",
            )

    def update(
        self,
        state: FloatArray,
        ref_window: FloatArray,
        lower_window: FloatArray | None = None,
        upper_window: FloatArray | None = None,
    ) -> float:
        return mpc_jerk(self.gain_const, self.gain_ref, ref_window, self.gain_state, state)

    def free_inputs(self, state: ArrayLike, ref_window: ArrayLike) -> FloatArray:
        """All ``Nc`` optimal free jerks ``v*`` (not only the first); for analysis and tests."""
        s = np.asarray(state, dtype=float)
        r = np.asarray(ref_window, dtype=float)
        return np.asarray(self._full_ref @ r - self._full_state @ s - self._full_const)

    def input_sequence(self, state: ArrayLike, ref_window: ArrayLike) -> FloatArray:
        """The optimal jerk over the whole horizon, ``M v*`` (Np samples), m/s^3."""
        return np.asarray(self.qp.prediction.M @ self.free_inputs(state, ref_window))
