"""MuJoCo's and daqp's C functions, callable from compiled kernels and from plain Python alike.

A compiled controller tick (:mod:`aquawalk.control.tick`) calls ``mj_inverse``, ``mj_applyFT``
and daqp's solver directly, and the compiled simulator step (:mod:`aquawalk.sim.step_kernel`)
``mj_step``, without a trip through the interpreter. Each function here is a plain Python
function that calls the C function through :mod:`ctypes` (so that a kernel run as Python,
``fn.py_func`` or ``NUMBA_DISABLE_JIT=1``, does the same calls), and, once a kernel is compiled,
an overload that numba links against the same symbol by name (``numba.types.ExternalFunction``,
the library loaded with ``llvmlite``): the machine code refers to the symbol, not to an address,
so it stays valid in numba's on-disk cache.

Pointers cross as 64-bit integers: a MuJoCo struct's address (``MjModel._address``,
``MjData._address``) or a NumPy array's ``arr.ctypes.data``. On the x86-64 and AArch64 calling
conventions an integer and a pointer argument travel in the same register, so the C functions
are declared with ``intp`` arguments for every pointer.

daqp is driven as its own Python ``Model`` drives it (``daqp.pyx``, version 0.11): a workspace
``calloc``-ed with daqp's default settings, ``setup_daqp_main`` on the first problem, then
``daqp_update_ldp`` with the mask of what changed and ``daqp_solve``; so the compiled tick and
the Python tick take the same steps and get the same numbers. :class:`DaqpWorkspace` holds the
problem struct (``DAQPProblem``) and the result struct (``DAQPResult``) as NumPy buffers.
"""

from __future__ import annotations

import ctypes
import glob
import os
import weakref
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: daqp's update masks (``include/constants.h``)
DAQP_UPDATE_RINV, DAQP_UPDATE_M, DAQP_UPDATE_V, DAQP_UPDATE_D = 1, 2, 4, 8
#: bytes reserved for a ``DAQPWorkspace`` (far more than its ``sizeof``; the rest stays 0)
_WORKSPACE_BYTES = 4096
#: ``DAQPProblem``: int n, m, ms; double *H, *f, *A, *bupper, *blower; int *sense, *break_points;
#: int nh, problem_type; as 64-bit words: n|m, ms|pad, H, f, A, bupper, blower, sense, bp, nh|type
_PROBLEM_WORDS = 10
#: ``DAQPResult``: double *x, *lam; double fval, soft_slack; int exitflag, iter, nodes; double
#: solve_time, setup_time: exitflag is the 32-bit int at byte 32
_RESULT_WORDS = 8
RESULT_EXITFLAG_INT = 8


def _mujoco_path() -> str:
    import mujoco

    found = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    found += sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*.dylib")))
    if not found:
        raise ImportError("the mujoco package's shared library was not found")
    return found[0]


def _daqp_path() -> str:
    import daqp

    path = getattr(daqp, "__file__", None)
    if not isinstance(path, str):
        raise ImportError("daqp's extension module has no file")
    return path


_LIBS: dict[str, Any] = {}


def _lib(name: str) -> Any:
    if name not in _LIBS:
        _LIBS[name] = ctypes.CDLL(_mujoco_path() if name == "mujoco" else _daqp_path())
    return _LIBS[name]


_I, _C = ctypes.c_int64, ctypes.c_int
#: name -> (library, argument types, result type); pointers as 64-bit integers (see above)
_SIGNATURES: dict[str, tuple[str, tuple[Any, ...], Any]] = {
    "mj_step": ("mujoco", (_I, _I), None),
    "mj_inverse": ("mujoco", (_I, _I), None),
    "mj_kinematics": ("mujoco", (_I, _I), None),
    "mj_comPos": ("mujoco", (_I, _I), None),
    "mj_comVel": ("mujoco", (_I, _I), None),
    "mj_applyFT": ("mujoco", (_I, _I, _I, _I, _I, _C, _I), None),
    "mj_objectVelocity": ("mujoco", (_I, _I, _C, _C, _I, _C), None),
    "mj_rnePostConstraint": ("mujoco", (_I, _I), None),
    "mj_contactForce": ("mujoco", (_I, _I, _C, _I), None),
    "setup_daqp_main": ("daqp", (_I, _I, _I, _C), _C),
    "daqp_update_ldp": ("daqp", (_C, _I, _I), _C),
    "daqp_solve": ("daqp", (_I, _I), None),
    "allocate_daqp_settings": ("daqp", (_I,), None),
    "free_daqp_workspace": ("daqp", (_I,), None),
    "free_daqp_ldp": ("daqp", (_I,), None),
}
_CFUNCS: dict[str, Any] = {}


def _cfunc(name: str) -> Any:
    if name not in _CFUNCS:
        lib, args, res = _SIGNATURES[name]
        fn = getattr(_lib(lib), name)
        fn.argtypes, fn.restype = list(args), res
        _CFUNCS[name] = fn
    return _CFUNCS[name]


# ---- the functions (plain Python: ctypes); their compiled twins are registered by register_numba
def mj_step(m: int, d: int) -> None:
    """``mj_step(m, d)``: one physics step (what ``mujoco.mj_step(m, d)`` calls)."""
    _cfunc("mj_step")(m, d)


def mj_inverse(m: int, d: int) -> None:
    """``mj_inverse(m, d)``: inverse dynamics, result in ``d->qfrc_inverse``."""
    _cfunc("mj_inverse")(m, d)


def mj_kinematics(m: int, d: int) -> None:
    _cfunc("mj_kinematics")(m, d)


def mj_comPos(m: int, d: int) -> None:
    _cfunc("mj_comPos")(m, d)


def mj_comVel(m: int, d: int) -> None:
    _cfunc("mj_comVel")(m, d)


def mj_applyFT(m: int, d: int, force: int, torque: int, point: int, body: int, qfrc: int) -> None:
    """``mj_applyFT``: add ``J^T`` of a force and torque at ``point`` on ``body`` to ``qfrc``."""
    _cfunc("mj_applyFT")(m, d, force, torque, point, body, qfrc)


def mj_objectVelocity(m: int, d: int, objtype: int, objid: int, res: int, flg_local: int) -> None:
    _cfunc("mj_objectVelocity")(m, d, objtype, objid, res, flg_local)


def mj_rnePostConstraint(m: int, d: int) -> None:
    """``mj_rnePostConstraint(m, d)``: the bodies' interaction wrenches (``d->cfrc_int``, ``cacc``,
    ``cfrc_ext``) with the constraint forces."""
    _cfunc("mj_rnePostConstraint")(m, d)


def mj_contactForce(m: int, d: int, contact: int, result: int) -> None:
    """``mj_contactForce(m, d, id, result)``: contact ``id``'s force and torque in its own frame
    (6 doubles at ``result``, the normal force first)."""
    _cfunc("mj_contactForce")(m, d, contact, result)


def daqp_setup(problem: int, work: int) -> int:
    """``setup_daqp_main(problem, work, NULL, 0)``: the first problem; its exit flag."""
    return int(_cfunc("setup_daqp_main")(problem, work, 0, 0))


def daqp_update(mask: int, work: int, problem: int) -> int:
    """``daqp_update_ldp(mask, work, problem)``: refresh what ``mask`` says changed."""
    return int(_cfunc("daqp_update_ldp")(mask, work, problem))


def daqp_solve(result: int, work: int) -> None:
    """``daqp_solve(result, work)``: solve, hot-started from the last working set."""
    _cfunc("daqp_solve")(result, work)


# ---- arrays by address: a kernel's arguments that are the same arrays every call, in one frame
#: the kinds of a frame's slot (word 1 of its 4: address or value, kind, first and second extent)
KIND_F64, KIND_F64_2D, KIND_I64, KIND_I32, KIND_BOOL, KIND_BOOL_2D, KIND_INT = 1, 2, 3, 4, 5, 6, 7
#: (dtype, dimensions) of an array -> the kind of its slot
_KINDS: dict[tuple[Any, int], int] = {
    (np.float64, 1): KIND_F64, (np.float64, 2): KIND_F64_2D, (np.int64, 1): KIND_I64,
    (np.int32, 1): KIND_I32, (np.bool_, 1): KIND_BOOL, (np.bool_, 2): KIND_BOOL_2D,
}  # fmt: skip
_KIND_DTYPE: dict[int, Any] = {kind: dtype for (dtype, _ndim), kind in _KINDS.items()}
FRAME_WORDS = 4


def _array_at(address: int, dtype: Any, shape: tuple[int, ...]) -> Any:
    """The memory at ``address`` as an array of ``dtype`` and ``shape`` (a view: no copy)."""
    ctype = np.ctypeslib.as_ctypes_type(dtype)
    return np.ctypeslib.as_array(ctypes.cast(int(address), ctypes.POINTER(ctype)), shape=shape)


def f64_at(address: int, n: int) -> FloatArray:
    """The ``n`` doubles at ``address`` as an array (a view: no copy)."""
    return _array_at(address, np.float64, (int(n),))  # type: ignore[no-any-return]


def i32_at(address: int, n: int) -> NDArray[np.int32]:
    """The ``n`` 32-bit ints at ``address`` as an array (a view: no copy)."""
    return _array_at(address, np.int32, (int(n),))  # type: ignore[no-any-return]


def frame_of(items: list[Any] | tuple[Any, ...]) -> NDArray[np.int64]:
    """A frame (int64, :data:`FRAME_WORDS` a slot) of ``items``: C-contiguous NumPy arrays (float64
    or bool of 1 or 2 dimensions, int64 or int32 of 1) by address, and Python ints by value.

    A kernel given the frame reads its slots with :func:`frame_f64` and the others: one argument
    for the whole list, whose crossing into machine code costs about a twentieth of the list's.
    The arrays must stay alive and in place as long as the frame is used (:class:`Frame` keeps
    them)."""
    frame = np.zeros(FRAME_WORDS * len(items), dtype=np.int64)
    for k, item in enumerate(items):
        w = frame[FRAME_WORDS * k : FRAME_WORDS * (k + 1)]
        if isinstance(item, (int, np.integer)) and not isinstance(item, bool):
            w[0], w[1] = int(item), KIND_INT
            continue
        if not isinstance(item, np.ndarray) or not item.flags.c_contiguous:
            raise ValueError(
                f"frame slot {k}: a C-contiguous NumPy array or an int, not {type(item).__name__}"
            )
        kind = _KINDS.get((item.dtype.type, item.ndim))
        if kind is None:
            raise ValueError(f"frame slot {k}: {item.dtype} array of {item.ndim} dimensions")
        w[0], w[1] = item.ctypes.data, kind
        w[2] = item.shape[0]
        w[3] = item.shape[1] if item.ndim == 2 else 1
    return frame


class Frame:
    """:func:`frame_of` ``items``, the slots named by ``names`` (a kernel's ``*_FRAME``: their
    number must match), with the items kept alive as long as the frame: pass :attr:`array` to the
    kernel."""

    def __init__(self, items: tuple[Any, ...], names: tuple[str, ...]) -> None:
        if len(items) != len(names):
            raise ValueError(f"{len(items)} items for a frame of {len(names)} slots ({', '.join(names)})")
        self.items = items
        self.array = frame_of(items)


def _slot(frame: NDArray[np.int64], k: int, kind: int) -> NDArray[np.int64]:
    w = frame[FRAME_WORDS * k : FRAME_WORDS * (k + 1)]
    if w[1] != kind:
        raise ValueError(f"frame slot {k} holds kind {w[1]}, not {kind}")
    return w


def _view(frame: NDArray[np.int64], k: int, kind: int, shape: tuple[int, ...]) -> Any:
    return _array_at(int(_slot(frame, k, kind)[0]), _KIND_DTYPE[kind], shape)


def frame_f64(frame: NDArray[np.int64], k: int) -> FloatArray:
    """Slot ``k`` of ``frame``: a float64 array of 1 dimension (a view of the array's memory)."""
    return _view(frame, k, KIND_F64, (int(frame[FRAME_WORDS * k + 2]),))  # type: ignore[no-any-return]


def frame_f64_2d(frame: NDArray[np.int64], k: int) -> FloatArray:
    """Slot ``k`` of ``frame``: a float64 array of 2 dimensions."""
    w = FRAME_WORDS * k
    return _view(frame, k, KIND_F64_2D, (int(frame[w + 2]), int(frame[w + 3])))  # type: ignore[no-any-return]


def frame_i64(frame: NDArray[np.int64], k: int) -> NDArray[np.int64]:
    """Slot ``k`` of ``frame``: an int64 array."""
    return _view(frame, k, KIND_I64, (int(frame[FRAME_WORDS * k + 2]),))  # type: ignore[no-any-return]


def frame_i32(frame: NDArray[np.int64], k: int) -> NDArray[np.int32]:
    """Slot ``k`` of ``frame``: an int32 array."""
    return _view(frame, k, KIND_I32, (int(frame[FRAME_WORDS * k + 2]),))  # type: ignore[no-any-return]


def frame_bool(frame: NDArray[np.int64], k: int) -> NDArray[np.bool_]:
    """Slot ``k`` of ``frame``: a bool array."""
    return _view(frame, k, KIND_BOOL, (int(frame[FRAME_WORDS * k + 2]),))  # type: ignore[no-any-return]


def frame_bool_2d(frame: NDArray[np.int64], k: int) -> NDArray[np.bool_]:
    """Slot ``k`` of ``frame``: a bool array of 2 dimensions."""
    w = FRAME_WORDS * k
    return _view(frame, k, KIND_BOOL_2D, (int(frame[w + 2]), int(frame[w + 3])))  # type: ignore[no-any-return]


def frame_int(frame: NDArray[np.int64], k: int) -> int:
    """Slot ``k`` of ``frame``: an int (an address, for the C functions above)."""
    return int(_slot(frame, k, KIND_INT)[0])


_REGISTERED: list[bool] = []


def register_numba() -> None:
    """Teach numba the functions above (called by :mod:`aquawalk.compiled` before a compile)."""
    if _REGISTERED:
        return
    import llvmlite.binding as llvm
    from numba import types as t
    from numba.extending import overload

    llvm.load_library_permanently(_mujoco_path())
    llvm.load_library_permanently(_daqp_path())
    numba_type: dict[Any, Any] = {_I: t.int64, _C: t.intc, None: t.void}

    def ext(name: str) -> Any:
        """The C function ``name`` for numba, its signature that of :data:`_SIGNATURES`."""
        _lib_name, args, res = _SIGNATURES[name]
        return t.ExternalFunction(name, numba_type[res](*(numba_type[a] for a in args)))

    c_step = ext("mj_step")
    c_inverse = ext("mj_inverse")
    c_kinematics = ext("mj_kinematics")
    c_compos = ext("mj_comPos")
    c_comvel = ext("mj_comVel")
    c_applyft = ext("mj_applyFT")
    c_objvel = ext("mj_objectVelocity")
    c_rnepost = ext("mj_rnePostConstraint")
    c_contactforce = ext("mj_contactForce")
    c_setup = ext("setup_daqp_main")
    c_update = ext("daqp_update_ldp")
    c_solve = ext("daqp_solve")

    # every overload forwards to the C symbol, converting the int arguments to C ints
    @overload(mj_step, inline="always")
    def _step(m: Any, d: Any) -> Any:
        def impl(m: Any, d: Any) -> Any:
            return c_step(m, d)

        return impl

    @overload(mj_inverse, inline="always")
    def _inverse(m: Any, d: Any) -> Any:
        def impl(m: Any, d: Any) -> Any:
            return c_inverse(m, d)

        return impl

    @overload(mj_kinematics, inline="always")
    def _kinematics(m: Any, d: Any) -> Any:
        def impl(m: Any, d: Any) -> Any:
            return c_kinematics(m, d)

        return impl

    @overload(mj_comPos, inline="always")
    def _compos(m: Any, d: Any) -> Any:
        def impl(m: Any, d: Any) -> Any:
            return c_compos(m, d)

        return impl

    @overload(mj_comVel, inline="always")
    def _comvel(m: Any, d: Any) -> Any:
        def impl(m: Any, d: Any) -> Any:
            return c_comvel(m, d)

        return impl

    @overload(mj_applyFT, inline="always")
    def _applyft(m: Any, d: Any, force: Any, torque: Any, point: Any, body: Any, qfrc: Any) -> Any:
        def impl(m: Any, d: Any, force: Any, torque: Any, point: Any, body: Any, qfrc: Any) -> Any:
            return c_applyft(m, d, force, torque, point, np.intc(body), qfrc)

        return impl

    @overload(mj_objectVelocity, inline="always")
    def _objvel(m: Any, d: Any, objtype: Any, objid: Any, res: Any, flg_local: Any) -> Any:
        def impl(m: Any, d: Any, objtype: Any, objid: Any, res: Any, flg_local: Any) -> Any:
            return c_objvel(m, d, np.intc(objtype), np.intc(objid), res, np.intc(flg_local))

        return impl

    @overload(mj_rnePostConstraint, inline="always")
    def _rnepost(m: Any, d: Any) -> Any:
        def impl(m: Any, d: Any) -> Any:
            return c_rnepost(m, d)

        return impl

    @overload(mj_contactForce, inline="always")
    def _contactforce(m: Any, d: Any, contact: Any, result: Any) -> Any:
        def impl(m: Any, d: Any, contact: Any, result: Any) -> Any:
            return c_contactforce(m, d, np.intc(contact), result)

        return impl

    @overload(daqp_setup, inline="always")
    def _setup(problem: Any, work: Any) -> Any:
        def impl(problem: Any, work: Any) -> Any:
            return c_setup(problem, work, 0, np.intc(0))

        return impl

    @overload(daqp_update, inline="always")
    def _update(mask: Any, work: Any, problem: Any) -> Any:
        def impl(mask: Any, work: Any, problem: Any) -> Any:
            return c_update(np.intc(mask), work, problem)

        return impl

    @overload(daqp_solve, inline="always")
    def _solve(result: Any, work: Any) -> Any:
        def impl(result: Any, work: Any) -> Any:
            return c_solve(result, work)

        return impl

    _register_frames()
    _REGISTERED.append(True)


def _register_frames() -> None:
    """numba's twins of :func:`frame_f64` and the others, :func:`f64_at` and :func:`i32_at`: the
    address as a pointer, the array with ``numba.carray`` (no copy, no ownership). Not inlined
    into numba's IR (LLVM inlines them anyway): a kernel reads 69 slots, and inlining each call in
    numba's IR doubled the controller tick's compile time (22 s against 13.6 s, same speed)."""
    import numba
    from numba import types as t
    from numba.extending import intrinsic, overload

    carray: Any = numba.carray  # type: ignore[attr-defined]

    def _address_to_pointer(typingctx: Any, address: Any) -> Any:
        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.inttoptr(args[0], context.get_value_type(t.voidptr))

        return t.voidptr(t.int64), codegen

    address_to_pointer: Any = intrinsic(_address_to_pointer)

    def checked(kind: int) -> Any:
        @numba.njit
        def word(frame: Any, k: int) -> Any:
            w = FRAME_WORDS * k
            if frame[w + 1] != kind:
                raise ValueError("a frame slot holds another kind of value")
            return w

        return word

    def one_d(fn: Any, kind: int, dtype: Any) -> None:
        word = checked(kind)

        @overload(fn)
        def _ov(frame: Any, k: Any) -> Any:
            def impl(frame: Any, k: Any) -> Any:
                w = word(frame, k)
                return carray(address_to_pointer(frame[w]), (frame[w + 2],), dtype)

            return impl

    @overload(f64_at)
    def _f64_at(address: Any, n: Any) -> Any:
        def impl(address: Any, n: Any) -> Any:
            return carray(address_to_pointer(address), (n,), np.float64)

        return impl

    @overload(i32_at)
    def _i32_at(address: Any, n: Any) -> Any:
        def impl(address: Any, n: Any) -> Any:
            return carray(address_to_pointer(address), (n,), np.int32)

        return impl

    one_d(frame_f64, KIND_F64, np.float64)
    one_d(frame_i64, KIND_I64, np.int64)
    one_d(frame_i32, KIND_I32, np.int32)
    one_d(frame_bool, KIND_BOOL, np.bool_)

    def two_d(fn: Any, kind: int, dtype: Any) -> None:
        word = checked(kind)

        @overload(fn)
        def _ov(frame: Any, k: Any) -> Any:
            def impl(frame: Any, k: Any) -> Any:
                w = word(frame, k)
                return carray(address_to_pointer(frame[w]), (frame[w + 2], frame[w + 3]), dtype)

            return impl

    two_d(frame_f64_2d, KIND_F64_2D, np.float64)
    two_d(frame_bool_2d, KIND_BOOL_2D, np.bool_)
    word_int = checked(KIND_INT)

    @overload(frame_int)
    def _fi(frame: Any, k: Any) -> Any:
        def impl(frame: Any, k: Any) -> Any:
            return frame[word_int(frame, k)]

        return impl


class DaqpWorkspace:
    """A daqp workspace and the problem/result structs for fixed NumPy arrays ``H, f, A, bu, bl``.

    The arrays must stay alive (and in place) as long as the workspace: the problem struct points
    into them. ``x`` receives the solution, ``lam`` the multipliers.
    """

    def __init__(self, h: FloatArray, f: FloatArray, a: FloatArray, bu: FloatArray, bl: FloatArray) -> None:
        n, m = int(f.size), int(bu.size)
        for arr in (h, f, a, bu, bl):
            if not (arr.dtype == np.float64 and arr.flags.c_contiguous):
                raise ValueError("daqp's arrays must be C-contiguous float64")
        self.arrays = (h, f, a, bu, bl)
        self.x = np.zeros(n)
        self.lam = np.zeros(m)
        self.sense = np.zeros(m, dtype=np.intc)
        self.work = np.zeros(_WORKSPACE_BYTES // 8, dtype=np.int64)
        self.problem = np.zeros(_PROBLEM_WORDS, dtype=np.int64)
        p32 = self.problem.view(np.int32)
        p32[0], p32[1], p32[2] = n, m, m - a.shape[0]
        bufs: tuple[NDArray[Any], ...] = (h, f, a, bu, bl, self.sense)
        for k, buf in enumerate(bufs):
            self.problem[2 + k] = buf.ctypes.data
        self.result = np.zeros(_RESULT_WORDS, dtype=np.int64)
        self.result[0], self.result[1] = self.x.ctypes.data, self.lam.ctypes.data
        self.result_int = self.result.view(np.int32)
        self.work_ptr = int(self.work.ctypes.data)
        self.problem_ptr = int(self.problem.ctypes.data)
        self.result_ptr = int(self.result.ctypes.data)
        _cfunc("allocate_daqp_settings")(self.work_ptr)
        #: 0 until the first problem was set up (by the tick that solves it first)
        self.state = np.zeros(1, dtype=np.int64)
        weakref.finalize(self, _free_workspace, self.work, self.state)

    @property
    def exitflag(self) -> int:
        return int(self.result_int[RESULT_EXITFLAG_INT])


def _free_workspace(work: NDArray[np.int64], state: NDArray[np.int64]) -> None:
    ptr = int(work.ctypes.data)
    if state[0]:
        _cfunc("free_daqp_workspace")(ptr)  # frees the settings too
        _cfunc("free_daqp_ldp")(ptr)
    else:
        settings = ctypes.c_void_p.from_address(ptr + _settings_offset()).value
        if settings:
            ctypes.CDLL(None).free(ctypes.c_void_p(settings))


def _settings_offset() -> int:
    """Byte offset of ``DAQPWorkspace.settings``, found once: the only word set by
    ``allocate_daqp_settings`` in a zeroed workspace."""
    probe = np.zeros(_WORKSPACE_BYTES // 8, dtype=np.int64)
    _cfunc("allocate_daqp_settings")(int(probe.ctypes.data))
    (words,) = np.nonzero(probe)
    ctypes.CDLL(None).free(ctypes.c_void_p(int(probe[words[0]])))
    return int(words[0]) * 8
