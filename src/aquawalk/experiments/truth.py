"""The experimenter's columns of a run log (:data:`TRUTH_COLUMNS`), recorded from the plant.

A controller tick copies the raw MuJoCo buffers it needs (``qpos``, ``qvel``, ``sensordata``,
``site_xpos``, ``xmat``, on the boom mount the trunk's interaction wrench, the actuators' force
and speed) and the readings' load cells and fluid sensor into one preallocated block of
:data:`BLOCK_ROWS` ticks, and computes the values the run loop's outcome checks need (the feet's
positions and loads, the actuator forces; on the free mount the pitch, the lean and the soles'
tilts): one compiled call (:func:`aquawalk.experiments.truth_kernel.capture_tick`, which reads this
recorder's :meth:`TruthRecorder.layout`). The log's columns are derived from a whole block at once
(:meth:`TruthRecorder.derive`, the compiled :func:`~aquawalk.experiments.truth_kernel.derive_block`),
so the raw buffers never hold more than one block.

Every column is the value of the per-row path (:meth:`TruthRecorder.fill_row`, kept as the
reference implementation), bit for bit: the same operations in the same order
(``tests/test_runner_oracle.py``).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..control.inverse_dynamics import CONTACT_SITES
from ..interface import Readings
from ..params import Params
from ..robot import ACTUATOR_NAMES
from ..sim.simulator import Simulator, measured_cop_x

FloatArray = NDArray[np.float64]

#: columns of the run log filled from the plant, in order (SI units)
TRUTH_COLUMNS: tuple[str, ...] = (
    "t",
    "x",
    "z",
    "xd",
    "zd",
    "xdd",
    "Q1",
    "Q2",
    "L1",
    "L2",
    "foot_1_x",
    "foot_1_z",
    "foot_2_x",
    "foot_2_z",
    "touch_1_heel",
    "touch_1_toe",
    "touch_2_heel",
    "touch_2_toe",
    "force_Q1",
    "force_Q2",
    "force_L1",
    "force_L2",
    "current_x",
    "current_y",
    "current_z",
    "sensed_fluid_x",
    "sensed_fluid_y",
    "sensed_fluid_z",
    "uzmp_true",
    "cop_x",
    "support_true_lower",
    "support_true_upper",
    "pitch",
    "pitch_rate",
    "ankle1",
    "ankle2",
    "sole_1_tilt",
    "sole_2_tilt",
    "lean",
    "boom_pitch_moment",
    "cop_contact_x",
)

#: log columns that are NaN by design where they are undefined (no foot on the floor)
MAY_BE_UNDEFINED: frozenset[str] = frozenset(
    {"cop_x", "cop_contact_x", "support_true_lower", "support_true_upper"}
)

#: ticks of raw buffers held before they are derived into log rows
BLOCK_ROWS = 256


class TruthColumns:
    """Positions of :data:`TRUTH_COLUMNS` in a log row, as attributes (looked up once, not per row)."""

    def __init__(self, col: dict[str, int]) -> None:
        self.t, self.x, self.z, self.xd, self.zd, self.xdd = (
            col[n] for n in ("t", "x", "z", "xd", "zd", "xdd")
        )
        self.foot_x = (col["foot_1_x"], col["foot_2_x"])
        self.foot_z = (col["foot_1_z"], col["foot_2_z"])
        self.touch_heel = (col["touch_1_heel"], col["touch_2_heel"])
        self.touch_toe = (col["touch_1_toe"], col["touch_2_toe"])
        self.force = tuple(col[f"force_{n}"] for n in ACTUATOR_NAMES)
        self.current_x, self.current_y, self.current_z = col["current_x"], col["current_y"], col["current_z"]
        self.sensed_x, self.sensed_y = col["sensed_fluid_x"], col["sensed_fluid_y"]
        self.sensed_z, self.uzmp_true, self.cop_x = col["sensed_fluid_z"], col["uzmp_true"], col["cop_x"]
        self.support_lower, self.support_upper = col["support_true_lower"], col["support_true_upper"]
        self.pitch, self.pitch_rate = col["pitch"], col["pitch_rate"]
        self.ankle = (col["ankle1"], col["ankle2"])
        self.sole_tilt = (col["sole_1_tilt"], col["sole_2_tilt"])
        self.lean, self.boom_pitch_moment = col["lean"], col["boom_pitch_moment"]
        self.cop_contact_x = col["cop_contact_x"]


class TrunkUzmp:
    """Eq 8 of the true trunk (physical sign) for the experimenter's view of the Uzmp."""

    def __init__(self, params: Params) -> None:
        from ..hydro import UnderwaterPendulum

        self.uip = UnderwaterPendulum.from_params(params)

    def __call__(self, x: float, xd: float, xdd: float, v_fluid: float) -> float:
        return float(self.uip.uzmp(x, xd, xdd, v_fluid))


class TruthRecorder:
    """The experimenter's columns (:data:`TRUTH_COLUMNS`) of a run log, from the plant.

    Each tick: :func:`.truth_kernel.capture_tick` into row ``j`` of :attr:`raw` (the tick's place
    in the current block, ``0`` to ``block_rows - 1``); once a block is full (and at the end),
    :meth:`derive` writes its ticks into their log rows (the truth columns and the
    ``n_reference`` references after them) and the energy rows' cylinder power.
    Addresses and column positions are looked up by name once.
    """

    def __init__(
        self, sim: Simulator, params: Params, n_reference: int, block_rows: int = BLOCK_ROWS
    ) -> None:
        m, d = sim.model, sim.data
        self.sim = sim
        self.col = {name: k for k, name in enumerate(TRUTH_COLUMNS)}
        self.uzmp = TrunkUzmp(params)
        self.current = sim.current
        cur = params.current
        self._pulses = tuple(zip(cur.pulse_start, cur.pulse_duration, strict=True))
        self.threshold = params.robot.sensor.contact_threshold
        self.hip_z = params.robot.hip_offset_z
        self.free = params.robot.mount == "free"

        def adr(name: str) -> int:
            return int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)])

        self.touch = tuple((adr(f"leg{i}_heel_touch"), adr(f"leg{i}_toe_touch")) for i in (1, 2))
        self.force = tuple(adr(f"{n}_force") for n in ACTUATOR_NAMES)
        j = {
            n: int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in sim.joint_names
        }
        self.leg_joints = ((j["Q1"], j["L1"]), (j["Q2"], j["L2"]))
        self.joint_cols = tuple(self.col[n] for n in ACTUATOR_NAMES)
        self.joint_adr = tuple(j[n] for n in ACTUATOR_NAMES)
        names = sim.joint_names
        self.pitch_adr = names.index("pitch") if "pitch" in names else -1
        self.pitch_dof = self.pitch_adr
        self.ankle_adr = tuple(names.index(f"ankle{i}") if f"ankle{i}" in names else -1 for i in (1, 2))
        site = {n: int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n)) for n in CONTACT_SITES}
        self.sites = tuple((site[f"leg{i}_heel"], site[f"leg{i}_toe"]) for i in (1, 2))
        self.feet = (sim.foot_body(0), sim.foot_body(1))
        self.trunk = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk"))
        self.trunk_root = int(m.body_rootid[self.trunk])
        self._heel_x = np.zeros(2)
        self._toe_x = np.zeros(2)
        self._c = TruthColumns(self.col)
        self._model, self._data = m, d
        # one block of raw buffers: a row per tick, each source at its own offset. The values the
        # finite check covers come first (the references last of them), the others after.
        checked: dict[str, FloatArray] = {
            "qpos": d.qpos,
            "qvel": d.qvel,
            "sensordata": d.sensordata,
            "site_xpos": d.site_xpos,
            "xmat": d.xmat,
        }
        if not self.free:  # the boom's moment from the trunk's interaction wrench
            checked.update(cfrc_int=d.cfrc_int, subtree_com=d.subtree_com, xipos=d.xipos)
        # the time, the trunk's x acceleration, the feet's positions, the fluid sensor, the references
        extra_checked = {"scalars": 6, "fluid": 3, "reference": n_reference}
        unchecked = {"actuator_force": d.actuator_force, "actuator_velocity": d.actuator_velocity}
        extra_unchecked = {"foot_force": 4, "cop_contact_x": 1}
        self.offset: dict[str, tuple[int, int]] = {}
        width = 0
        for name, size in [
            *((k, a.size) for k, a in checked.items()),
            *extra_checked.items(),
            *((k, a.size) for k, a in unchecked.items()),
            *extra_unchecked.items(),
        ]:
            self.offset[name] = (width, width + size)
            width += size
        self.width = width
        self.n_reference = n_reference
        self.block_rows = block_rows
        self.raw = np.zeros((block_rows, width))
        from ..compiled import as_python, jit_disabled
        from . import truth_kernel as K

        self._lay = self.layout(True, (-1, -1), 0)
        self._dl = self._derive_layout()
        compiled = params.control.compiled and not jit_disabled()
        self._derive: Any = K.derive_block if compiled else as_python(K.derive_block)
        if compiled:  # compile (or load) now: the first block's end must not wait for it
            kern: Any = K.derive_block
            rows = np.zeros((1, len(TRUTH_COLUMNS) + n_reference))
            kern.prepare(0, self.raw, self._lay, self._dl, 0.0, np.zeros((1, 3)), rows, np.zeros((1, 4)))
            self._derive = kern.machine()

    def checked_width(self, references_known: bool) -> int:
        """Raw values per tick the finite check covers (the references only when known)."""
        a, b = self.offset["reference"]
        return b if references_known else a

    # ------------------------------------------------------------------ per tick
    def layout(self, references_known: bool, stance: tuple[int, int], f6_address: int) -> NDArray[np.int64]:
        """The ``lay`` array of :func:`.truth_kernel.capture_tick`: the raw row's offsets, the
        MuJoCo addresses, the free-mount flag, ``stance`` (the references' stance flags of foot 1
        and foot 2), ``f6_address`` (6 doubles for ``mj_contactForce``)."""
        from . import truth_kernel as K

        geom_body = self._model.geom_bodyid
        lay = np.full(K.L_GEOM_BODY + geom_body.size, -1, dtype=np.int64)
        o = self.offset
        lay[K.L_WIDTH] = self.width
        lay[K.L_CHECKED] = self.checked_width(references_known)
        lay[K.L_FREE] = int(self.free)
        lay[K.L_N_REFERENCE] = self.n_reference
        for at, name in (
            (K.L_O_QPOS, "qpos"), (K.L_O_QVEL, "qvel"), (K.L_O_SD, "sensordata"),
            (K.L_O_SITES, "site_xpos"), (K.L_O_XMAT, "xmat"), (K.L_O_SCALARS, "scalars"),
            (K.L_O_FLUID, "fluid"), (K.L_O_REF, "reference"), (K.L_O_AF, "actuator_force"),
            (K.L_O_AV, "actuator_velocity"), (K.L_O_FF, "foot_force"), (K.L_O_CC, "cop_contact_x"),
        ):  # fmt: skip
            lay[at] = o[name][0]
        if not self.free:
            lay[K.L_O_CFRC], lay[K.L_O_SUBCOM] = o["cfrc_int"][0], o["subtree_com"][0]
            lay[K.L_O_XIPOS] = o["xipos"][0]
        lay[K.L_PITCH] = self.pitch_adr
        (lay[K.L_Q1], lay[K.L_L1]), (lay[K.L_Q2], lay[K.L_L2]) = self.leg_joints
        lay[K.L_TOUCH : K.L_TOUCH + 4] = [a for pair in self.touch for a in pair]
        lay[K.L_FORCE : K.L_FORCE + 4] = self.force
        lay[K.L_SITES : K.L_SITES + 4] = [s for pair in self.sites for s in pair]
        lay[K.L_FEET : K.L_FEET + 2] = self.feet
        lay[K.L_FLOOR] = int(mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_GEOM, "floor"))
        lay[K.L_STANCE : K.L_STANCE + 2] = stance
        lay[K.L_F6] = f6_address
        lay[K.L_MODEL], lay[K.L_DATA] = self._model._address, self._data._address
        lay[K.L_CONTACT : K.L_CONTACT + 4] = 0  # known at the first contact (contact_layout)
        lay[K.L_GEOM_BODY :] = geom_body
        return lay

    def contact_layout(self) -> tuple[int, int, int, int]:
        """Where MuJoCo keeps the contacts now (there must be one): the address of
        ``d->contact``, ``sizeof(mjContact)``, the byte offsets of its ``geom`` and ``pos``.
        MuJoCo allocates the contacts at the start of ``mjData``'s arena (``mj_collision``), so
        the address stays the same (the run loop checks it again at every block)."""
        c = self._data.contact

        def address(a: NDArray[Any]) -> int:
            return int(a.__array_interface__["data"][0])

        base = address(c.dist)
        size = int(c.dist.strides[0])
        geom, pos = address(c.geom) - base, address(c.pos) - base
        if size % 8 or geom % 4 or pos % 8 or c.geom.dtype != np.int32 or c.pos.dtype != np.float64:
            raise RuntimeError(f"unexpected mjContact layout: size {size}, geom at {geom}, pos at {pos}")
        return base, size, geom, pos

    def sources(self) -> tuple[FloatArray, ...]:
        """The flat MuJoCo arrays :func:`.truth_kernel.capture_tick` copies, in its order (views
        of ``mjData``'s buffers: ``qpos`` ... ``actuator_velocity``)."""
        d = self._data
        return tuple(
            a.reshape(-1)
            for a in (
                d.qpos, d.qvel, d.qacc, d.sensordata, d.site_xpos, d.xmat, d.cfrc_int,
                d.subtree_com, d.xipos, d.actuator_force, d.actuator_velocity,
            )
        )  # fmt: skip

    def time(self, j: int) -> float:
        """The time (s) of tick ``j`` of the block."""
        return float(self.raw[j, self.offset["scalars"][0]])

    # ------------------------------------------------------------------ per block
    def derive(self, rows: FloatArray, energy: FloatArray, n: int) -> None:
        """Write the first ``n`` ticks of the block into ``rows`` (``n`` log rows: the truth columns,
        ``uzmp_true`` left as it is, then the references) and column 3 (the cylinders' power) of
        ``energy`` (``n`` rows): :func:`.truth_kernel.derive_block`, compiled (or as plain Python
        with ``[control] compiled = false``)."""
        if n == 0:
            return
        cur = self._current(self.raw[:n, self.offset["scalars"][0]])
        self._derive(n, self.raw, self._lay, self._dl, self.threshold, cur, rows, energy)

    def _derive_layout(self) -> NDArray[np.int64]:
        """The ``dl`` array of :func:`.truth_kernel.derive_block`."""
        from . import truth_kernel as K

        c = self._c
        dl = np.full(K.D_SIZE, -1, dtype=np.int64)
        dl[K.D_T], dl[K.D_X], dl[K.D_Z], dl[K.D_XD], dl[K.D_ZD], dl[K.D_XDD] = (
            c.t,
            c.x,
            c.z,
            c.xd,
            c.zd,
            c.xdd,
        )
        dl[K.D_JOINT_COL : K.D_JOINT_COL + 4] = self.joint_cols
        dl[K.D_JOINT_ADR : K.D_JOINT_ADR + 4] = self.joint_adr
        dl[K.D_FOOT_X : K.D_FOOT_X + 2], dl[K.D_FOOT_Z : K.D_FOOT_Z + 2] = c.foot_x, c.foot_z
        dl[K.D_TOUCH_HEEL : K.D_TOUCH_HEEL + 2] = c.touch_heel
        dl[K.D_TOUCH_TOE : K.D_TOUCH_TOE + 2] = c.touch_toe
        dl[K.D_FORCE : K.D_FORCE + 4] = c.force
        dl[K.D_CURRENT : K.D_CURRENT + 3] = c.current_x, c.current_y, c.current_z
        dl[K.D_SENSED : K.D_SENSED + 3] = c.sensed_x, c.sensed_y, c.sensed_z
        dl[K.D_COP], dl[K.D_SUPPORT_LOWER], dl[K.D_SUPPORT_UPPER] = c.cop_x, c.support_lower, c.support_upper
        dl[K.D_PITCH], dl[K.D_PITCH_RATE] = c.pitch, c.pitch_rate
        dl[K.D_ANKLE : K.D_ANKLE + 2], dl[K.D_TILT : K.D_TILT + 2] = c.ankle, c.sole_tilt
        dl[K.D_LEAN], dl[K.D_BOOM_MOMENT], dl[K.D_COP_CONTACT] = c.lean, c.boom_pitch_moment, c.cop_contact_x
        dl[K.D_N_TRUTH] = len(TRUTH_COLUMNS)
        dl[K.D_PITCH_DOF] = self.pitch_dof
        dl[K.D_ANKLE_ADR : K.D_ANKLE_ADR + 2] = self.ankle_adr
        dl[K.D_TRUNK], dl[K.D_TRUNK_ROOT] = self.trunk, self.trunk_root
        return dl

    def _current(self, t: FloatArray) -> FloatArray:
        """The plant's current (m/s, x y z) at the times ``t``: ``CurrentField.at``, called once for
        the times outside every pulse (where it is the same for all) and at each time inside one."""
        out = np.empty((t.size, 3))
        active = np.zeros(t.size, dtype=bool)
        for t0, duration in self._pulses:
            tau = t - t0
            active |= (tau >= 0.0) & (tau < duration)
        at = self.current.at
        out[~active] = at(-math.inf)[:3]
        for k in np.flatnonzero(active).tolist():
            out[k] = at(float(t[k]))[:3]
        return out

    # ------------------------------------------------------------------ the per-row path
    def fill_row(self, row: FloatArray, readings: Readings) -> None:
        """Fill the truth columns of ``row`` from the plant now, one column at a time: the
        reference implementation of :meth:`capture` and :meth:`derive` (the run loop uses it for a
        tick with a non-finite raw value, to name the columns that are not finite)."""
        c, d = self._c, self.sim.data
        qp, qv, qa, sd = d.qpos, d.qvel, d.qacc, d.sensordata
        row[c.t] = d.time
        row[c.x], row[c.z], row[c.xd], row[c.zd], row[c.xdd] = qp[0], qp[1], qv[0], qv[1], qa[0]
        for col, a in zip(self.joint_cols, self.joint_adr, strict=True):
            row[col] = qp[a]
        th = float(qp[self.pitch_adr]) if self.pitch_adr >= 0 else 0.0
        for k, (iq, il) in enumerate(self.leg_joints):
            phi = qp[iq] - th  # the leg's angle in the world
            s, co = math.sin(phi), math.cos(phi)
            ankle_x = qp[0] + self.hip_z * math.sin(th) + qp[il] * s
            row[c.foot_x[k]] = ankle_x
            row[c.foot_z[k]] = qp[1] + self.hip_z * math.cos(th) - qp[il] * co
            nh, nt = float(sd[self.touch[k][0]]), float(sd[self.touch[k][1]])
            row[c.touch_heel[k]], row[c.touch_toe[k]] = nh, nt
        for col, a in zip(c.force, self.force, strict=True):
            row[col] = sd[a]
        self._fill_balance(row, readings)
        vx, vy, vz = self.sim.current.at(float(d.time))[:3]  # the plant's current (experimenter's view)
        row[c.current_x], row[c.current_y], row[c.current_z] = vx, vy, vz
        f = readings.fluid_velocity
        row[c.sensed_x], row[c.sensed_y], row[c.sensed_z] = f[0], f[1], f[2]
        row[c.uzmp_true] = self.uzmp(qp[0], qv[0], qa[0], vx)

    def _fill_balance(self, row: FloatArray, readings: Readings) -> None:
        """Measured centre of pressure, the soles really in contact, pitch, ankles, lean, boom moment.

        ``cop_x`` is measured: the heel and toe load cells (:attr:`Readings.foot_force`, with their
        noise) at the heel and toe contact points; ``cop_contact_x`` the same from MuJoCo's contact
        forces (the experimenter's check). The support is the span of the heel and toe points
        whose normal force exceeds the contact threshold: a sole rolled onto its toe supports
        only at its toe.
        """
        c, d, sd = self._c, self.sim.data, self.sim.data.sensordata
        sx = d.site_xpos
        lo, hi = math.inf, -math.inf
        heel_x, toe_x = self._heel_x, self._toe_x
        mid = n_loaded = 0.0
        for k in range(2):
            heel_x[k], toe_x[k] = float(sx[self.sites[k][0], 0]), float(sx[self.sites[k][1], 0])
            nh, nt = float(sd[self.touch[k][0]]), float(sd[self.touch[k][1]])
            if nh > self.threshold:
                lo, hi = min(lo, heel_x[k]), max(hi, heel_x[k])
            if nt > self.threshold:
                lo, hi = min(lo, toe_x[k]), max(hi, toe_x[k])
            if nh + nt > self.threshold:
                mid += 0.5 * (heel_x[k] + toe_x[k])
                n_loaded += 1.0
        cop, _load = measured_cop_x(readings, heel_x, toe_x)
        row[c.cop_x] = cop
        row[c.support_lower], row[c.support_upper] = (lo, hi) if math.isfinite(lo) else (math.nan, math.nan)
        qp = d.qpos
        row[c.pitch] = float(qp[self.pitch_adr]) if self.pitch_adr >= 0 else 0.0
        row[c.pitch_rate] = float(d.qvel[self.pitch_dof]) if self.pitch_dof >= 0 else 0.0
        for col, a in zip(c.ankle, self.ankle_adr, strict=True):
            row[col] = float(qp[a]) if a >= 0 else 0.0
        tilt = self.sim.sole_tilt()
        row[c.sole_tilt[0]], row[c.sole_tilt[1]] = tilt
        if n_loaded == 0.0:
            mid, n_loaded = 0.5 * float(heel_x.sum() + toe_x.sum()) / 2.0, 1.0
        row[c.lean] = math.atan2(float(qp[0]) - mid / n_loaded, float(qp[1]))
        row[c.boom_pitch_moment] = self.sim.boom_pitch_moment()
        row[c.cop_contact_x] = self.sim.contact_cop_x()[0]


__all__ = ["BLOCK_ROWS", "MAY_BE_UNDEFINED", "TRUTH_COLUMNS", "TrunkUzmp", "TruthRecorder"]
