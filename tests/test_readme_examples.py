"""The README's Python examples run as written in an empty folder."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(encoding="utf-8"), re.S)


def test_readme_has_the_walk_example() -> None:
    assert any("run_walk" in b and "pd.read_csv" in b for b in BLOCKS)


@pytest.mark.parametrize("k", range(len(BLOCKS)))
def test_readme_block_runs_in_an_empty_folder(k: int, tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", BLOCKS[k]],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stderr == ""  # no library warning either
    if "run_walk" in BLOCKS[k]:
        assert (tmp_path / "walk_log.csv").is_file()
        assert (tmp_path / "fig20.png").read_bytes().startswith(b"\x89PNG")
        assert "fell: False" in proc.stdout
