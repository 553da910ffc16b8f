"""Smoothing a batch of clips of one length in one filter call: all channels of all clips together."""

from __future__ import annotations

from typing import Any

import numpy as np

from processing import rotations
from processing.smoothing.registry import Method, get

__all__ = ["smooth_rotations_batch", "smooth_translation_batch"]


def _filter(m: Method, x: np.ndarray, fps: float, used: dict[str, Any]) -> np.ndarray:
    """Run ``m``'s channel filter on (B, T, ...) with time on axis 1, as one (T, B * ...) array."""
    if m.filter is None:
        raise ValueError(f"method {m.name!r} smooths whole motions, not channels: it cannot run batched")
    b, t = x.shape[:2]
    channels = np.ascontiguousarray(np.moveaxis(x, 1, 0).reshape(t, -1))
    out = np.asarray(m.filter(channels, float(fps), **used), dtype=np.float64)
    if out.shape != channels.shape:
        raise RuntimeError(f"method {m.name!r} returned shape {out.shape} for input {channels.shape}")
    return np.moveaxis(out.reshape((t, b) + x.shape[2:]), 0, 1)


def smooth_rotations_batch(q: np.ndarray, fps: float, method: str | Method, used: dict[str, Any], *,
                           unrolled: bool = False) -> np.ndarray:
    """Smooth the rotations of B clips of T frames with a channel filter, as ``smooth`` does clip by clip.

    Parameters
    ----------
    q : ndarray, shape (B, T, J, 4)
        Unit quaternions, scalar-last.
    fps : float
        Frame rate shared by the clips.
    method : str or Method
        A channel-filter method (not an ``apply`` method such as the LSTM).
    used : dict
        Parameters already validated by :func:`processing.smoothing.resolve` for T frames at ``fps``.
    unrolled : bool
        ``q`` is already unrolled along frames (``rotations.unroll(q, axis=1)``): many parameter sets on the
        same clips unroll them once.

    Returns
    -------
    ndarray, shape (B, T, J, 4): unrolled, filtered along frames, renormalised.

    Raises
    ------
    ValueError
        ``method`` needs a whole Motion, or its result has a zero quaternion (named by clip, frame and joint).
    """
    m = method if isinstance(method, Method) else get(method)
    if m.filter is None:
        raise ValueError(f"method {m.name!r} needs a whole Motion; batch smoothing takes channel filters only")
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 4 or q.shape[-1] != 4:
        raise ValueError(f"q must have shape (B, T, J, 4), got {q.shape}")
    filtered = _filter(m, q if unrolled else rotations.unroll(q, axis=1), fps, used)
    norms = np.linalg.norm(filtered, axis=-1)
    bad = ~np.isfinite(norms) | (norms < 1e-8)
    if bad.any():
        b, t, j = np.argwhere(bad)[0]
        raise ValueError(f"method {m.name!r} produced a zero or non-finite quaternion (clip {b}, frame {t}, "
                         f"joint {j}); its parameters smooth too little data to renormalise")
    # The norms just checked renormalise too (what rotations.normalise computes: the same bits, one pass less).
    return filtered / norms[..., None]


def smooth_translation_batch(x: np.ndarray, fps: float, method: str | Method, used: dict[str, Any]) -> np.ndarray:
    """Smooth root translations (B, T, 3) with a channel filter; returns (B, T, 3)."""
    m = method if isinstance(method, Method) else get(method)
    if m.filter is None:
        raise ValueError(f"method {m.name!r} smooths rotations only")
    return _filter(m, np.asarray(x, dtype=np.float64), fps, used)
