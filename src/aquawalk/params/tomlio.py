"""TOML in and out: bounded reading of parameter and sweep files, the commented TOML writer.

Reading refuses, with a :class:`~aquawalk.errors.DataError` naming the file, anything that is
not a regular file (a folder, ``/dev/zero``, a FIFO), a file over :data:`MAX_TOML_BYTES`, text
that is not UTF-8 (a UTF-8 byte-order mark is accepted), arrays or inline tables nested deeper
than :data:`MAX_TOML_DEPTH` (checked before parsing), and invalid TOML. Writing uses tomlkit.
"""

from __future__ import annotations

import dataclasses
import os
import stat
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import DataError
from .base import Section, field_spec, is_section_type

if TYPE_CHECKING:
    from tomlkit.items import Table

#: Largest parameter or sweep file read, bytes (the full default parameter file is about 15 KB).
MAX_TOML_BYTES = 1 << 20
#: Deepest nesting of arrays and inline tables in a TOML value (the parameters need 2).
MAX_TOML_DEPTH = 32


def read_toml(path: str | Path, kind: str) -> dict[str, Any]:
    """Parse the TOML file ``path``; ``kind`` ("parameter file", "sweep file") names it in errors.

    Every failure (missing, not a regular file, too large, not UTF-8, nested too deeply, not TOML)
    is a :class:`DataError` naming the file.
    """
    p = Path(path)
    try:
        info = os.stat(p)  # before opening: opening a FIFO would wait for a writer
    except OSError as err:
        raise DataError(str(p), f"cannot read {kind} ({err.strerror})") from err
    if not stat.S_ISREG(info.st_mode):
        what = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise DataError(str(p), f"cannot read {kind}: {what} (a {kind} is a TOML text file)")
    if info.st_size > MAX_TOML_BYTES:
        raise DataError(str(p), f"{kind} too large ({info.st_size} bytes; at most {MAX_TOML_BYTES})")
    try:
        with open(p, "rb") as fh:
            data = fh.read(MAX_TOML_BYTES + 1)
    except OSError as err:
        raise DataError(str(p), f"cannot read {kind} ({err.strerror})") from err
    if len(data) > MAX_TOML_BYTES:
        raise DataError(str(p), f"{kind} too large (more than {MAX_TOML_BYTES} bytes)")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise DataError(str(p), f"not a UTF-8 text file (a {kind} is TOML text)") from err
    return parse_toml(text, str(p))


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """Parse TOML ``text`` (from ``source``, named in errors) after bounding its nesting depth."""
    depth, line = nesting_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise DataError(
            source, f"line {line}: arrays or inline tables nested {depth} deep (at most {MAX_TOML_DEPTH})"
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise DataError(source, f"invalid TOML: {err}") from err
    except RecursionError as err:  # belt and braces: nesting_depth() bounds this already
        raise DataError(source, "invalid TOML: nested too deeply") from err


def nesting_depth(text: str) -> tuple[int, int]:
    """The deepest nesting of ``[`` and ``{`` in ``text`` outside strings and comments, and its line.

    Table headers count one (``[a]``) or two (``[[a]]``). An over-estimate is harmless: only
    the bound matters, the parser checks the syntax.
    """
    depth = best = 0
    best_line = line = 1
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
        elif c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif c in "\"'":
            quote = text[i : i + 3] if text[i : i + 3] in ('"""', "'''") else c
            j = i + len(quote)
            while j < n and not text.startswith(quote, j):
                if text[j] == "\\" and c == '"':
                    j += 1
                elif text[j] == "\n":
                    if len(quote) == 1:
                        break  # an unterminated string: leave it to the parser
                    line += 1
                j += 1
            i = j + len(quote)
            continue
        elif c in "[{":
            depth += 1
            if depth > best:
                best, best_line = depth, line
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return best, best_line


# -- writing ----------------------------------------------------------------------------------------
def _comment(f: dataclasses.Field[Any]) -> str:
    s = field_spec(f)
    text = f"{s.unit}; {s.doc}" if s.unit else s.doc
    bounded = s.choices is not None or s.low is not None or s.high is not None
    return f"{text}; {s.range_text().removeprefix('must be ')}" if bounded else text


def section_table(section: Section) -> Table:
    """``section`` as a tomlkit table: one commented key per field, nested sections as sub-tables."""
    import tomlkit  # only for writing: not imported by every command

    table = tomlkit.table()
    nested: list[tuple[str, Section]] = []
    for f in dataclasses.fields(section):  # type: ignore[arg-type]
        value = getattr(section, f.name)
        if isinstance(value, Section):
            nested.append((f.name, value))
            continue
        item = tomlkit.item(list(value) if isinstance(value, tuple) else value)
        item.comment(_comment(f))
        table.add(f.name, item)
    for name, sub in nested:
        table.add(tomlkit.nl())
        table.add(name, section_table(sub))
    return table


def to_toml(root: Section, header: str) -> str:
    """A document of ``root``'s sections (its fields must all be sections) under a ``header`` comment."""
    import tomlkit

    doc = tomlkit.document()
    for text in header.splitlines():
        doc.add(tomlkit.comment(text))
    for f in dataclasses.fields(root):  # type: ignore[arg-type]
        if not is_section_type(f.type):
            raise TypeError(f"{f.name}: only sections can be written as TOML tables")
        doc.add(tomlkit.nl())
        doc.add(f.name, section_table(getattr(root, f.name)))
    return tomlkit.dumps(doc)
