"""Named, typed records: the state and constants that cross into compiled kernels.

A record type is a NumPy structured dtype built from a table of ``(name, shape, doc)`` rows
(:func:`record_type`); a record is a one-element structured array of that type
(:func:`new_record`). A kernel (:mod:`aquawalk.compiled`) takes the record array and reads and
writes its fields by name (``r = rec[0]; r["period_s"]``, ``r["q_ref"][i] = ...``): numba types
the argument by its dtype, field names included, so a record of another layout is a type
error at the call, never a silent swap of two numbers. The same source runs as plain Python on
the same array (a structured element indexed by field name is a view: writes go to the array).

Field element types: ``"f8"`` (float64, the default), ``"i8"`` (int64) and ``"u1"`` (a flag, 0
or 1; numba has no boolean sub-arrays in records). A shape of ``()`` is a scalar.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: the element types a record field may have
RECORD_TYPES: tuple[str, ...] = ("f8", "i8", "u1")


@dataclass(frozen=True)
class Slot:
    """One field of a record type: its name, element type, shape and meaning (with its unit)."""

    name: str
    shape: tuple[int, ...] = ()
    dtype: str = "f8"
    doc: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"record field {self.name!r}: not an identifier")
        if self.dtype not in RECORD_TYPES:
            raise ValueError(f"record field {self.name}: type {self.dtype!r} is not one of {RECORD_TYPES}")
        if any(int(n) < 1 for n in self.shape):
            raise ValueError(f"record field {self.name}: every extent of {self.shape} must be >= 1")


def f8(name: str, shape: int | tuple[int, ...] = (), doc: str = "") -> Slot:
    """A float64 field (a scalar, or an array of ``shape``)."""
    return Slot(name, (shape,) if isinstance(shape, int) else tuple(shape), "f8", doc)


def i8(name: str, shape: int | tuple[int, ...] = (), doc: str = "") -> Slot:
    """An int64 field (indices, counts)."""
    return Slot(name, (shape,) if isinstance(shape, int) else tuple(shape), "i8", doc)


def u1(name: str, shape: int | tuple[int, ...] = (), doc: str = "") -> Slot:
    """A flag field (uint8: 0 or 1)."""
    return Slot(name, (shape,) if isinstance(shape, int) else tuple(shape), "u1", doc)


def record_type(slots: Iterable[Slot]) -> np.dtype[Any]:
    """The structured dtype of ``slots`` (names unique, in order, packed)."""
    rows = list(slots)
    names = [s.name for s in rows]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"record fields named twice: {', '.join(dup)}")
    return np.dtype([(s.name, s.dtype, s.shape) if s.shape else (s.name, s.dtype) for s in rows])


def new_record(dtype: np.dtype[Any], values: Mapping[str, Any] | None = None) -> NDArray[Any]:
    """A one-element record array of ``dtype``, zeros but for ``values`` (field name -> value)."""
    rec = np.zeros(1, dtype=dtype)
    for name, value in (values or {}).items():
        if dtype.names is None or name not in dtype.names:
            raise KeyError(f"record has no field {name!r}")
        rec[0][name] = value
    return rec


def float_record_view(buffer: NDArray[np.float64], dtype: np.dtype[Any]) -> NDArray[Any]:
    """The first ``dtype.itemsize / 8`` doubles of ``buffer`` as a one-element record of ``dtype``
    (every field float64): a view, so writes reach ``buffer`` (e.g. ``mjData.userdata``)."""
    if dtype.fields is None or any(np.dtype(f[0]).base != np.float64 for f in dtype.fields.values()):
        raise TypeError("a float record view needs a dtype of float64 fields only")
    n = dtype.itemsize // 8
    if buffer.dtype != np.float64 or buffer.ndim != 1 or buffer.size < n or not buffer.flags.c_contiguous:
        raise ValueError(f"the buffer must hold at least {n} contiguous doubles (has {buffer.size})")
    return buffer[:n].view(dtype)


__all__ = [
    "RECORD_TYPES",
    "Slot",
    "f8",
    "float_record_view",
    "i8",
    "new_record",
    "record_type",
    "u1",
]
