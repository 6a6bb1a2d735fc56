"""The plans of ``aquawalk plan``: a gait, a given reference, a reaction to a fluid velocity."""

from __future__ import annotations

import numpy as np

from ..params import Params
from .factory import make_planner
from .gait import Gait
from .plan import Plan, run_planner, time_grid
from .planner import FloatArray, planner_pendulum
from .reaction import ReactionResult, detect, reaction_steps


def _gait_extra(gait: Gait, t: FloatArray) -> tuple[dict[str, FloatArray], FloatArray, FloatArray]:
    g = gait.sample(t)
    extra = {
        "foot_1_x": g.foot_left_x,
        "foot_1_z": g.foot_left_z,
        "foot_2_x": g.foot_right_x,
        "foot_2_z": g.foot_right_z,
        "support_lower": g.support_lower,
        "support_upper": g.support_upper,
    }
    return extra, g.support_lower, g.support_upper


def plan_walk(params: Params, method: str = "mpc", model: str = "full") -> Plan:
    """Plan the default gait of ``[gait]`` (Fig 20)."""
    planner = make_planner(params, method, model)
    gait = Gait.from_params(params.gait)
    t = time_grid(0.0, gait.duration_s, planner.dt)
    extra, lo, hi = _gait_extra(gait, t)
    return run_planner(planner, t, gait.uzmp_reference(t), lo, hi, extra=extra)


def plan_reference(
    params: Params, t: FloatArray, uzmp_ref: FloatArray, method: str = "mpc", model: str = "full"
) -> Plan:
    """Track a given Uzmp reference from rest at ``x = 0`` (no support region known)."""
    planner = make_planner(params, method, model)
    return run_planner(planner, t, uzmp_ref)


def plan_reaction(
    params: Params,
    t_fluid: FloatArray,
    v_fluid: FloatArray,
    method: str = "mpc",
    model: str = "full",
    reference: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[Plan, ReactionResult]:
    """Plan the reaction to a fluid velocity ``v_fluid(t_fluid)`` (Fig 24-26).

    The base reference is ``reference = (t, uzmp_ref)`` when given, else a robot standing with its
    feet together at ``x = 0`` over the record (the paper's experiment), whose reaction steps are
    planned too. ``v_fluid`` is interpolated linearly onto the planner's samples.
    """
    planner = make_planner(params, method, model)
    if reference is None:
        t = time_grid(float(t_fluid[0]), float(t_fluid[-1]), planner.dt)
        base = np.zeros(t.size)
    else:
        t, base = reference
    v = np.interp(t, t_fluid, v_fluid)
    reaction = detect(t, v, planner_pendulum(params, model), params.reaction)
    extra: dict[str, FloatArray] = {}
    lo = hi = None
    if reference is None:
        standing = Gait.standing(params.gait, float(t[-1]))
        steps = reaction_steps(
            reaction.disturbances, 0.0, (0.0, 0.0), params.gait.foot_length, params.reaction
        )
        gait_extra, lo, hi = _gait_extra(standing.with_steps(steps), t)
        extra.update(gait_extra)
    extra.update({"v_fluid": v, "uzmp_aux": reaction.uzmp_aux, "uzmp_aux_ref": reaction.uzmp_aux_ref})
    plan = run_planner(planner, t, base + reaction.uzmp_aux_ref, lo, hi, extra=extra)
    return plan, reaction
