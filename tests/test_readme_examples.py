"""The Python examples of the README and docs/python.md run as written in an empty folder."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[1]
PAGES = ("README.md", "docs/python.md")
BLOCKS = [
    (page, block)
    for page in PAGES
    for block in re.findall(r"```python\n(.*?)```", (ROOT / page).read_text(encoding="utf-8"), re.S)
]


def test_readme_has_the_flat_api_example() -> None:
    readme = [b for page, b in BLOCKS if page == "README.md"]
    assert any("aquawalk.walk(" in b and ".save(" in b and ".log" in b for b in readme)


@pytest.mark.parametrize("k", range(len(BLOCKS)), ids=[f"{p}-{i}" for i, (p, _) in enumerate(BLOCKS)])
def test_block_runs_in_an_empty_folder(k: int, tmp_path: Path) -> None:
    _page, block = BLOCKS[k]
    if "examples/" in block:
        (tmp_path / "examples").symlink_to(ROOT / "examples")
    proc = subprocess.run(
        [sys.executable, "-c", block],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stderr == ""  # no library warning either
    if "run_walk" in block:
        assert (tmp_path / "walk_log.csv").is_file()
        assert (tmp_path / "fig20.png").read_bytes().startswith(b"\x89PNG")
        assert "fell: False" in proc.stdout
    if "aquawalk.walk(" in block and "robot=" not in block:
        assert "fell: False" in proc.stdout
        assert (tmp_path / "walk" / "summary.json").is_file()
        assert (tmp_path / "walk" / "fig20_com_uzmp_feet.png").read_bytes().startswith(b"\x89PNG")
    if 'robot="quadruped"' in block:  # the four-legged example: it walks and saves its pushes
        assert "fell: False" in proc.stdout
        assert (tmp_path / "side_pushes" / "summary.json").is_file()
        assert (tmp_path / "side_pushes" / "log.mcap").is_file()
        assert (tmp_path / "side_pushes" / "top_view.png").read_bytes().startswith(b"\x89PNG")
