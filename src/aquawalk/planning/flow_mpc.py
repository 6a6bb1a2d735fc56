"""flow-mpc (beyond the paper): the MPC's Uzmp output with the fluid term as a known disturbance input.

The paper's planner (Eq 9-12) predicts the still-water Uzmp. With a current ``v`` (world x, m/s)
Eq 8 reads

    Uzmp = x - z (m + m') xddot / (m g lambda) + z D(v - xdot) / (m g lambda)

with ``D(w) = (X_u + X_u|u| |w|) w`` (Eq 4). Linearized like Eq 9, about the planner's
linearization speed for the body's own motion (the slope of Eq 9, so that the QP keeps its
constant Hessian) and about the forecast flow for the fluid's part:

    Uzmp_i = C s_i + offset + d_i,        d_i = z D(v_i) / (m g lambda) = Uzmp_aux(v_i)   (Eq 13-14)

The disturbance ``d_i`` is known (sensed, forecast or, for the oracle, the true flow) over the
horizon and enters the output only: the jerk model's state is the commanded CoM, which the flow
does not move. In the condensed QP of :mod:`aquawalk.planning.mpc` the prediction becomes
``Y = Px s_0 + Pu M v + E d`` (``E`` picks samples 1..Np of the window), and the terminal term
aims the divergent component at ``R_Np - offset - d_Np``; the linear term gains ``Fd d``:

    f = Fx s_0 - Fr R + f0 + Fd d,        Fd = 2 (q G' E + q_T g_T e_Np')

No Eq 14 offset is added to the reference: with a current the Uzmp tracks the reference because
the model knows the flow's share, so the CoM leans *into* the flow (``x = ref - Uzmp_aux``, the
moment balance) instead of moving with it.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from ..compiled import kernel, ready
from ..hydro import UnderwaterPendulum
from ..hydro.uip import horizontal_damping
from ..params import MpcParams
from .mpc import CondensedQp, MpcPlanner
from .planner import FloatArray, JerkModel


def disturbance_gain(qp: CondensedQp, model: JerkModel, mpc: MpcParams) -> FloatArray:
    """``Fd`` (Nc, Np + 1): the QP's linear term per unit of the output disturbance window."""
    pred = qp.prediction
    np_ = mpc.prediction_horizon
    g = pred.G
    e = np.zeros((np_, np_ + 1))
    e[np.arange(np_), np.arange(1, np_ + 1)] = 1.0  # d at samples 1..Np enters Y
    w = model.divergent_row
    g_t = w @ pred.Su[-1] @ pred.M
    e_t = np.zeros(np_ + 1)
    e_t[-1] = 1.0  # the terminal target is shifted by d_Np
    return np.asarray(2.0 * (mpc.q_uzmp * g.T @ e + mpc.terminal_weight * np.outer(g_t, e_t)))


@kernel
def fluid_window(flow: Any, gain: float, linear: float, quadratic: float, out: Any) -> float:
    """Eq 13-14 over a flow window, in place: ``out[i] = gain D(v_i)`` with the damping of Eq 4
    (:func:`~aquawalk.hydro.uip.horizontal_damping`, the flow along x) and ``gain = z / (m g
    lambda)`` (m/N); returns the window's largest ``|v_i|`` (m/s), which picks the linearization."""
    peak = 0.0
    for i in range(flow.size):
        v = flow[i]
        drag, _ = horizontal_damping(v, 0.0, linear, linear, quadratic, quadratic)
        out[i] = drag * gain
        speed = abs(v)
        if speed > peak:
            peak = speed
    return peak


class FluidTerm:
    """Eq 13-14 over a flow window: the Uzmp's share of the fluid, ``d_i = Uzmp_aux(v_i)`` (m).

    ``compiled`` (``[control] compiled``): :func:`fluid_window`'s machine code, else its source as
    plain Python (the oracle)."""

    def __init__(self, pendulum: UnderwaterPendulum, *, compiled: bool = True) -> None:
        self.pendulum = pendulum
        self._gain = pendulum.com_height / pendulum.net_weight_n
        self._xu = pendulum.linear_damping
        self._xuu = pendulum.quadratic_damping
        probe = np.zeros(1)
        self._window = ready(fluid_window, probe, 1.0, 1.0, 1.0, probe, compiled=compiled)
        #: the largest |v| (m/s) of the last window
        self.peak_mps = 0.0

    def into(self, flow_window: FloatArray, out: FloatArray) -> FloatArray:
        """``out[i] = z (X_u + X_u|u| |v_i|) v_i / (m g lambda)`` for the flow window (m/s, one
        dimension, float64; ``out`` of its length); the window's largest |v| in :attr:`peak_mps`."""
        self.peak_mps = float(self._window(flow_window, self._gain, self._xu, self._xuu, out))
        return out


#: relative flow speeds (m/s) about which the body's own share of the drag is linearized, besides
#: Eq 9's ``|xdot|_0``: the planner picks the nearest to the largest |flow| of its window
FLOW_LINEARIZATION_SPEEDS: tuple[float, ...] = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5)


def scheduled_models(model: JerkModel) -> list[JerkModel]:
    """Eq 9's model first, then one per :data:`FLOW_LINEARIZATION_SPEEDS` above ``|xdot|_0``.

    With a flow ``v``, ``D(v - xdot) ~ D(v) - D'(v) xdot`` about ``xdot = 0`` (``D' = X_u + 2
    X_u|u| |v|``): the velocity gain of the output row is Eq 9's at the speed ``|v|``, the fluid's
    part ``D(v)`` is the disturbance and there is no affine term.
    """
    models = [model]
    base = model.pendulum
    for speed in FLOW_LINEARIZATION_SPEEDS:
        m = JerkModel.build(base, speed, model.dt)
        models.append(JerkModel(A=m.A, B=m.B, C=m.C, offset_m=0.0, dt=m.dt, pendulum=base))
    return models


def schedule_thresholds(base_speed_mps: float) -> FloatArray:
    """|flow| (m/s) above which model ``j + 1`` of :func:`scheduled_models` is used: midpoints."""
    speeds = (base_speed_mps, *FLOW_LINEARIZATION_SPEEDS)
    return np.asarray([0.5 * (a + b) for a, b in itertools.pairwise(speeds)])


class FlowMpcPlanner(MpcPlanner):
    """The paper's MPC whose output model holds the fluid term (see the module docstring).

    ``update_flow(state, ref, flow)`` plans with the flow window ``flow`` (m/s, world x, samples
    0..Np like ``ref``); ``update`` without a flow is the plain MPC. The gains of every
    linearization of :func:`scheduled_models` are computed once, here; ``compiled`` as
    :class:`FluidTerm`'s.
    """

    method = "flow-mpc"

    def __init__(
        self, model: JerkModel, mpc: MpcParams, *, check_stability: bool = True, compiled: bool = True
    ) -> None:
        super().__init__(model, mpc, check_stability=check_stability)
        self.fluid = FluidTerm(model.pendulum, compiled=compiled)
        self.models = scheduled_models(model)
        self.thresholds = schedule_thresholds(mpc.linearization_speed)
        self._gains: list[tuple[FloatArray, FloatArray, FloatArray, float, FloatArray]] = []
        for j, m in enumerate(self.models):
            plain = self if j == 0 else MpcPlanner(m, mpc, check_stability=check_stability)
            fd = disturbance_gain(plain.qp, m, mpc)
            dist = np.linalg.solve(plain.qp.H, fd)
            self._gains.append(
                (
                    plain.gain_state,
                    plain.gain_ref,
                    np.asarray(dist[0].copy()),
                    plain.gain_const,
                    np.asarray(dist),
                )
            )
        self.gain_dist: FloatArray = self._gains[0][2]
        self._d = np.zeros(self.window_length)
        #: index into :attr:`models` of the last update
        self.bucket = 0

    def pick(self, flow_window: FloatArray) -> int:
        """The linearization for this flow window (by its largest |v|)."""
        vmax = float(np.max(np.abs(flow_window)))
        return int(np.searchsorted(self.thresholds, vmax, side="right"))

    def disturbance(self, flow_window: FloatArray) -> FloatArray:
        """The disturbance window ``d`` (m) of a flow window (a view of an internal buffer)."""
        return self.fluid.into(flow_window, self._d)

    def update_flow(self, state: FloatArray, ref_window: FloatArray, flow_window: FloatArray) -> float:
        d = self.disturbance(flow_window)
        self.bucket = j = self.pick(flow_window)
        ks, kr, kd, k0, _ = self._gains[j]
        return float(k0 + kr.dot(ref_window) - ks.dot(state) - kd.dot(d))

    def output_flow(self, state: FloatArray) -> float:
        """The planned Uzmp of the last update's linearization, less the fluid's part ``d`` (m)."""
        m = self.models[self.bucket]
        return float(m.C @ state) + m.offset_m

    def free_inputs_flow(
        self, state: FloatArray, ref_window: FloatArray, flow_window: FloatArray
    ) -> FloatArray:
        """All ``Nc`` optimal free jerks with the flow window (for analysis and tests)."""
        flow = np.asarray(flow_window, dtype=float)
        d = self.fluid.into(flow, np.empty(self.window_length))
        j = self.pick(flow)
        m = self.models[j]
        plain = self if j == 0 else MpcPlanner(m, self.params)
        return np.asarray(plain.free_inputs(state, ref_window) - self._gains[j][4] @ d)
