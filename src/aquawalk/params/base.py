"""Machinery shared by every parameter section: declared fields, validation by pydantic.

A section is a frozen dataclass decorated with :func:`section`, whose fields are declared with
:func:`spec`, which records the unit, a one-line description and the valid range::

    @section
    class BodyParams(Section):
        SECTION = "body"
        mass: float = spec(4.0, unit="kg", doc="trunk mass m", low=0.0, low_open=True, high=1e4)

:func:`section` turns the class into a pydantic dataclass: each field's type and its ``spec``
become pydantic constraints (strict types, so that ``"3"`` is not a number and ``1`` is not
``true``; an integer is accepted where a float is due), and pydantic checks every construction,
``dataclasses.replace`` included. Its errors are translated into one
:class:`~aquawalk.errors.ParameterError` naming ``section.key``, the value and the valid range;
the section's own cross-field :meth:`Section.check` runs after the fields are valid.

Vectors are tuples (immutable); TOML's lists are accepted for them. Nested sections
(``[robot.hip]``) are fields whose type is itself a section; a nested table merges over it.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import types
import typing
from collections.abc import Callable, Mapping
from typing import Annotated, Any, ClassVar, Literal, Self, TypeVar, Union

import annotated_types as at
import pydantic
import pydantic.dataclasses
from pydantic_core import ErrorDetails

from ..errors import AquawalkError, ParameterError

T = TypeVar("T")
S = TypeVar("S", bound=type)

_META = "aquawalk"

#: Longest list a vector field accepts when its spec gives no ``length``.
MAX_LIST_LENGTH = 1000
#: Longest string a text field accepts.
MAX_STRING_LENGTH = 4096

_CONFIG = pydantic.ConfigDict(extra="forbid", allow_inf_nan=False, revalidate_instances="never")


@dataclasses.dataclass(frozen=True)
class Spec:
    """What a parameter field means and which values it accepts."""

    unit: str
    doc: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None

    def range_text(self) -> str:
        if self.choices is not None:
            return "must be one of " + ", ".join(repr(c) for c in self.choices)
        if self.low is None and self.high is None:
            return "must be finite"
        if self.low is not None and self.high is not None:
            left = "(" if self.low_open else "["
            right = ")" if self.high_open else "]"
            return f"must be in {left}{_fmt(self.low)}, {_fmt(self.high)}{right}"
        if self.low is not None:
            return f"must be {'>' if self.low_open else '>='} {_fmt(self.low)}"
        assert self.high is not None
        return f"must be {'<' if self.high_open else '<='} {_fmt(self.high)}"

    def contains(self, x: float) -> bool:
        if not math.isfinite(x):
            return False
        if self.low is not None and (x < self.low or (self.low_open and x == self.low)):
            return False
        return not (self.high is not None and (x > self.high or (self.high_open and x == self.high)))

    def constraints(self) -> list[Any]:
        """The range as annotated-types constraints (pydantic checks them, JSON Schema shows them)."""
        out: list[Any] = []
        if self.low is not None:
            out.append(at.Gt(self.low) if self.low_open else at.Ge(self.low))
        if self.high is not None:
            out.append(at.Lt(self.high) if self.high_open else at.Le(self.high))
        return out

    def description(self) -> str:
        return f"{self.doc} [{self.unit}]" if self.unit else self.doc


def _fmt(x: float) -> str:
    return repr(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(x)


def spec(
    default: T,
    *,
    unit: str = "",
    doc: str,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    choices: tuple[str, ...] | None = None,
    length: int | None = None,
) -> T:
    """Declare a parameter field with its default, unit, description and valid range.

    ``low``/``high`` bound a number, or every entry of a vector; ``length`` fixes a vector's
    length; ``choices`` lists the accepted strings.
    """
    s = Spec(
        unit=unit,
        doc=doc,
        low=low,
        high=high,
        low_open=low_open,
        high_open=high_open,
        choices=choices,
        length=length,
    )
    meta = {_META: s, "description": s.description(), "json_schema_extra": {"unit": unit} if unit else None}
    if isinstance(default, Section):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def field_spec(f: dataclasses.Field[Any]) -> Spec:
    s = f.metadata.get(_META)
    if not isinstance(s, Spec):
        raise TypeError(f"field {f.name} was not declared with spec()")
    return s


class Section:
    """Base class of every parameter section (a frozen pydantic dataclass of SI values)."""

    #: dotted name of the section in the TOML file, e.g. ``"body"`` or ``"robot.hip"``
    SECTION: ClassVar[str] = ""

    def __post_init__(self) -> None:
        self.check()

    def check(self) -> None:
        """Cross-field checks of the section; raise :class:`ParameterError`."""

    def to_dict(self) -> dict[str, Any]:
        """The section as plain TOML/JSON types (vectors as lists, nested sections as tables)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            out[f.name] = v.to_dict() if isinstance(v, Section) else (list(v) if isinstance(v, tuple) else v)
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], base: Self | None = None) -> Self:
        """Merge ``data`` (a TOML table) over ``base`` (default: the defaults) and validate.

        Unknown keys are rejected by name; nested tables merge recursively.
        """
        start = (base if base is not None else cls()).to_dict()
        return validate(cls, merged(start, data))


def is_section_type(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, Section)


# -- from a declared field to a pydantic type ------------------------------------------------------
def _field_type(owner: str, hint: Any, s: Spec | None) -> Any:
    """The pydantic type of a field: its declared type with the spec's constraints, strict."""
    if is_section_type(hint):
        if "__pydantic_validator__" not in hint.__dict__:
            raise TypeError(
                f"{owner}: {hint.__name__} must be declared with @section (aquawalk.params.base), "
                "not @dataclasses.dataclass"
            )
        return hint
    if s is None:
        raise TypeError(f"{owner}: declare the field with spec()")
    origin = typing.get_origin(hint)
    if origin in (Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(options) != 1:
            raise TypeError(f"{owner}: unsupported parameter type {hint!r}")
        return _field_type(owner, options[0], s) | None
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) != 2 or args[1] is not Ellipsis:
            raise TypeError(f"{owner}: a vector is declared tuple[X, ...], not {hint!r}")
        n_min, n_max = (s.length, s.length) if s.length is not None else (0, MAX_LIST_LENGTH)
        return Annotated[tuple[_field_type(owner, args[0], s), ...], at.Len(n_min, n_max)]  # type: ignore[misc]
    if hint is bool:
        return Annotated[bool, pydantic.Strict()]
    if hint in (int, float):
        return Annotated[hint, pydantic.Strict(), *s.constraints()]
    if hint is str:
        if s.choices is not None:
            return Literal[s.choices]
        return Annotated[str, pydantic.Strict(), at.MaxLen(MAX_STRING_LENGTH)]
    raise TypeError(f"{owner}: unsupported parameter type {hint!r}")


@typing.dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field,))
def section(cls: S) -> S:
    """Make ``cls`` (a :class:`Section` subclass) a frozen pydantic dataclass of its spec() fields.

    A field whose type is a section may be declared with ``dataclasses.field(default_factory=...)``;
    every other field with :func:`spec`.
    """
    hints = typing.get_type_hints(cls)
    own = dict(inspect.get_annotations(cls))
    for name in list(own):
        if typing.get_origin(hints[name]) is ClassVar or hints[name] is ClassVar:
            continue
        declared = cls.__dict__.get(name)
        s = declared.metadata.get(_META) if isinstance(declared, dataclasses.Field) else None
        own[name] = _field_type(f"{cls.__name__}.{name}", hints[name], s)
    cls.__annotations__ = own
    out = pydantic.dataclasses.dataclass(frozen=True, config=_CONFIG)(cls)
    init: Callable[..., None] = out.__init__

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        try:
            init(self, *args, **kwargs)
        except pydantic.ValidationError as err:
            raise translate(err, type(self)) from None

    out.__init__ = __init__  # type: ignore[method-assign]
    return typing.cast(S, out)


# -- from pydantic's errors to one ParameterError ------------------------------------------------------
def adapter(cls: type) -> pydantic.TypeAdapter[Any]:
    """pydantic's validator of a section (accepts a nested mapping)."""
    return _adapter(cls)


@functools.cache
def _adapter(cls: type) -> pydantic.TypeAdapter[Any]:
    return pydantic.TypeAdapter(cls)


def _known(cls: type) -> str:
    return ", ".join(sorted(f.name for f in dataclasses.fields(cls)))


def _base_type(tp: Any) -> Any:
    """``float`` for ``Annotated[float, ...]``, ``tuple`` for vectors, the class for sections."""
    while typing.get_origin(tp) is Annotated:
        tp = typing.get_args(tp)[0]
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        return _base_type(next(a for a in typing.get_args(tp) if a is not type(None)))
    if origin is Literal:
        return str
    return origin if origin is not None else tp


def _item_type(tp: Any) -> Any:
    while typing.get_origin(tp) is Annotated:
        tp = typing.get_args(tp)[0]
    if typing.get_origin(tp) in (Union, types.UnionType):
        tp = next(a for a in typing.get_args(tp) if a is not type(None))
        return _item_type(tp)
    return _base_type(typing.get_args(tp)[0])


_KIND_TEXT = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def _leaf_text(kind: Any, s: Spec, error: ErrorDetails) -> str:
    """What a scalar value of ``kind`` must be, for a pydantic error on it."""
    if kind is bool:
        return "must be true or false"
    if kind is str:
        return s.range_text() if s.choices is not None else "must be a string"
    value = error["input"]
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    if error["type"].endswith("_type") and not is_number:
        return f"must be {_KIND_TEXT[kind]}; {s.range_text()}"
    if kind is int and isinstance(value, float):
        return f"must be an integer; {s.range_text()}"
    return s.range_text()


def translate(err: pydantic.ValidationError, root: type) -> AquawalkError:
    """One :class:`ParameterError` for the first problem pydantic found below ``root``.

    Names are ``section.key`` (``robot.leg.mass``; ``current.velocity[1]`` for an entry of a vector).
    """
    error = err.errors(include_url=False)[0]
    cause = (error.get("ctx") or {}).get("error")
    if isinstance(cause, AquawalkError):
        return cause  # a check() of a section: already names its field
    root_name = getattr(root, "SECTION", "")
    parts: list[str] = [root_name] if root_name else []
    cls: Any = root
    fields = {f.name: f for f in dataclasses.fields(root)}
    f: dataclasses.Field[Any] | None = None
    loc = list(error["loc"])
    for i, key in enumerate(loc):
        if isinstance(key, int):
            parts[-1] += f"[{key}]"
            continue
        name = ".".join([*parts, str(key)])
        if cls is None or str(key) not in fields:
            if cls is None:
                return ParameterError(".".join(parts), error["input"], "is not a table")
            if not parts:
                return ParameterError(
                    name, error["input"], f"unknown section (known sections: {_known(cls)})"
                )
            return ParameterError(name, error["input"], f"unknown key (known keys: {_known(cls)})")
        f = fields[str(key)]
        parts.append(str(key))
        if is_section_type(f.type) and i < len(loc) - 1:
            cls = f.type
            fields = {g.name: g for g in dataclasses.fields(cls)}
        else:
            cls, fields = None, {}
    name = ".".join(parts)
    if f is None:
        return ParameterError(name or "parameters", error["input"], "must be a table")
    if is_section_type(f.type):
        if error["type"] == "value_error":
            return ParameterError(name, error["input"], str(cause) if cause is not None else error["msg"])
        return ParameterError(name, error["input"], f"must be a [{getattr(f.type, 'SECTION', name)}] table")
    s = field_spec(f)
    kind = _base_type(f.type)
    if kind is not tuple:
        return ParameterError(name, error["input"], _leaf_text(kind, s, error))
    item = _item_type(f.type)
    if isinstance(loc[-1], int):
        return ParameterError(name, error["input"], _leaf_text(item, s, error))
    what = (
        "numbers" if item in (int, float) else f"{_KIND_TEXT[item].removeprefix('a ').removeprefix('an ')}s"
    )
    if item is bool:
        what = "true/false"
    if s.length is not None:
        return ParameterError(name, error["input"], f"must be a list of {s.length} {what}")
    if error["type"] == "too_long":
        return ParameterError(name, error["input"], f"must be a list of at most {MAX_LIST_LENGTH} {what}")
    return ParameterError(name, error["input"], f"must be a list of {what}")


def merged(base: dict[str, Any], data: Any) -> Any:
    """``data`` (a parsed TOML table) merged over ``base`` (a section's :meth:`Section.to_dict`)."""
    if not isinstance(data, Mapping):
        return data
    out = dict(base)
    for key, value in data.items():
        current = out.get(key)
        out[key] = merged(current, value) if isinstance(current, dict) else value
    return out


def validate(cls: type[T], data: Any) -> T:
    """Validate a nested mapping as a ``cls`` section; a :class:`ParameterError` if it is not valid."""
    try:
        return typing.cast(T, adapter(cls).validate_python(data))
    except pydantic.ValidationError as err:
        raise translate(err, cls) from None
