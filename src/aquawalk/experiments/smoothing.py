"""Smoothing of logged signals (shared by the run loop and the metrics)."""

from __future__ import annotations

import numpy as np


def smoothed(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` samples (edges use the samples available)."""
    if window <= 1:
        return values.copy()
    k = np.ones(window) / window
    # the centre of the full convolution, as long as ``values`` (NumPy's "same" for a window no
    # longer than the values, and still their length for a longer one)
    start, n = (window - 1) // 2, len(values)
    num = np.convolve(values, k, mode="full")[start : start + n]
    den = np.convolve(np.ones_like(values), k, mode="full")[start : start + n]
    return np.asarray(num / den)
