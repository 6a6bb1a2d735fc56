"""Rules of the source tree that a reader relies on: short functions, state named (no hand-numbered
index tables), and only the public interfaces of MuJoCo, numba and daqp."""

from __future__ import annotations

import ast
import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "aquawalk"
MAX_FUNCTION_LINES = 100
#: libraries whose private attributes the code must not touch
LIBRARIES = ("mujoco", "numba", "daqp", "llvmlite")


def _modules() -> list[tuple[Path, ast.Module]]:
    return [(p, ast.parse(p.read_text(), str(p))) for p in sorted(SRC.rglob("*.py"))]


def test_no_function_is_longer_than_a_hundred_lines() -> None:
    long = [
        f"{p.relative_to(SRC)}:{n.lineno} {n.name} ({n.end_lineno - n.lineno + 1} lines)"
        for p, tree in _modules()
        for n in ast.walk(tree)
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
        and n.end_lineno is not None
        and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert long == []


def _int_constants(tree: ast.Module) -> set[str]:
    """Module-level names bound to integer literals (``A = 3``, ``A, B = 0, 1``)."""
    out: set[str] = set()
    for node in tree.body:
        if not isinstance(node, ast.Assign):
            continue
        for t in node.targets:
            names = t.elts if isinstance(t, ast.Tuple) else [t]
            values = node.value.elts if isinstance(node.value, ast.Tuple) else [node.value]
            if len(names) != len(values):
                continue
            for n, v in zip(names, values, strict=True):
                if isinstance(n, ast.Name) and isinstance(v, ast.Constant) and type(v.value) is int:
                    out.add(n.id)
    return out


def _index_uses(tree: ast.Module, constants: set[str]) -> list[str]:
    """Subscripts whose index is (or adds to) one of ``constants``: ``p[P_PERIOD]``, ``s[S_LIFT + i]``,
    ``p[K.P_PERIOD]``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Subscript):
            names = {n.id for n in ast.walk(node.slice) if isinstance(n, ast.Name)}
            names |= {n.attr for n in ast.walk(node.slice) if isinstance(n, ast.Attribute)}
            hit = sorted(names & constants)
            if hit:
                out.append(f"{node.lineno}: [{hit[0]}]")
    return out


def _families(constants: set[str]) -> set[str]:
    """The constants of an index table: three or more sharing a prefix (``P_PERIOD``, ``P_HEEL``,
    ``P_TOE``, ...), the shape of positions of different quantities in one array. (Two legs'
    ``LEFT, RIGHT = 0, 1`` or a stride are not a table.)"""
    by_prefix: dict[str, set[str]] = {}
    for name in constants:
        m = re.fullmatch(r"([A-Z]{1,5})_[A-Z0-9_]+", name)
        if m:
            by_prefix.setdefault(m.group(1), set()).add(name)
    return {n for group in by_prefix.values() if len(group) >= 3 for n in group}


def test_no_hand_numbered_index_tables() -> None:
    """State is named records (aquawalk.records) read by field name, never positions in an array
    named by a table of integer constants (``p[P_PERIOD]``, ``s[S_LIFT + i]``)."""
    modules = _modules()
    constants: set[str] = set()
    for _p, tree in modules:  # each module's own tables
        constants |= _families(_int_constants(tree))
    found = [f"{p.relative_to(SRC)}:{u}" for p, tree in modules for u in _index_uses(tree, constants)]
    assert found == []


def test_the_index_table_check_finds_one() -> None:
    tree = ast.parse(
        "P_PERIOD, P_HEEL, P_SIZE = 0, 1, 2\nLEFT, RIGHT = 0, 1\n"
        "def f(p, s, i):\n    return p[P_PERIOD] + s[i + P_SIZE] + s[LEFT]\n"
    )
    assert _index_uses(tree, _families(_int_constants(tree))) == ["4: [P_PERIOD]", "4: [P_SIZE]"]


def _private_uses(tree: ast.Module) -> list[str]:
    """Attribute chains rooted at one of :data:`LIBRARIES` (as imported) with a private step
    (``mujoco._structs``, ``numba.core.x._y``), and ``._address``-like reads of any object."""
    aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                root = a.name.split(".")[0]
                if root in LIBRARIES:
                    aliases[(a.asname or a.name).split(".")[0]] = root
        elif isinstance(node, ast.ImportFrom) and node.module:
            root = node.module.split(".")[0]
            if root in LIBRARIES:
                if any(part.startswith("_") for part in node.module.split(".")):
                    aliases.setdefault("<from>", root)
                    return [f"from {node.module} import ..."]
                for a in node.names:
                    if a.name.startswith("_"):
                        return [f"from {node.module} import {a.name}"]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            chain, cur = [node.attr], node.value
            while isinstance(cur, ast.Attribute):
                chain.append(cur.attr)
                cur = cur.value
            parent_is_attribute = False
            if isinstance(cur, ast.Name) and cur.id in aliases and not parent_is_attribute:
                if any(part.startswith("_") and not part.startswith("__") for part in chain):
                    out.append(".".join([cur.id, *reversed(chain)]))
            if node.attr in ("_address", "_cache_file", "_source_stamp", "_cache"):
                out.append(node.attr)
    return out


def test_no_private_attribute_of_mujoco_numba_or_daqp() -> None:
    found = [f"{p.relative_to(SRC)}: {u}" for p, tree in _modules() for u in _private_uses(tree)]
    assert found == []


def test_the_private_attribute_check_finds_one() -> None:
    assert _private_uses(ast.parse("import mujoco\nx = m._address\n")) == ["_address"]
    assert "mujoco._structs.MjData" in _private_uses(ast.parse("import mujoco\nmujoco._structs.MjData\n"))
    assert _private_uses(ast.parse("from numba.core import _helperlib\n")) == [
        "from numba.core import _helperlib"
    ]
    assert _private_uses(ast.parse("import numba\nnumba.config.CACHE_DIR\n")) == []
