"""The water inside MuJoCo's own step: a passive-force callback (``mjcb_passive``).

:func:`attach` makes MuJoCo compute the water of one simulation (an ``MjData`` of a watered model,
:mod:`aquawalk.water.mjcf`): MuJoCo's passive-force callback, installed once per process
(:func:`install`), runs in ``mj_passive`` at every physics step, and in ``mj_forward`` and
``mj_inverse``, and adds the water's generalized force to ``qfrc_passive`` (:func:`water_step`, a
compiled kernel of :mod:`aquawalk.water.law`); simulations not attached are left alone. So
``mujoco.mj_step`` on an attached simulation is the twin's physics, with the forces computed from
the state of each step, and ``mj_inverse`` on a controller's own watered model includes the water
it believes in.

The flow: by default the model's own current at the time of the step (``aquawalk_current``); a
simulation whose :func:`water_state` has ``given = 1`` (a controller's model, fed its sensed flow)
uses the velocity and acceleration written there. The state also keeps each water body's last
wrench (:func:`body_wrenches`).

How: the callback is a C function pointer (``ctypes``) wrapping Python, so that MuJoCo hands it
the raw ``mjModel*`` and ``mjData*`` and the bindings never look for Python objects of them (a
Python callable installed as the callback makes every model compilation fail: the compiler runs
the pipeline on data that have no Python object). :func:`attach` learns which ``mjData*`` is which
simulation by running ``mj_passive`` on it once while it is the only one expected. Why a
callback and not an engine plugin: the callback keeps the law in the project's one language and
compiled layer (the same source runs as Python), where a plugin is C built against one MuJoCo
version's headers; the callback costs about 2 us of the interpreter's entry per physics step
(docs/simulation.md), paid by every simulation of the process, attached or not, once installed.
"""

from __future__ import annotations

import ctypes
import threading
import weakref
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..bundles import BundleKind
from ..compiled import kernel, ready
from ..errors import AquawalkError
from ..records import float_record_view
from .law import current_at, water_forces
from .mjcf import HEAD_SIZE, STATE_HEAD, WaterModel, read_water

FloatArray = NDArray[np.float64]

_models: weakref.WeakKeyDictionary[mujoco.MjModel, WaterModel | None] = weakref.WeakKeyDictionary()
#: the attached simulations by their ``mjData*``: (the water's step, its bundle, the MjData's weakref)
_attached: dict[int, tuple[Any, Any, weakref.ref[mujoco.MjData]]] = {}
_pending: list[tuple[Any, Any, weakref.ref[mujoco.MjData]]] = []
_learnt: list[int] = []
_pointers: weakref.WeakKeyDictionary[mujoco.MjData, int] = weakref.WeakKeyDictionary()
_pending_thread: list[int] = [0]
_lock = threading.Lock()
_installed: list[Any] = []
#: exceptions raised inside the callback, for :func:`raise_pending`
_raised: list[BaseException] = []
_PASSIVE = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)


#: what :func:`water_step` works on: the model's water and one simulation's buffers
WATER_BUNDLE = BundleKind(
    "WaterBundle",
    (
        "bodies", "constant", "pulses", "head", "wrenches", "scratch",
        "xipos", "xmat", "cvel", "subtree_com", "cdof", "qfrc_passive",
    ),
    __name__,
)  # fmt: skip


@kernel
def water_step(w: Any, t: float) -> None:
    """One physics step's water for the bundle ``w`` (:data:`WATER_BUNDLE`): the flow at ``t`` (s;
    the model's current unless the state's ``given``), every body's wrench into ``w.wrenches`` and
    its generalized force added to ``w.qfrc_passive`` (see :mod:`aquawalk.water.law`)."""
    h = w.head[0]
    flow, vel = w.scratch[0:6], w.scratch[6:12]
    if h["given"] != 0.0:
        for i in range(3):
            flow[i] = h["velocity"][i]
            flow[3 + i] = h["acceleration"][i]
    else:
        current_at(w.constant, w.pulses, t, flow)
        for i in range(3):
            h["velocity"][i] = flow[i]
            h["acceleration"][i] = flow[3 + i]
    water_forces(
        w.bodies, flow, w.xipos, w.xmat, w.cvel, w.subtree_com, w.cdof, w.qfrc_passive, w.wrenches, vel
    )


def model_water(model: mujoco.MjModel) -> WaterModel | None:
    """The water ``model`` carries (read once per model), or None."""
    try:
        return _models[model]
    except KeyError:
        water = read_water(model)
        _models[model] = water
        return water


def water_state(data: mujoco.MjData) -> NDArray[np.void]:
    """The water's state of ``data`` (a one-element :data:`~aquawalk.water.mjcf.STATE_HEAD`
    record, a view of ``data.userdata``): ``given``, ``velocity``, ``acceleration``."""
    return float_record_view(data.userdata, STATE_HEAD)


def body_wrenches(data: mujoco.MjData, n_bodies: int) -> FloatArray:
    """The water's last wrench on each of the model's ``n_bodies`` water bodies (a view of
    ``data.userdata``, shape (n, 6): force N, torque N m, world axes, at the centre of mass)."""
    out: FloatArray = data.userdata[HEAD_SIZE : HEAD_SIZE + 6 * n_bodies].reshape(n_bodies, 6)
    return out


def water_bundle(model: mujoco.MjModel, data: mujoco.MjData, compiled: bool = True) -> Any:
    """The bundle :func:`water_step` works on for ``data`` of ``model`` (None: no water)."""
    water = model_water(model)
    if water is None:
        return None
    d = data
    values = {
        "bodies": water.bodies, "constant": water.constant, "pulses": water.pulses, "head": water_state(d),
        "wrenches": body_wrenches(d, water.bodies.size), "scratch": np.zeros(12), "xipos": d.xipos,
        "xmat": d.xmat, "cvel": d.cvel, "subtree_com": d.subtree_com, "cdof": d.cdof,
        "qfrc_passive": d.qfrc_passive,
    }  # fmt: skip
    return WATER_BUNDLE.make(values, compiled)


def attach(model: mujoco.MjModel, data: mujoco.MjData, compiled: bool = True) -> bool:
    """Make MuJoCo compute the water of ``data`` (a simulation of ``model``) in every step from now
    on, with the compiled law or, ``compiled = False``, its Python source (the same law); installs
    the callback. Returns False (and attaches nothing) when ``model`` carries no water. The
    attachment ends when ``data`` is garbage-collected."""
    install()
    bundle = water_bundle(model, data, compiled)
    if bundle is None:
        return False
    entry = (ready(water_step, bundle, 0.0, compiled=compiled), bundle, weakref.ref(data))
    with _lock:
        _pending.append(entry)
        _pending_thread[:] = [threading.get_ident()]
        _learnt.clear()
        try:
            mujoco.mj_passive(model, data)  # the callback learns data's mjData* (see the module docstring)
        finally:
            _pending.clear()
        if len(_learnt) != 1:
            raise AquawalkError(
                "the water could not attach to the simulation (MuJoCo ran no passive callback)"
            )
    pointer = _learnt[0]
    if data not in _pointers:
        weakref.finalize(data, _attached.pop, pointer, None)
    _pointers[data] = pointer
    return True


def detach(data: mujoco.MjData) -> None:
    """Stop computing the water of ``data`` (a simulation of a watered model becomes the dry robot;
    :func:`attach` puts the water back)."""
    pointer = _pointers.pop(data, None)
    if pointer is not None:
        _attached.pop(pointer, None)


def attached(data: mujoco.MjData) -> bool:
    """Whether MuJoCo computes the water of ``data``."""
    pointer = _pointers.get(data)
    return pointer is not None and pointer in _attached


def _passive(model_pointer: int, data_pointer: int) -> None:
    try:
        entry = _attached.get(data_pointer)
        if entry is not None:
            data = entry[2]()
            if data is not None:
                entry[0](entry[1], data.time)
        elif _pending and _pending_thread[0] == threading.get_ident():
            _attached[data_pointer] = _pending[0]
            _learnt.append(data_pointer)
    except BaseException as exc:  # it cannot cross MuJoCo's C step: kept for the step's caller
        _raised.append(exc)


def raise_pending() -> None:
    """Raise, in the caller of a MuJoCo call (``mj_step``, ``mj_inverse``), the exception the
    water's callback raised during it, if any: mostly a signal's handler that ran inside the
    callback (Ctrl-C), which Python cannot propagate through MuJoCo's C code. The project's
    simulator and controller call it after each of their MuJoCo calls; a script stepping an
    attached simulation itself calls it after its own."""
    if _raised:
        exc = _raised[0]
        _raised.clear()
        raise exc


_callback = _PASSIVE(_passive)


def install() -> None:
    """Install the water's passive-force callback in this process (idempotent; see the module
    docstring). MuJoCo has one passive callback: one installed before, not the water's, is an error."""
    with _lock:
        if _installed:
            return
        if mujoco.get_mjcb_passive() is not None:
            raise AquawalkError("MuJoCo's passive-force callback is already in use; the water needs it")
        mujoco.set_mjcb_passive(_callback)
        _installed.append(_callback)


def installed() -> bool:
    """Whether :func:`install` has run in this process."""
    return bool(_installed)


__all__ = [
    "WATER_BUNDLE",
    "attach",
    "attached",
    "body_wrenches",
    "detach",
    "install",
    "installed",
    "model_water",
    "raise_pending",
    "water_bundle",
    "water_state",
    "water_step",
]
