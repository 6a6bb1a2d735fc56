"""The push ceiling: the strongest push of water the free-standing robot could survive.

A yardstick for every balance strategy, computed from the parameters alone on a reduced model of
the whole robot (docs/physics.md, "The push ceiling"): the robot held rigid in its standing pose
and moving as one along x, a pendulum about its sole's edge. Per body ``i`` (the twin's water
bodies, :mod:`aquawalk.water`) at height ``z_i`` with mass plus added mass ``m_i + m'_i``, drag
``(c1_i + c2_i |u|) u`` and Morison mass ``M_i`` (Eq 4 with the Morison term), the relative flow
``u = v_f - x'``, the moment about the support's edge ``e`` (Eq 1-6 summed over the bodies)::

    I x'' = W (x - e) + A1 u + A2 |u| u + AM a_f

with ``I = sum (m_i + m'_i) z_i`` (kg m, MuJoCo's mass matrix: the x column, its pitch entry moved
to the floor), ``W`` the net weight (N, Eq 3 summed), ``A1 = sum c1_i z_i``, ``A2 = sum c2_i z_i``,
``AM = sum M_i z_i``, and the ground's horizontal force ``H = M x'' - (B1 u + B2 |u| u + BM a_f)``
(``M``, ``B1``, ``B2``, ``BM``: the same sums without the heights) within ``mu W`` (Eq 16).

The push is the sweeps' plate push (:func:`aquawalk.sim.current.push_rise_s`, the
current's pulse of :mod:`aquawalk.water.law`), from the robot standing still in still water.
The best the robot can do against a push toward ``-x`` is to hold its centre of pressure at the
heel from the push's start (the largest restoring moment; no balance law does better), so:

- **ankle only**: survived when ``x`` never passes behind the heel and, once the push is over,
  the divergent component ``x + x'/lambda`` (``lambda`` the still-water pendulum's unstable rate
  with its linear damping) is ahead of it;
- **one step**: the same, with the support's back edge moved back by the step ``l`` when the step
  lands, ``prep_s + swing_s`` after the push's start (the decision taken at the start): today's
  limits (``[footstep] max_step_m``, ``swing_s``, ``prep_s``), and the hardware's (any ``l`` up
  to the leg's reach, each with the swing the hip cylinder allows: a triangular profile of the
  hip angle at its no-load rate, ``2 atan(l / L0) / (v_hip / r)``);
- **slip**: the strongest push for which ``|H| <= mu W`` throughout.

A push toward ``+x`` (from behind) is the mirror image (the toe's side). A steady current: the
moment's balance with the centre of mass over the toe (ankle only), over the front toe of a split
stance (one step), or the feet's friction. Speeds are positive magnitudes, m/s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..compiled import jitable, kernel
from ..hydro import UnderwaterPendulum
from ..params import Params
from ..records import f8, new_record, record_type
from ..water.law import drag, pulse_shape

#: the reduced robot and one push, as the kernel reads them
CEILING_CASE = record_type(
    (
        f8("weight", doc="net weight W, N"),
        f8("inertia", doc="I = sum (m_i + m'_i) z_i, kg m"),
        f8("mass", doc="M = sum (m_i + m'_i), kg"),
        f8("a1", doc="A1 = sum c1_i z_i, N s"),
        f8("a2", doc="A2 = sum c2_i z_i, N s^2/m"),
        f8("am", doc="AM = sum M_i z_i, kg m"),
        f8("b1", doc="B1 = sum c1_i, N s/m"),
        f8("b2", doc="B2 = sum c2_i, N s^2/m^2"),
        f8("bm", doc="BM = sum M_i, kg"),
        f8("friction", doc="mu"),
        f8("rate", doc="the still-water pendulum's unstable rate lambda, 1/s"),
        f8("margin", doc="the centre of mass ahead of the support's back edge, m"),
        f8("front", doc="the support's front edge ahead of its back edge, m"),
        f8("step", doc="the step: the back edge moves back this far when it lands, m (0: none)"),
        f8("land", doc="the step's landing after the push's start, s"),
        f8("reach", doc="the longest horizontal distance from the centre of mass to the landing foot, m"),
        f8("peak", doc="the push's peak velocity toward -x, m/s (>= 0)"),
        f8("duration", doc="the push's duration, s"),
        f8("rise", doc="its rise (and fall) time, s"),
        f8("dt", doc="the integration step, s"),
        f8("after", doc="simulated after the push's end, s"),
        f8("slip", doc="1: the feet's slip fails the case; 0: only tipping"),
    )
)

#: the outcome codes of :func:`push_outcome`
SURVIVED, TIPPED, SLIPPED = 0, 1, 2
#: the push durations the ceiling is given for, s
DURATIONS_S: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0)
#: the search's resolution and range, m/s
RESOLUTION_MPS = 0.001
SCAN_MPS = 0.01
MAX_PUSH_MPS = 3.0


@jitable
def _accel(c: Any, y: float, yd: float, vf: float, af: float, edge: float) -> tuple[float, float]:
    """``x''`` (m/s^2) and the ground's horizontal force (N) at ``(y, yd)`` with the flow ``vf``,
    ``af`` and the centre of pressure at ``edge`` (the module docstring)."""
    u = vf - yd
    moment = c["weight"] * (y - edge) + drag(u, c["a1"], c["a2"]) + c["am"] * af
    ydd = moment / c["inertia"]
    ground = c["mass"] * ydd - (drag(u, c["b1"], c["b2"]) + c["bm"] * af)
    return ydd, ground


@kernel
def push_outcome(case: Any) -> int:
    """Whether the reduced robot of ``case`` (a :data:`CEILING_CASE` record array) survives its
    push: :data:`SURVIVED`, :data:`TIPPED` or :data:`SLIPPED`. Classical RK4 on ``(x, x')`` from
    rest, the stance foot's back edge at 0 (the landed step's ``step`` behind it); the centre of
    pressure at the back edge of the support (the largest restoring moment), except at the front
    edge once the divergent component ``xi = x + x'/lambda`` has reached it (no forward fall).
    Tipped: ``xi`` behind the last support's back edge (the step's, when there is one: while it
    swings the robot may lean past its stance heel; a foot that would land out of reach does not
    step)."""
    c = case[0]
    dt, peak, rise, duration, rate = c["dt"], c["peak"], c["rise"], c["duration"], c["rate"]
    n = int((duration + c["after"]) / dt) + 1
    y, yd = c["margin"], 0.0
    limit = c["friction"] * c["weight"]
    stepping = c["step"] > 0.0
    last = -c["step"] if stepping else 0.0
    landed = not stepping
    for k in range(n):
        t = k * dt
        if not landed and t >= c["land"]:
            landed = True
            if y + c["step"] > c["reach"]:  # the foot cannot land there: no step
                last = 0.0
        edge = last if landed else 0.0
        cop = c["front"] if y + yd / rate >= c["front"] else edge
        s1, d1 = pulse_shape(t, 0.0, rise, duration)
        s2, d2 = pulse_shape(t + 0.5 * dt, 0.0, rise, duration)
        s4, d4 = pulse_shape(t + dt, 0.0, rise, duration)
        a1, ground = _accel(c, y, yd, -peak * s1, -peak * d1, cop)
        if c["slip"] != 0.0 and abs(ground) > limit:
            return SLIPPED
        v2 = yd + 0.5 * dt * a1
        a2, _g = _accel(c, y + 0.5 * dt * yd, v2, -peak * s2, -peak * d2, cop)
        v3 = yd + 0.5 * dt * a2
        a3, _g = _accel(c, y + 0.5 * dt * v2, v3, -peak * s2, -peak * d2, cop)
        v4 = yd + dt * a3
        a4, _g = _accel(c, y + dt * v3, v4, -peak * s4, -peak * d4, cop)
        y += dt / 6.0 * (yd + 2.0 * v2 + 2.0 * v3 + v4)
        yd += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        if y + yd / rate < last:
            return TIPPED
    return SURVIVED


@kernel
def held_slip_peak(case: Any) -> float:
    """The strongest peak (m/s) of ``case``'s push whose force on the robot held still stays
    within the feet's friction ``mu W`` (Eq 16) at every step of ``dt``: the slip limit."""
    c = case[0]
    dt, rise, duration = c["dt"], c["rise"], c["duration"]
    limit = c["friction"] * c["weight"]
    lo, hi = 0.0, 10.0
    for _it in range(60):
        v = 0.5 * (lo + hi)
        ok = True
        for k in range(int(duration / dt) + 2):
            s, ds = pulse_shape(k * dt, 0.0, rise, duration)
            u, a = v * s, v * ds
            if abs(c["b1"] * u + c["b2"] * u * u + c["bm"] * a) > limit:
                ok = False
                break
        lo, hi = (v, hi) if ok else (lo, v)
    return lo


@dataclasses.dataclass(frozen=True)
class ReducedRobot:
    """The whole free-standing robot as one pendulum in water (see the module docstring), SI units."""

    weight_n: float
    inertia_kgm: float
    mass_kg: float
    a1_ns: float
    a2_ns2pm: float
    am_kgm: float
    b1_nspm: float
    b2_ns2pm2: float
    bm_kg: float
    friction: float
    #: the centre of mass ahead of the heel and behind the toe when standing, m
    heel_margin_m: float
    toe_margin_m: float
    #: the standing leg (hip to sole), m, for the hardware's swing time
    leg_length_m: float
    #: the added mass along x in the x slide's armature (trunk and boom; the legs' is in their
    #: bodies' masses, :mod:`aquawalk.sim.model`), kg; only ``mass_kg`` enters the dynamics
    added_mass_kg: float = 0.0

    @property
    def pendulum_rate_per_s(self) -> float:
        """``sqrt(W / I)``: the undamped in-water pendulum's rate, 1/s."""
        return math.sqrt(self.weight_n / self.inertia_kgm)

    @property
    def capture_rate_per_s(self) -> float:
        """The unstable root of ``I s^2 + A1 s - W = 0``: the still-water pendulum with its linear
        damping, 1/s (the divergent component is ``x + x'/s``)."""
        a, b = self.inertia_kgm, self.a1_ns
        return (-b + math.sqrt(b * b + 4.0 * a * self.weight_n)) / (2.0 * a)

    def pendulum(self, gravity: float) -> UnderwaterPendulum:
        """The whole robot as the Uzmp's pendulum (Eq 8): its apparent mass ``M`` along x, the net
        weight ``W`` (through ``buoyancy_factor``), the height ``I / M`` and the drag ``A1 / h``,
        ``A2 / h``, so that ``z (m + m')`` is ``I`` and ``z D`` the drag's moment about the floor
        (Eq 8 needs only ``m + m'`` and ``m g lambda``). No Morison term: Eq 8 has none."""
        own = self.mass_kg - self.added_mass_kg
        height = self.inertia_kgm / self.mass_kg
        return UnderwaterPendulum(
            mass=own,
            added_mass=self.added_mass_kg,
            com_height=height,
            buoyancy_factor=self.weight_n / (own * gravity),
            linear_damping=self.a1_ns / height,
            quadratic_damping=self.a2_ns2pm / height,
            friction=self.friction,
            gravity=gravity,
        )

    def steady_moment(self, v: float) -> float:
        """A steady current's moment about the floor on the robot standing still, N m."""
        return self.a1_ns * v + self.a2_ns2pm * v * v

    def steady_force(self, v: float) -> float:
        """A steady current's force on the robot standing still, N."""
        return self.b1_nspm * v + self.b2_ns2pm2 * v * v

    @classmethod
    def from_params(cls, params: Params) -> ReducedRobot:
        """The reduced model of the free-standing robot of ``params`` (its mount made ``free``):
        masses, heights and water from the twin's own model in its ``standing`` keyframe."""
        import mujoco

        from ..sim.model import compile_model
        from ..water.mjcf import read_water

        free = params if params.robot.mount == "free" else params.with_overrides(robot={"mount": "free"})
        m = compile_model(free)
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        x = int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "x")])
        pitch = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "pitch")
        z_hinge = float(d.xanchor[pitch][2])
        mass = float(full[x, x])
        inertia = float(full[int(m.jnt_dofadr[pitch]), x]) + mass * z_hinge  # about the floor
        g = -float(m.opt.gravity[2])
        body = range(1, m.nbody)
        net = [m.body_mass[b] * (1.0 - m.body_gravcomp[b]) for b in body]
        weight = g * float(sum(net))
        centre = float(sum(w * d.xipos[b][0] for w, b in zip(net, body, strict=True)) / sum(net))
        water = read_water(m)
        assert water is not None
        armature = float(m.dof_armature[x])
        sums = np.zeros(6)
        for name, rec in zip(water.names, water.bodies, strict=True):
            z = float(d.xipos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)][2])
            c1, c2, cm = float(rec["linear"][0]), float(rec["quadratic"][0]), float(rec["morison"][0])
            sums += (c1 * z, c2 * z, cm * z, c1, c2, cm)
        leg = free.robot.leg
        ankle = 0.5 * sum(float(d.sensor(f"foot{i}_ankle").data[0]) for i in (1, 2))
        from ..robot import standing_leg_length

        return cls(
            weight_n=weight, inertia_kgm=inertia, mass_kg=mass,
            a1_ns=float(sums[0]), a2_ns2pm=float(sums[1]), am_kgm=float(sums[2]),
            b1_nspm=float(sums[3]), b2_ns2pm2=float(sums[4]), bm_kg=float(sums[5]),
            friction=free.body.friction, heel_margin_m=centre - (ankle - leg.heel),
            toe_margin_m=ankle + leg.toe - centre, leg_length_m=standing_leg_length(free),
            added_mass_kg=armature,
        )  # fmt: skip


def ceiling_case(
    robot: ReducedRobot, margin: float, duration: float, step: float, land: float, reach: float
) -> Any:
    """The kernel's record of ``robot`` with its centre of mass ``margin`` (m) ahead of the back
    edge, a push of ``duration`` (s; its peak set by the search) and a step of ``step`` (m; 0:
    none) landing ``land`` s after the push starts within ``reach`` (m) of the centre of mass."""
    from ..sim.current import push_rise_s

    return new_record(
        CEILING_CASE,
        {
            "weight": robot.weight_n, "inertia": robot.inertia_kgm, "mass": robot.mass_kg,
            "a1": robot.a1_ns, "a2": robot.a2_ns2pm, "am": robot.am_kgm, "b1": robot.b1_nspm,
            "b2": robot.b2_ns2pm2, "bm": robot.bm_kg, "friction": robot.friction,
            "rate": robot.capture_rate_per_s, "margin": margin,
            "front": robot.heel_margin_m + robot.toe_margin_m, "step": step, "land": land, "reach": reach,
            "duration": duration, "rise": push_rise_s(duration), "dt": 0.002, "after": 3.0,
            "slip": 1.0,
        },
    )  # fmt: skip


def strongest_push(case: Any) -> float:
    """The strongest peak (m/s) of ``case``'s push survived with every weaker one survived too:
    a scan every :data:`SCAN_MPS`, then bisection to :data:`RESOLUTION_MPS` (rounded down)."""
    c = case[0]

    def survives(v: float) -> bool:
        c["peak"] = v
        return bool(push_outcome(case) == SURVIVED)

    lo = 0.0
    while lo + SCAN_MPS <= MAX_PUSH_MPS and survives(lo + SCAN_MPS):
        lo += SCAN_MPS
    hi = min(lo + SCAN_MPS, MAX_PUSH_MPS)
    while hi - lo > 0.25 * RESOLUTION_MPS:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if survives(mid) else (lo, mid)
    return _round(lo)


@dataclasses.dataclass(frozen=True)
class StepLimits:
    """A step's reach (m) and its landing after the decision (s), or the hardware's: any step up to
    ``reach_m``, each landing ``prep_s`` plus the hip's swing time after the decision."""

    reach_m: float
    prep_s: float
    swing_s: float | None  # None: the hardware's, per step length
    #: the longest horizontal distance from the centre of mass to the landing foot, m
    com_reach_m: float = 1.0
    hip_rate_rad_s: float = 0.0
    leg_length_m: float = 1.0

    def land_s(self, step_m: float) -> float:
        if self.swing_s is not None:
            return self.prep_s + self.swing_s
        return self.prep_s + 2.0 * math.atan(step_m / self.leg_length_m) / self.hip_rate_rad_s

    def steps(self) -> tuple[float, ...]:
        """The step lengths tried (m): the reach alone for today's limits, every 1 cm up to it for
        the hardware's (a longer step lands later)."""
        if self.swing_s is not None:
            return (self.reach_m,)
        n = max(1, int(self.reach_m / 0.01 + 1e-9))
        return tuple(0.01 * (k + 1) for k in range(n))


def step_limits(params: Params, robot: ReducedRobot) -> tuple[StepLimits, StepLimits]:
    """Today's step limits (``[footstep]``) and the hardware's (the leg's reach: its angle and
    length limits about the standing hip; the hip cylinder's no-load rate ``hip_max_speed /
    hip_lever_arm``)."""
    fp, leg, act = params.footstep, params.robot.leg, params.robot.actuator
    today = StepLimits(fp.max_step_m, fp.prep_s, fp.swing_s, fp.reach_m)
    h = robot.leg_length_m
    reach = min(h * math.tan(leg.max_angle), math.sqrt(max(leg.max_length**2 - h * h, 0.0)))
    hardware = StepLimits(reach, fp.prep_s, None, reach, act.hip_max_speed / act.hip_lever_arm, h)
    return today, hardware


def _with_steps(
    robot: ReducedRobot, margin: float, duration: float, limits: StepLimits
) -> tuple[float, float]:
    """The strongest push survived with one of ``limits``' steps (m/s), and that step (m)."""
    best, best_step = 0.0, 0.0
    for step in limits.steps():
        v = strongest_push(
            ceiling_case(robot, margin, duration, step, limits.land_s(step), limits.com_reach_m)
        )
        if v > best:
            best, best_step = v, step
    return best, best_step


def _slip_only(robot: ReducedRobot, duration: float) -> float:
    return _round(float(held_slip_peak(ceiling_case(robot, 0.0, duration, 0.0, 0.0, 0.0))))


def _steady(robot: ReducedRobot, lever_m: float) -> float:
    """The strongest steady current (m/s) whose moment ``W lever`` holds, capped by slip."""
    slip = _positive_root(robot.b2_ns2pm2, robot.b1_nspm, robot.friction * robot.weight_n)
    tip = _positive_root(robot.a2_ns2pm, robot.a1_ns, robot.weight_n * lever_m)
    return min(slip, tip)


def _positive_root(a: float, b: float, c: float) -> float:
    """The positive ``v`` with ``a v^2 + b v = c`` (``a, b, c >= 0``)."""
    if a <= 0.0:
        return c / b if b > 0.0 else math.inf
    return (-b + math.sqrt(b * b + 4.0 * a * c)) / (2.0 * a)


def _round(v: float) -> float:
    # rounded again to drop the product's last-bit residue (0.174, not 0.17400000000000002)
    return round(math.floor(v / RESOLUTION_MPS + 1e-9) * RESOLUTION_MPS, 9)


def push_ceiling(params: Params) -> dict[str, Any]:
    """The push ceiling of the robot of ``params`` (see the module docstring): ``push_ceiling``
    (pushes from ahead, toward ``-x``) and ``push_ceiling_forward`` (from behind), each a list of
    ``{"duration_s", "ankle_only_mps", "one_step_mps", "one_step_hardware_mps", "slip_mps",
    "one_step_hardware_step_m", "one_step_hardware_land_s"}`` (``duration_s`` None: a steady
    current), and ``push_ceiling_model``: the reduced robot's numbers."""
    robot = ReducedRobot.from_params(params)
    today, hardware = step_limits(params, robot)
    out: dict[str, Any] = {}
    for key, margin, lever in (
        ("push_ceiling", robot.heel_margin_m, robot.heel_margin_m + robot.toe_margin_m),
        ("push_ceiling_forward", robot.toe_margin_m, robot.heel_margin_m + robot.toe_margin_m),
    ):
        rows: list[dict[str, Any]] = []
        for duration in DURATIONS_S:
            ankle = strongest_push(ceiling_case(robot, margin, duration, 0.0, 0.0, 0.0))
            one, _ = _with_steps(robot, margin, duration, today)
            hw, hw_step = _with_steps(robot, margin, duration, hardware)
            rows.append({
                "duration_s": duration, "ankle_only_mps": ankle, "one_step_mps": max(one, ankle),
                "one_step_hardware_mps": max(hw, ankle), "slip_mps": _slip_only(robot, duration),
                "one_step_hardware_step_m": hw_step if hw > ankle else 0.0,
                "one_step_hardware_land_s": hardware.land_s(hw_step) if hw > ankle else None,
            })  # fmt: skip
        rows.append({
            "duration_s": None, "ankle_only_mps": _round(_steady(robot, lever)),
            "one_step_mps": _round(_steady(robot, lever + today.reach_m)),
            "one_step_hardware_mps": _round(_steady(robot, lever + hardware.reach_m)),
            "slip_mps": _round(_steady(robot, math.inf)),
            "one_step_hardware_step_m": hardware.reach_m, "one_step_hardware_land_s": None,
        })  # fmt: skip
        out[key] = rows
    out["push_ceiling_model"] = {
        "net_weight_n": robot.weight_n,
        "inertia_about_floor_kgm": robot.inertia_kgm,
        "horizontal_mass_kg": robot.mass_kg,
        "drag_linear_nspm": robot.b1_nspm,
        "drag_quadratic_ns2pm2": robot.b2_ns2pm2,
        "morison_mass_kg": robot.bm_kg,
        "pendulum_rate_per_s": robot.pendulum_rate_per_s,
        "capture_rate_per_s": robot.capture_rate_per_s,
        "heel_margin_m": robot.heel_margin_m,
        "toe_margin_m": robot.toe_margin_m,
        "step_m": today.reach_m,
        "step_land_s": today.land_s(today.reach_m),
        "hardware_reach_m": hardware.reach_m,
        "hip_rate_rad_s": hardware.hip_rate_rad_s,
    }
    return out


__all__ = [
    "CEILING_CASE",
    "DURATIONS_S",
    "SLIPPED",
    "SURVIVED",
    "TIPPED",
    "ReducedRobot",
    "StepLimits",
    "ceiling_case",
    "push_ceiling",
    "push_outcome",
    "step_limits",
    "strongest_push",
]
