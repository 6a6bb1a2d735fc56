"""The field layout of what crosses the controller/plant seam: one row per field.

A :class:`Field` is one row of the layout table: its name, shape, element type, unit(s) and
valid range (and, for arrays, the name of each element). The readings' table is the class
body of :class:`~aquawalk.interface.readings.Readings` (its fields *are* the rows); the valve
command's table is :data:`~aquawalk.interface.command.COMMAND_LAYOUT`. The network protocol
(``docs/protocol.md``, :mod:`aquawalk.bridge`) is generated from these tables, so a field added
to a table is carried by the protocol with no other edit.

Element types are those of the wire: ``"f8"`` (IEEE 754 binary64) and ``"u1"`` (an unsigned
byte; a boolean flag is 0 or 1). Ranges are closed intervals ``[low, high]`` per element.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar, overload

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

T = TypeVar("T")

#: wire element types: struct code and size in bytes
WIRE_TYPES: dict[str, tuple[str, int]] = {"f8": ("d", 8), "u1": ("B", 1)}


def _per_element(name: str, what: str, value: Any, n: int) -> tuple[Any, ...]:
    if isinstance(value, (tuple, list)):
        if len(value) != n:
            raise ValueError(f"field {name}: {what} has {len(value)} entries for {n} elements")
        return tuple(value)
    return (value,) * n


class Field(Generic[T]):
    """One row of a layout table; on a message class, also the descriptor reading the value
    (the class's ``field_value(field)``: a view of the message's record for an array, a float for
    a scalar).

    ``shape``: ``()`` for a scalar. ``dtype``: ``"f8"`` or ``"u1"``. ``unit``, ``low``, ``high``:
    one value for every element or one per element (C order). ``elements``: a name per
    element (default ``name[i]``). ``doc``: what the field is, for the documentation.
    """

    __slots__ = ("_given_elements", "doc", "dtype", "high", "index", "low", "name", "shape", "size", "units")

    def __init__(
        self,
        shape: tuple[int, ...],
        dtype: str,
        unit: str | Sequence[str],
        low: float | Sequence[float],
        high: float | Sequence[float],
        doc: str,
        *,
        elements: Sequence[str] | None = None,
        name: str = "",
    ) -> None:
        if dtype not in WIRE_TYPES:
            raise ValueError(f"dtype {dtype!r} is not a wire type ({', '.join(WIRE_TYPES)})")
        self.name = name
        self.shape = tuple(int(s) for s in shape)
        self.size = math.prod(self.shape)
        self.dtype = dtype
        self.doc = doc
        self.index = -1
        self._finish(unit, low, high, elements)

    def _finish(
        self,
        unit: str | Sequence[str],
        low: float | Sequence[float],
        high: float | Sequence[float],
        elements: Sequence[str] | None,
    ) -> None:
        n, name = self.size, self.name
        self.units: tuple[str, ...] = _per_element(name, "unit", unit, n)
        self.low: tuple[float, ...] = tuple(float(v) for v in _per_element(name, "low", low, n))
        self.high: tuple[float, ...] = tuple(float(v) for v in _per_element(name, "high", high, n))
        if any(not lo < hi for lo, hi in zip(self.low, self.high, strict=True)):
            raise ValueError(f"field {name}: every low must be below its high")
        if elements is not None and len(elements) != n:
            raise ValueError(f"field {name}: {len(elements)} element names for {n} elements")
        self._given_elements = None if elements is None else tuple(elements)

    @property
    def elements(self) -> tuple[str, ...]:
        """A name per element (C order): as given, else ``name`` (scalar) or ``name[i]``."""
        if self._given_elements is not None:
            return self._given_elements
        return (self.name,) if not self.shape else tuple(f"{self.name}[{i}]" for i in range(self.size))

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> Field[T]: ...
    @overload
    def __get__(self, obj: object, owner: type | None = None) -> T: ...
    def __get__(self, obj: object, owner: type | None = None) -> Field[T] | T:
        if obj is None:
            return self
        msg: Any = obj
        value: T = msg.field_value(self)
        return value

    def empty(self) -> Any:
        """The zero value of this field (a float, or a new array of its shape)."""
        if not self.shape:
            return 0.0
        return np.zeros(self.shape, dtype=bool if self.dtype == "u1" else np.float64)

    def __repr__(self) -> str:
        return f"Field({self.name!r}, shape={self.shape}, dtype={self.dtype!r})"


def scalar(unit: str, low: float, high: float, doc: str) -> Field[float]:
    """A float64 scalar field."""
    return Field((), "f8", unit, low, high, doc)


def vector(
    shape: int | tuple[int, ...],
    unit: str | Sequence[str],
    low: float | Sequence[float],
    high: float | Sequence[float],
    doc: str,
    *,
    elements: Sequence[str] | None = None,
) -> Field[FloatArray]:
    """A float64 array field."""
    s = (shape,) if isinstance(shape, int) else shape
    return Field(s, "f8", unit, low, high, doc, elements=elements)


def flags(
    shape: int | tuple[int, ...], doc: str, *, elements: Sequence[str] | None = None
) -> Field[BoolArray]:
    """A boolean array field (a byte per element on the wire, 0 or 1)."""
    s = (shape,) if isinstance(shape, int) else shape
    return Field(s, "u1", "1", 0.0, 1.0, doc, elements=elements)


@dataclass(frozen=True)
class Element:
    """One scalar of a layout, as the protocol carries it."""

    field: str
    element: str
    dtype: str
    unit: str
    low: float
    high: float
    doc: str


class Layout:
    """An ordered table of :class:`Field` rows (the fields of one message kind)."""

    def __init__(self, name: str, fields: Sequence[Field[Any]]) -> None:
        self.name = name
        self.fields: tuple[Field[Any], ...] = tuple(fields)
        names = [f.name for f in self.fields]
        if len(set(names)) != len(names) or not all(names):
            raise ValueError(f"layout {name}: field names must be unique and non-empty")
        for k, f in enumerate(self.fields):
            f.index = k

    def __iter__(self) -> Iterator[Field[Any]]:
        return iter(self.fields)

    def __len__(self) -> int:
        return len(self.fields)

    def __getitem__(self, name: str) -> Field[Any]:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"layout {self.name} has no field {name!r}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    @property
    def dtype(self) -> np.dtype[Any]:
        """The layout as a structured dtype (a record of its fields: ``f8`` floats, ``u1`` flags),
        what the compiled kernels read and write by field name."""
        return np.dtype([(f.name, f.dtype, f.shape) if f.shape else (f.name, f.dtype) for f in self.fields])

    def elements(self) -> Iterator[Element]:
        """Every scalar of the layout in wire order (fields in order, each in C order)."""
        for f in self.fields:
            for k in range(f.size):
                yield Element(f.name, f.elements[k], f.dtype, f.units[k], f.low[k], f.high[k], f.doc)
