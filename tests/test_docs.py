"""The README and the docs: their numbers come from the files that measured them; the API
reference builds from the docstrings; the help names what the commands write."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_is_short_and_links_what_left_it() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) < 200
    for page in ("cli", "parameters", "python", "results", "sweeps", "benchmarks"):
        assert f"(docs/{page}.md)" in text
        assert (ROOT / "docs" / f"{page}.md").is_file()
    image = re.search(r"!\[[^]]*\]\((docs/[^)]+\.png)\)", text)
    assert image is not None
    png = ROOT / image.group(1)
    assert png.read_bytes().startswith(b"\x89PNG") and png.stat().st_size < 200_000


def test_the_numbers_agree_with_their_sources() -> None:
    numbers = _tool("render_numbers")
    assert numbers.stale() == []
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "<!-- numbers:begin results -->" in readme


def test_a_number_changed_by_hand_is_caught(tmp_path: Path) -> None:
    numbers = _tool("render_numbers")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    sources = numbers.Sources()
    steps = sources.demo["walk"]["steps_taken"]
    edited = tmp_path / "README.md"
    edited.write_text(readme.replace(f"{steps} steps", f"{steps + 1} steps", 1), encoding="utf-8")
    assert edited.read_text(encoding="utf-8") != readme
    assert [s.split(": ")[-1] for s in _stale_in(numbers, edited, sources)] == ["results"]


def _stale_in(numbers: ModuleType, path: Path, sources: object) -> list[str]:
    text = path.read_text(encoding="utf-8")
    fresh = numbers.render(text, sources)
    old = {m.group("name"): m.group("body") for m in numbers.BLOCK.finditer(text)}
    new = {m.group("name"): m.group("body") for m in numbers.BLOCK.finditer(fresh)}
    return [f"{path.name}: {n}" for n in old if old[n] != new[n]]


def test_the_api_reference_builds_with_the_docstrings(tmp_path: Path) -> None:
    pytest.importorskip("pdoc")
    import aquawalk.api

    apidocs = _tool("apidocs")
    page = apidocs.build(tmp_path / "api")
    html = page.read_text(encoding="utf-8")
    for name in ("walk", "recover", "sweep"):
        doc = getattr(aquawalk.api, name).__doc__
        assert f'id="{name}"' in html
        assert doc.splitlines()[0].split(",")[0] in html  # the docstring's first line is on the page
    for name in ("Walk.summary", "Walk.log", "Walk.figures", "Walk.save", "Sweep.log"):
        assert f'id="{name}"' in html
    assert (tmp_path / "api" / "index.html").is_file()
    assert (tmp_path / "api" / "aquawalk" / "sweep.html").is_file()


@pytest.mark.parametrize("command", ["walk", "recover"])
def test_the_help_names_the_video_the_command_writes(command: str) -> None:
    from aquawalk.cli.experiments import VIDEO_NAMES

    out = subprocess.run(
        [sys.executable, "-m", "aquawalk", command, "--help"], capture_output=True, text=True, check=True
    ).stdout
    assert f"DIR/{VIDEO_NAMES[command]}" in " ".join(out.split())
    assert "video.mp4" not in out
    source = (ROOT / "src" / "aquawalk" / "cli" / "demo_experiments.py").read_text(encoding="utf-8")
    assert f'out / "{VIDEO_NAMES[command]}"' in source  # the demo's name for the same video
