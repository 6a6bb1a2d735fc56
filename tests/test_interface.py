"""The controller/plant seam: the layout table, Readings, and the package's import structure."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

import aquawalk
from aquawalk.interface import ACTUATOR_NAMES, COMMAND_LAYOUT, LAYOUTS, READINGS_LAYOUT, Readings
from aquawalk.interface.layout import Field, Layout, vector

PACKAGE_DIR = Path(aquawalk.__file__).parent


def _imports() -> dict[str, set[str]]:
    """Module -> the aquawalk modules it imports (anywhere in the file: top level, functions,
    TYPE_CHECKING blocks)."""
    modules: dict[str, Path] = {}
    for path in PACKAGE_DIR.rglob("*.py"):
        rel = path.relative_to(PACKAGE_DIR.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        package = name if is_pkg else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names if a.name.startswith("aquawalk"))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - node.level + 1]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                if not mod.startswith("aquawalk"):
                    continue
                for a in node.names:  # ``from . import x`` may name a module
                    if f"{mod}.{a.name}" in modules:
                        targets.add(f"{mod}.{a.name}")
                        break
                else:
                    targets.add(mod)
        graph[name] = {t for t in targets if t in modules and t != name}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles_between_modules() -> None:
    graph = _imports()
    assert "aquawalk.sweep.cases" in graph and "aquawalk.cli.demo" in graph  # the scan found them
    assert _cycles(graph) == []


def test_controller_and_plant_meet_only_at_the_seam() -> None:
    graph = _imports()

    def deps(prefix: str) -> set[str]:
        return set().union(*(t for m, t in graph.items() if m == prefix or m.startswith(prefix + ".")))

    control, sim, interface = deps("aquawalk.control"), deps("aquawalk.sim"), deps("aquawalk.interface")
    assert "aquawalk.interface" in control and "aquawalk.interface" in sim
    # the controller builds its own model of the robot from its believed parameters (the MJCF
    # compiler and the fluid terms of Eq 15); it never imports the simulator, its log or sensors
    model = {"aquawalk.sim.model", "aquawalk.sim.hydrodynamics"}
    assert not any(t.startswith("aquawalk.sim") and t not in model for t in control)
    assert not any(t.startswith("aquawalk.control") for t in sim)
    # the seam itself depends on nothing else of aquawalk
    assert all(t.startswith("aquawalk.interface") for t in interface)
    # the bridge (protocol and client library) speaks the seam, not the controller or the twin
    bridge = deps("aquawalk.bridge")
    assert "aquawalk.interface" in bridge
    assert all(t.split(".")[1] in ("interface", "bridge", "errors") for t in bridge), bridge


def test_layout_table_describes_readings() -> None:
    r = Readings.empty()
    assert READINGS_LAYOUT.names == (
        "t",
        "imu_accel",
        "imu_velocity",
        "joint_position",
        "joint_velocity",
        "contacts",
        "fluid_velocity",
        "upstream_time",
        "upstream_velocity",
        "pitch",
        "pitch_rate",
        "ankle_angle",
        "ankle_velocity",
        "foot_force",
    )
    for f in READINGS_LAYOUT:
        value = getattr(r, f.name)
        assert np.shape(value) == f.shape
        assert len(f.elements) == len(f.units) == len(f.low) == len(f.high) == f.size
        if f.dtype == "u1":
            assert value.dtype == np.bool_
    assert READINGS_LAYOUT["joint_position"].elements == ACTUATOR_NAMES
    assert READINGS_LAYOUT["joint_position"].units == ("rad", "rad", "m", "m")
    assert READINGS_LAYOUT["joint_position"].high[0] == pytest.approx(math.pi)
    assert set(LAYOUTS) == {"readings", "command"}
    valve, ankle, thrust = COMMAND_LAYOUT.fields
    assert valve.shape == (4,) and valve.low == (-1.0,) * 4 and valve.high == (1.0,) * 4
    # the free mount's ankles: the same valve law, after the four valves
    assert ankle.shape == (2,) and ankle.low == (-1.0,) * 2 and ankle.high == (1.0,) * 2
    assert thrust.units == ("N",) * thrust.size


def test_readings_keyword_positional_copy_and_repr() -> None:
    values = {f.name: f.empty() for f in READINGS_LAYOUT}
    values["t"] = 1.5
    values["joint_position"] = np.array([0.1, -0.1, 0.4, 0.41])
    r = Readings(**values)
    assert r.t == 1.5
    np.testing.assert_array_equal(r.leg_angle, [0.1, -0.1])
    np.testing.assert_array_equal(r.leg_length, [0.4, 0.41])
    c = r.copy()
    assert c.joint_position is not r.joint_position
    np.testing.assert_array_equal(c.joint_position, r.joint_position)
    assert "joint_position=array([ 0.1 , -0.1 ,  0.4 ,  0.41])" in repr(r)
    assert Readings(*values.values()).t == 1.5
    with pytest.raises(TypeError, match="missing field 'contacts'"):
        Readings(**{k: v for k, v in values.items() if k != "contacts"})
    with pytest.raises(TypeError, match="unknown field"):
        Readings(**values, yaw=0.0)


def test_readings_are_one_record_their_arrays_views_of_it() -> None:
    """A field read is a view of the record (a kernel's write is seen), a copy is detached, and
    two messages compare by their bytes."""
    r = Readings.empty()
    r.record[0]["t"] = 2.0
    r.record[0]["imu_accel"][2] = 9.81
    accel = r.imu_accel
    assert r.t == 2.0 and accel[2] == 9.81
    r.record[0]["imu_accel"][0] = 1.5
    assert accel[0] == 1.5  # a view of the record
    c = r.copy()
    assert c == r
    r.record[0]["contacts"][1, 0] = 1
    assert c != r and r.contacts.dtype == np.bool_ and bool(r.contacts[1, 0])
    c.copy_from(r)
    assert c == r and c.record is not r.record
    assert READINGS_LAYOUT.dtype == r.record.dtype


def test_a_field_added_to_a_table_reaches_its_layout() -> None:
    """Adding a sensor is one row: the layout (and so the protocol) picks it up."""

    class More(Readings):
        __slots__ = ()
        yaw = vector(1, "rad", -math.pi, math.pi, "trunk yaw")

    lay = Layout("more", [*READINGS_LAYOUT, More.__dict__["yaw"]])
    assert lay.names[-1] == "yaw" and lay["yaw"].elements == ("yaw[0]",)
    assert [e.element for e in lay.elements()][-1] == "yaw[0]"
    assert sum(f.size for f in lay) == sum(f.size for f in READINGS_LAYOUT) + 1


def test_field_rows_are_checked() -> None:
    with pytest.raises(ValueError, match="low must be below"):
        Field((2,), "f8", "m", (0.0, 1.0), (1.0, 1.0), "bad")
    with pytest.raises(ValueError, match="element names"):
        Field((2,), "f8", "m", 0.0, 1.0, "bad", elements=("a",))
    with pytest.raises(ValueError, match="wire type"):
        Field((), "f4", "m", 0.0, 1.0, "bad")
