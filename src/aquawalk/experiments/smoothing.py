"""Smoothing of logged signals (shared by the run loop and the metrics)."""

from __future__ import annotations

import numpy as np


def smoothed(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` samples (edges use the samples available)."""
    if window <= 1:
        return values.copy()
    k = np.ones(window) / window
    num = np.convolve(values, k, mode="same")
    den = np.convolve(np.ones_like(values), k, mode="same")
    return np.asarray(num / den)
