"""Filters beyond the thesis on channels of shape (T, C): One Euro, zero-phase Butterworth, Gaussian."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import butter, sosfiltfilt

from processing.smoothing.registry import Method, Param, register

__all__ = ["butterworth", "butterworth_padlen", "gaussian", "one_euro"]


def _smoothing_factor(cutoff: np.ndarray | float, fps: float) -> np.ndarray | float:
    # Smoothing factor of a first-order low-pass at `cutoff` Hz sampled at `fps` (Casiez 2012, eq. 4).
    tau = 1.0 / (2.0 * np.pi * cutoff)
    return 1.0 / (1.0 + tau * fps)


def one_euro(x: np.ndarray, fps: float, *, min_cutoff: float, beta: float, d_cutoff: float) -> np.ndarray:
    """One Euro filter (Casiez, Roussel and Vogel 2012), causal, all channels at once.

    Parameters
    ----------
    x : ndarray, shape (T, C)
    fps : float
        Sampling rate; cutoffs are in Hz.
    min_cutoff : float
        Cutoff (Hz) when the channel is still: lower removes more jitter at rest.
    beta : float
        Speed coefficient: the cutoff grows by ``beta * |dx/dt|`` (channel units per second), reducing lag in
        fast motion.
    d_cutoff : float
        Cutoff (Hz) of the low-pass on the derivative.

    Returns
    -------
    ndarray, shape (T, C)

    Notes
    -----
    As in the authors' reference implementation (github.com/casiez/OneEuroFilter, since its 2023 fix), the
    speed is the new sample minus the previous *filtered* value, times fps, low-passed at ``d_cutoff`` from
    ``dx_hat_0 = 0``; ``x_hat_0 = x_0``. The speed then depends on the previous output, so both low-passes run in
    one loop over T, every step on all C channels.
    """
    ad = _smoothing_factor(d_cutoff, fps)
    out = np.empty_like(x)
    out[0] = x[0]
    dx_hat = np.zeros_like(x[0])
    for t in range(1, x.shape[0]):
        step = x[t] - out[t - 1]
        dx_hat += ad * (step * fps - dx_hat)
        out[t] = out[t - 1] + _smoothing_factor(min_cutoff + beta * np.abs(dx_hat), fps) * step
    return out


def butterworth_padlen(order: int) -> int:
    """Frames ``sosfiltfilt`` pads each end with for a Butterworth of ``order``; the clip must be longer."""
    n_sections = (order + 1) // 2
    # scipy's default: 3 * (2 * len(sos) + 1 - trailing zero coefficients); an odd order has one first-order
    # section whose b2 and a2 are zero.
    return 3 * (2 * n_sections + 1 - (order % 2))


def butterworth(x: np.ndarray, fps: float, *, cutoff: float, order: int) -> np.ndarray:
    """Zero-phase Butterworth low-pass (``butter`` + ``sosfiltfilt`` with odd padding), all channels at once.

    Parameters
    ----------
    x : ndarray, shape (T, C)
    fps : float
        Sampling rate.
    cutoff : float
        -3 dB frequency of one pass in Hz, below fps / 2 (forward-backward squares the gain, so the -6 dB
        point of the result lies at ``cutoff``).
    order : int
        Filter order of one pass (the forward-backward result has twice the roll-off).

    Returns
    -------
    ndarray, shape (T, C)
    """
    sos = butter(order, cutoff, btype="low", fs=fps, output="sos")
    return sosfiltfilt(sos, x, axis=0, padtype="odd", padlen=butterworth_padlen(order))


def gaussian(x: np.ndarray, fps: float, *, sigma: float) -> np.ndarray:
    """Gaussian smoothing along frames (``scipy.ndimage.gaussian_filter1d``, ``axis=0``, edges ``"nearest"``).

    Parameters
    ----------
    x : ndarray, shape (T, C)
    fps : float
        Unused (sigma given in frames; seconds are converted by the registry).
    sigma : float
        Standard deviation of the kernel in frames; the kernel is truncated at 4 sigma.

    Returns
    -------
    ndarray, shape (T, C)
    """
    return gaussian_filter1d(x, sigma, axis=0, mode="nearest", truncate=4.0)


def _check_butterworth(p: dict[str, Any], n_frames: int, fps: float) -> None:
    if p["cutoff"] >= fps / 2:
        raise ValueError(
            f"butterworth: parameter 'cutoff' ({p['cutoff']:g} Hz) must be below the Nyquist frequency "
            f"{fps / 2:g} Hz of this {fps:g} fps clip"
        )
    pad = butterworth_padlen(p["order"])
    if n_frames <= pad:
        raise ValueError(
            f"butterworth: order {p['order']} needs a clip longer than {pad} frames for zero-phase padding, "
            f"got {n_frames}"
        )


register(Method(
    name="one_euro",
    summary="One Euro filter (Casiez et al. 2012), causal",
    params=(
        Param("min_cutoff", float, default=1.0, low=0.0, low_open=True, unit="Hz", help="cutoff at rest"),
        Param("beta", float, default=0.0, low=0.0, help="speed coefficient (per channel unit per second)"),
        Param("d_cutoff", float, default=1.0, low=0.0, low_open=True, unit="Hz", help="derivative cutoff"),
    ),
    filter=one_euro,
    causal=True,
))
register(Method(
    name="butterworth",
    summary="zero-phase Butterworth low-pass (scipy butter + sosfiltfilt)",
    params=(
        Param("cutoff", float, default=6.0, low=0.0, low_open=True, unit="Hz", help="cutoff, below fps/2"),
        Param("order", int, default=2, low=1, high=8, help="order of one pass"),
    ),
    filter=butterworth,
    check=_check_butterworth,
))
register(Method(
    name="gaussian",
    summary="Gaussian kernel smoothing (scipy gaussian_filter1d)",
    params=(
        Param("sigma", float, default=2.0, low=0.0, low_open=True, unit="frames", seconds=True,
              help="kernel standard deviation in frames, or seconds as '0.05s'"),
    ),
    filter=gaussian,
))
