"""Writing results: atomic files, JSON without NaN, named columns to CSV.

Every file is written to a temporary name in the same folder and renamed, so that an interrupted
write never leaves a partial file where a complete one is expected.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike


def _write_atomic(path: str | Path, write: Callable[[IO[Any]], object], binary: bool = False) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8") as fh:
            write(fh)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` (UTF-8) through a temporary file: never a partial file."""
    return _write_atomic(path, lambda fh: fh.write(text))


def write_figure(fig: Any, path: str | Path, *, dpi: float | None = None, **savefig: Any) -> Path:
    """Save the matplotlib ``fig`` to ``path`` atomically, in the format of ``path``'s suffix
    (``.png``, ``.svg``, ``.pdf``). The figure is not closed: it belongs to the caller."""
    target = Path(path)
    fmt = target.suffix.lstrip(".").lower() or "png"
    kwargs: dict[str, Any] = dict(savefig)
    if dpi is not None:
        kwargs["dpi"] = dpi
    return _write_atomic(target, lambda fh: fig.savefig(fh, format=fmt, **kwargs), binary=True)


def jsonable(obj: Any) -> Any:
    """Plain JSON types; non-finite floats become null (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj: Any) -> str:
    return json.dumps(jsonable(obj), indent=2, allow_nan=False)


def write_json(path: str | Path, obj: Any) -> Path:
    return write_text_atomic(path, dumps(obj) + "\n")


def write_columns_csv(path: str | Path, names: Sequence[str], columns: Sequence[ArrayLike]) -> Path:
    """Write equal-length ``columns`` under the header ``names`` (``%.9g``) to ``path``.

    The one writer behind every ``to_csv`` of a result of named arrays.
    """
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    return _write_atomic(
        path, lambda fh: np.savetxt(fh, data, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
    )
