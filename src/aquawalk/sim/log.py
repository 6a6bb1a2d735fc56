"""The simulator's own log: named columns, one row per logged physics step (SI units)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..files import write_frame_csv, write_frame_parquet
from ..interface import ACTUATOR_NAMES

FloatArray = NDArray[np.float64]

#: Columns of :class:`SimLog`, in order.
LOG_COLUMNS: tuple[str, ...] = (
    "t",
    "x",
    "z",
    "xd",
    "zd",
    *ACTUATOR_NAMES,
    *(f"{n}d" for n in ACTUATOR_NAMES),
    *(f"force_{n}" for n in ACTUATOR_NAMES),
    "touch_1_heel",
    "touch_1_toe",
    "touch_2_heel",
    "touch_2_toe",
    *(f"valve_{n}" for n in ACTUATOR_NAMES),
    *(f"spool_{n}" for n in ACTUATOR_NAMES),
    "current_x",
    "current_y",
    "current_z",
    "sensed_fluid_x",
    "sensed_fluid_y",
    "sensed_fluid_z",
    "trunk_fluid_force_x",
    "trunk_fluid_force_z",
)


class SimLog:
    """Named columns (:data:`LOG_COLUMNS`), preallocated, grown in chunks only if it fills up."""

    def __init__(self, capacity: int, columns: tuple[str, ...] = LOG_COLUMNS) -> None:
        self.columns = columns
        self.index = {name: i for i, name in enumerate(columns)}
        self._data: FloatArray = np.full((max(int(capacity), 1), len(columns)), np.nan)
        self.n = 0

    def clear(self) -> None:
        self.n = 0

    def next_row(self) -> FloatArray:
        if self.n >= self._data.shape[0]:
            grown = np.full((2 * self._data.shape[0], self._data.shape[1]), np.nan)
            grown[: self.n] = self._data[: self.n]
            self._data = grown
        row: FloatArray = self._data[self.n]
        self.n += 1
        return row

    @property
    def data(self) -> FloatArray:
        """The filled rows, shape (n, n_columns) (a view)."""
        return self._data[: self.n]

    def __getitem__(self, name: str) -> FloatArray:
        try:
            return self._data[: self.n, self.index[name]]
        except KeyError:
            raise KeyError(f"no log column {name!r} (columns: {', '.join(self.columns)})") from None

    def __len__(self) -> int:
        return self.n

    def to_frame(self) -> Any:
        import pandas as pd

        return pd.DataFrame(self.data.copy(), columns=list(self.columns))

    def to_csv(self, path: str | Path) -> Path:
        return write_frame_csv(path, self.to_frame())

    def to_parquet(self, path: str | Path) -> Path:
        return write_frame_parquet(path, self.to_frame())
