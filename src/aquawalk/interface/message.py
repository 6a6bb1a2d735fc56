"""A message of the seam: one record of its layout's dtype, its fields read by name.

:class:`Message` is the base of :class:`~aquawalk.interface.readings.Readings`,
:class:`~aquawalk.interface.command.Command` and
:class:`~aquawalk.interface.telemetry.Telemetry`: each subclass's body is its layout table (a
:class:`~aquawalk.interface.layout.Field` per row), and each instance holds one record of the
layout's dtype (:attr:`Message.record`, a one-element structured array). The compiled kernels
read and write the record by field name; Python code reads the fields as attributes (an array
field is a view of the record, a scalar a float) and writes them with :meth:`Message.set`.
"""

from __future__ import annotations

from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import NDArray

from .layout import Field, Layout


class Message:
    """One record of the subclass's :attr:`layout` (see the module docstring)."""

    __slots__ = ("raw", "record")

    #: the table of the subclass body, in order (set by :func:`table`)
    layout: ClassVar[Layout]

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Every field by keyword (or positionally in table order)."""
        fields = self.layout.fields
        if len(args) > len(fields):
            raise TypeError(f"{type(self).__name__} takes at most {len(fields)} positional fields")
        values = dict(zip((f.name for f in fields), args, strict=False))
        for f in fields[len(args) :]:
            try:
                values[f.name] = kwargs.pop(f.name)
            except KeyError:
                raise TypeError(f"{type(self).__name__}: missing field {f.name!r}") from None
        if kwargs:
            raise TypeError(f"{type(self).__name__}: unknown field(s) {', '.join(map(repr, kwargs))}")
        self.record: NDArray[np.void] = np.zeros(1, dtype=self.layout.dtype)
        #: the record's bytes (a view): ``a.raw[:] = b.raw`` copies a message in one ``memcpy``
        #: (NumPy copies a structured array field by field, some ten times slower)
        self.raw: NDArray[np.uint8] = self.record.view(np.uint8)
        for name, value in values.items():
            self.record[0][name] = value

    @classmethod
    def of_record(cls, record: NDArray[np.void]) -> Self:
        """A message over ``record`` itself (no copy): a one-element array of the layout's dtype."""
        if record.dtype != cls.layout.dtype or record.shape != (1,):
            raise TypeError(f"{cls.__name__}: a one-element record of {cls.layout.dtype}, not {record.dtype}")
        msg = cls.__new__(cls)
        msg.record = record
        msg.raw = record.view(np.uint8)
        return msg

    @classmethod
    def empty(cls) -> Self:
        """All zeros (no contact, no command)."""
        return cls.of_record(np.zeros(1, dtype=cls.layout.dtype))

    def field_value(self, f: Field[Any]) -> Any:
        """The value of field ``f``: a view of the record (array fields; flags as booleans) or a float."""
        v = self.record[0][f.name]
        if not f.shape:
            return float(v)
        return v.view(np.bool_) if f.dtype == "u1" else v

    def set(self, **values: Any) -> None:
        """Write fields by name."""
        for name, value in values.items():
            if name not in self.layout.names:
                raise KeyError(f"{type(self).__name__} has no field {name!r}")
            self.record[0][name] = value

    def copy(self) -> Self:
        """A detached copy."""
        return type(self).of_record(self.record.copy())

    def copy_from(self, other: Message) -> None:
        """Overwrite this message with ``other`` (of the same layout)."""
        self.raw[:] = other.raw

    def as_dict(self) -> dict[str, Any]:
        """Field name -> value (views of the record for the arrays)."""
        return {f.name: self.field_value(f) for f in self.layout.fields}

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Message)
            and type(other) is type(self)
            and bool(np.array_equal(self.raw, other.raw))
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        body = ", ".join(f"{k}={v!r}" for k, v in self.as_dict().items())
        return f"{type(self).__name__}({body})"


def table(cls: type[Message], name: str) -> Layout:
    """Set ``cls.layout`` from the :class:`Field` rows of its body (in order) and return it."""
    layout = Layout(name, [v for v in vars(cls).values() if isinstance(v, Field)])
    cls.layout = layout
    return layout


__all__ = ["Message", "table"]
