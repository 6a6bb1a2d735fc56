"""Figures are made without pyplot: importing aquawalk never changes the user's backend."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aquawalk.errors import ParameterError
from aquawalk.figures import check_format, new_figure, save_figure, support_band

_CHECK = """
import importlib, pkgutil, sys
import matplotlib
matplotlib.use("svg")
import aquawalk
for m in pkgutil.walk_packages(aquawalk.__path__, "aquawalk."):
    if m.name.endswith("__main__"):
        continue
    importlib.import_module(m.name)
from aquawalk.analysis import plot_analysis
from aquawalk.params import Params
fig = plot_analysis(Params())
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, type(fig).__name__)
"""


def test_importing_everything_and_plotting_keeps_the_backend() -> None:
    out = subprocess.run([sys.executable, "-c", _CHECK], capture_output=True, text=True, check=True)
    backend, pyplot_loaded, kind = out.stdout.split()
    assert backend == "svg"
    assert pyplot_loaded == "False"
    assert kind == "Figure"


@pytest.mark.parametrize("fmt, magic", [("png", b"\x89PNG"), ("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_save_figure_writes_the_format_asked_for(tmp_path: Path, fmt: str, magic: bytes) -> None:
    fig = new_figure(4, 3)
    ax = fig.subplots()
    t = np.linspace(0, 1, 11)
    support_band(ax, t, t - 0.1, t + 0.1)
    path = save_figure(fig, tmp_path / "f", fmt)
    assert path == tmp_path / f"f.{fmt}"
    assert path.read_bytes().startswith(magic)


def test_unknown_figure_format_is_refused_by_name() -> None:
    with pytest.raises(ParameterError, match="--figure-format"):
        check_format("jpeg")
