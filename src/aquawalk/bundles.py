"""Bundles: everything one kernel works on, as one named, typed argument.

A kernel (:mod:`aquawalk.compiled`) that reads a dozen arrays (MuJoCo's buffers, the records of
:mod:`aquawalk.records`) takes them as one *bundle*: a numba ``StructRef`` whose fields are
named and typed (numba checks each field by name when the bundle is built and when the kernel
is compiled for it). Crossing into machine code then costs one argument's conversion, about
1 us, where a dozen separate arrays cost about 3 us. The kernel reads ``bundle.field``; the
same source run as plain Python (``fn.py_func``, ``[control] compiled = false``,
``NUMBA_DISABLE_JIT=1``) gets a :class:`types.SimpleNamespace` with the same fields. A
bundle's arrays are references, not copies: views of ``mjData`` stay views.

:class:`BundleKind` declares a kind of bundle by its field names; :meth:`BundleKind.make`
builds one from a mapping that must name exactly those fields.
"""

from __future__ import annotations

import hashlib
import sys
import types as pytypes
from collections.abc import Mapping
from typing import Any

from .compiled import jit_disabled


def _factory_template(*values: Any) -> Any:
    """Builds a bundle in machine code (copied per kind, with ``_PROXY`` its numba class)."""
    return _PROXY(*values)  # type: ignore[name-defined]  # noqa: F821


class BundleKind:
    """A kind of bundle: its ``name`` (a valid identifier, unique in ``module``) and its fields.

    The numba types are made at the first compiled :meth:`make` (numba is imported then) and
    set as attributes of ``module`` (``<name>Type``, ``<name>``), so that numba's on-disk cache
    of a kernel taking this bundle finds them again in a later process.
    """

    def __init__(self, name: str, fields: tuple[str, ...], module: str) -> None:
        if (
            not name.isidentifier()
            or len(set(fields)) != len(fields)
            or not all(f.isidentifier() for f in fields)
        ):
            raise ValueError(f"bundle {name!r}: a valid name and unique identifier fields are needed")
        self.name = name
        self.fields = fields
        self.module = module
        self._proxy: Any = None
        self._factory: Any = None

    def _numba_factory(self) -> Any:
        """A compiled function building this kind's bundle, cached on disk like a kernel (numba's
        own constructor of a ``StructRef`` is compiled anew in every process: about a second for a
        bundle of fifty fields)."""
        if self._factory is None:
            import numba

            proxy = self._numba_proxy()
            digest = hashlib.sha256(repr((self.name, self.fields)).encode()).hexdigest()[:12]
            fn = pytypes.FunctionType(
                _factory_template.__code__, {"_PROXY": proxy}, f"new_{self.name}_{digest}"
            )
            fn.__qualname__ = fn.__name__
            fn.__module__ = __name__
            self._factory = numba.njit(cache=True)(fn)
        return self._factory

    def _numba_proxy(self) -> Any:
        if self._proxy is None:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                from numba.core import types
                from numba.experimental import structref as _structref

                structref: Any = _structref

                def preprocess_fields(self: Any, fields: Any) -> Any:
                    unliteral: Any = types.unliteral
                    return tuple((n, unliteral(t)) for n, t in fields)

                mod = sys.modules[self.module]
                struct = type(
                    f"{self.name}Type", (types.StructRef,), {"preprocess_fields": preprocess_fields}
                )
                struct.__module__ = self.module
                struct = structref.register(struct)
                proxy = type(self.name, (structref.StructRefProxy,), {"__module__": self.module})
                structref.define_proxy(proxy, struct, list(self.fields))
                setattr(mod, struct.__name__, struct)
                setattr(mod, proxy.__name__, proxy)
                self._proxy = proxy
        return self._proxy

    def make(self, values: Mapping[str, Any], compiled: bool = True) -> Any:
        """A bundle of ``values`` (exactly the kind's fields): a numba ``StructRef`` when
        ``compiled`` (and numba's JIT is on), else a ``SimpleNamespace`` for the Python source."""
        missing = [f for f in self.fields if f not in values]
        extra = [k for k in values if k not in self.fields]
        if missing or extra:
            raise TypeError(f"bundle {self.name}: missing {missing}, unknown {extra}")
        if not compiled or jit_disabled():
            return pytypes.SimpleNamespace(**{f: values[f] for f in self.fields})
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numba's notes never reach the user's stderr
            return self._numba_factory()(*(values[f] for f in self.fields))


__all__ = ["BundleKind"]
