"""``spline_prior``: the GCV spline, then a learned correction of what it takes from real motion.

On fast motion at 24-30 fps most of the acceleration error the GCV spline (:mod:`processing.smoothing.gcv`)
leaves is real acceleration it smooths away, and no choice of its smoothing per channel does better
(``research/aae_budget.py``). This filter adds to the spline's output ``g`` a correction that a small network
of dilated 1-D convolutions computes for each channel from the channel's residual ``y - g`` and the spline's
shape ``g - mean(g)``, both in units of the residual's RMS (so the noise's level does not matter), the
correction scaled back by the same RMS. The network was trained through the forward kinematics on real motion
with the noise mix (``research/residual_prior.py``; ``processing/models/README.md`` says on what, and with
which licence); its output layer starts at zero, so an untrained one is the spline.

The network runs from its ONNX export through onnxruntime, every channel of the clip in one call. Channels
that do not move (a fixed joint's) are the spline's unchanged; each joint's quaternion is given the sign with
``w >= 0`` on the first frame first, so ``q`` and ``-q`` give the same rotations.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from processing import resources
from processing.smoothing.gcv import gcv_spline
from processing.smoothing.onnx_session import open_session, threads_from_env
from processing.smoothing.registry import Method, Param, register

__all__ = ["DEFAULT_WEIGHTS", "load_network", "features", "spline_prior"]

DEFAULT_WEIGHTS = "deepmimic_prior.onnx"


@lru_cache(maxsize=4)
def _session(path: str, threads: int) -> Any:
    session = open_session(path, threads)
    inputs = session.get_inputs()
    if len(inputs) != 1 or inputs[0].name != "features" or len(inputs[0].shape) != 3 or inputs[0].shape[1] != 2:
        raise ValueError(f"{path}: not a spline_prior network (one input 'features' of shape (C, 2, T))")
    return session


def load_network(weights: str | Path) -> Any:
    """The onnxruntime session of the network a ``weights`` parameter names (a packaged file's bare name, or
    a path), with the learned smoothers' thread count (``JITTERLAB_ONNX_THREADS``, one by default)."""
    path = resources.resolve(weights)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such spline_prior network file")
    return _session(str(path.resolve()), threads_from_env())


def features(y: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The network's input (C, 2, T) float32 for channels ``y`` (T, C) and their spline ``g``, and the (C,)
    scale its output is multiplied by."""
    scale = np.sqrt(np.mean((y - g) ** 2, axis=0)) + 1e-6
    stacked = np.stack([(y - g) / scale, (g - g.mean(axis=0)) / scale])  # (2, T, C)
    return np.ascontiguousarray(stacked.transpose(2, 0, 1), dtype=np.float32), scale


def spline_prior(x: np.ndarray, fps: float, *, gamma: float, weights: str) -> np.ndarray:
    """The GCV spline of each channel plus the learned correction.

    Parameters
    ----------
    x : ndarray, shape (T, C), T >= 4
    fps : float
        Unused (as the spline's).
    gamma : float
        The spline's GCV cost of a degree of freedom (:func:`processing.smoothing.gcv.gcv_spline`).
    weights : str
        The network (ONNX, input ``features`` (C, 2, T), output (C, T)): a packaged file's name or a path.

    Returns
    -------
    ndarray, shape (T, C)
    """
    session = load_network(weights)
    # q and -q are one rotation, but the network is not odd: each joint's four channels are turned to the sign
    # with w >= 0 on the first frame (what the learned smoothers' pipeline gives, and so what it was trained
    # on) and back, so that the output does not depend on the input's sign.
    sign = _canonical_sign(x)
    y = x * sign
    g = gcv_spline(y, fps, gamma=gamma)
    moving = np.ptp(y, axis=0) > 1e-9
    out = g.copy()
    if moving.any():
        f, scale = features(y[:, moving], g[:, moving])
        out[:, moving] += session.run(None, {"features": f})[0].T * scale
    return out * sign


def _canonical_sign(x: np.ndarray) -> np.ndarray:
    """(C,) +-1: for unrolled quaternion channels (C = 4 J, scalar last) each joint's sign that makes its first
    frame's w non-negative; all ones for other channels (a translation, C = 3)."""
    if x.shape[1] % 4:
        return np.ones(x.shape[1])
    return np.repeat(np.where(x[0, 3::4] < 0, -1.0, 1.0), 4)


def _check(p: dict, n_frames: int, fps: float) -> None:
    if n_frames < 4:
        raise ValueError(f"spline_prior: the clip must have at least 4 frames, got {n_frames}")
    load_network(p["weights"])


register(Method(
    name="spline_prior",
    summary="GCV spline per channel, then a learned correction of the real motion it smooths away",
    params=(Param("gamma", float, default=2.0, low=1.0, help="the spline's GCV cost of a degree of freedom"),
            Param("weights", str, default=DEFAULT_WEIGHTS, unit="path",
                  help="the correction network's ONNX file (a packaged name or a path)")),
    filter=spline_prior,
    check=_check,
))
