"""The run log written a block at a time is the file the whole log gives, byte for byte."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from aquawalk.experiments import runner
from aquawalk.experiments.runner import LOG_COLUMNS, RunLog


@pytest.mark.parametrize("n_rows", [0, 1, 2500])
def test_block_writers_give_the_whole_logs_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, n_rows: int
) -> None:
    monkeypatch.setattr(runner, "LOG_BLOCK_ROWS", 1000)  # three blocks, the last one partial
    monkeypatch.setattr(runner, "CSV_BLOCK_ROWS", 700)  # four for the CSV
    rng = np.random.default_rng(3)
    data = rng.normal(size=(n_rows, len(LOG_COLUMNS))) * 10.0 ** rng.integers(-6, 6, size=(n_rows, 1))
    data[::7, 5] = np.nan
    if n_rows > 10:  # the values a hand-written formatter could get wrong
        data[3, :] = np.nan
        data[4, 0], data[4, 1], data[4, 2], data[4, 3] = np.inf, -np.inf, -0.0, 1e300
    log = RunLog(LOG_COLUMNS, data)
    whole = tmp_path / "whole.csv"
    log.to_frame().to_csv(whole, index=False, float_format="%.7g")
    assert log.to_csv(tmp_path / "log.csv").read_bytes() == whole.read_bytes()
    back = pd.read_parquet(log.to_parquet(tmp_path / "log.parquet"))
    pd.testing.assert_frame_equal(back, log.to_frame())
    assert not list(tmp_path.glob("*.tmp"))
