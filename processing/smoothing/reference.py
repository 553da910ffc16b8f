"""Straightforward per-channel implementations of the thesis's filters, as section 3.3 describes them.

One channel at a time, one scipy call each, and DES as a Python loop over frames of eq. 2.3. They are the
definition the vectorised filters are tested against and the baseline ``bench/bench_smoothing.py`` measures;
nothing else should call them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import splev, splrep
from scipy.signal import savgol_filter

__all__ = ["bspline_loop", "des_loop", "one_euro_loop", "savgol_loop"]


def bspline_loop(x: np.ndarray, *, s: float) -> np.ndarray:
    """B-spline of each column of ``x`` (T, C) with splrep/splev, frame indices as abscissae."""
    frames = np.arange(x.shape[0], dtype=np.float64)
    columns = []
    for c in range(x.shape[1]):
        tck = splrep(frames, x[:, c], s=s)
        columns.append(splev(frames, tck))
    return np.stack(columns, axis=1)


def savgol_loop(x: np.ndarray, *, window_length: int, polyorder: int) -> np.ndarray:
    """Savitzky-Golay filter of each column of ``x`` (T, C), one ``savgol_filter`` call per channel."""
    columns = [savgol_filter(x[:, c], window_length, polyorder) for c in range(x.shape[1])]
    return np.stack(columns, axis=1)


def des_loop(x: np.ndarray, *, alpha: float, beta: float, horizon: float = 0.0) -> np.ndarray:
    """Eq. 2.3 and 2.4 literally, frame by frame and channel by channel, with ``a_0 = x_0`` and ``b_0 = 0``."""
    n_frames, n_channels = x.shape
    out = np.empty((n_frames, n_channels))
    for c in range(n_channels):
        level, trend = float(x[0, c]), 0.0
        out[0, c] = level
        for t in range(1, n_frames):
            previous = level
            level = alpha * float(x[t, c]) + (1.0 - alpha) * (level + trend)
            trend = beta * (level - previous) + (1.0 - beta) * trend
            out[t, c] = level + horizon * trend  # F_{t+h} of eq. 2.4
    return out


def one_euro_loop(x: np.ndarray, *, fps: float, min_cutoff: float, beta: float, d_cutoff: float) -> np.ndarray:
    """The One Euro filter as Casiez et al.'s reference code runs it: one sample of one channel at a time."""
    def factor(cutoff: float) -> float:
        tau = 1.0 / (2.0 * math.pi * cutoff)
        return 1.0 / (1.0 + tau * fps)

    n_frames, n_channels = x.shape
    out = np.empty((n_frames, n_channels))
    for c in range(n_channels):
        x_hat = float(x[0, c])
        dx_hat = 0.0
        out[0, c] = x_hat
        for t in range(1, n_frames):
            value = float(x[t, c])
            # the speed from the previous filtered value, as the reference code computes it since 2023
            dx_hat = dx_hat + factor(d_cutoff) * ((value - x_hat) * fps - dx_hat)
            x_hat = x_hat + factor(min_cutoff + beta * abs(dx_hat)) * (value - x_hat)
            out[t, c] = x_hat
    return out
