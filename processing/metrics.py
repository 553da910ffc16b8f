"""Position metrics: MPJPE (mm) and acceleration error (mm/frame^2), thesis eq. 2.5 and SmoothNet's Accel.

Both accept Motions or position arrays (T, J, 3) in metres. ``root_relative=True`` subtracts the root joint
first (SmoothNet's convention); the thesis did not, and that is the default.
"""

from __future__ import annotations

import numpy as np

from processing.motion import Motion

__all__ = ["mpjpe", "acceleration_error", "batch_errors", "per_joint_mpjpe", "per_joint_acceleration_error",
           "positions_of"]

_MM = 1000.0


def positions_of(x: Motion | np.ndarray, name: str = "positions") -> np.ndarray:
    if isinstance(x, Motion):
        return x.positions()
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 3 or a.shape[-1] != 3:
        raise ValueError(f"{name} must be a Motion or an array of shape (T, J, 3), got {a.shape}")
    return a


def _pair(estimate, reference, root_relative: bool) -> tuple[np.ndarray, np.ndarray]:
    est = positions_of(estimate, "estimate")
    ref = positions_of(reference, "reference")
    if est.shape != ref.shape:
        raise ValueError(f"estimate and reference must have the same shape, got {est.shape} and {ref.shape}")
    if not (np.all(np.isfinite(est)) and np.all(np.isfinite(ref))):
        raise ValueError("estimate and reference must be finite")
    if root_relative:
        est = est - est[:, :1]
        ref = ref - ref[:, :1]
    return est, ref


def per_joint_mpjpe(estimate, reference, root_relative: bool = False) -> np.ndarray:
    """Mean position error of each joint over frames, shape (J,), mm."""
    est, ref = _pair(estimate, reference, root_relative)
    return np.linalg.norm(est - ref, axis=-1).mean(axis=0) * _MM


def mpjpe(estimate, reference, root_relative: bool = False) -> float:
    """Mean over frames and joints of the Euclidean joint-position error, in mm."""
    return float(per_joint_mpjpe(estimate, reference, root_relative).mean())


def per_joint_acceleration_error(estimate, reference, root_relative: bool = False) -> np.ndarray:
    """Mean over frames 1..T-2 of |(p[t-1] - 2p[t] + p[t+1])_est - (same)_ref| per joint, shape (J,), mm/frame^2."""
    est, ref = _pair(estimate, reference, root_relative)
    if est.shape[0] < 3:
        raise ValueError(f"acceleration error needs at least 3 frames, got {est.shape[0]}")
    diff = np.diff(est, n=2, axis=0) - np.diff(ref, n=2, axis=0)
    return np.linalg.norm(diff, axis=-1).mean(axis=0) * _MM


def acceleration_error(estimate, reference, root_relative: bool = False) -> float:
    """Mean acceleration error over joints and frames, in mm/frame^2 (no division by the frame period)."""
    return float(per_joint_acceleration_error(estimate, reference, root_relative).mean())


def batch_errors(estimate: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MPJPE (mm) and acceleration error (mm/frame^2) of each of B clips in one call.

    Parameters
    ----------
    estimate, reference : ndarray, shape (B, T, J, 3)
        Joint positions in metres, T >= 3.

    Returns
    -------
    mpjpe, aae : ndarrays, shape (B,)
        What :func:`mpjpe` and :func:`acceleration_error` give for each clip (to round-off).
    """
    est = np.asarray(estimate, dtype=np.float64)
    ref = np.asarray(reference, dtype=np.float64)
    if est.ndim != 4 or est.shape[-1] != 3 or est.shape != ref.shape:
        raise ValueError(f"estimate and reference must both have shape (B, T, J, 3), got {est.shape} and {ref.shape}")
    if est.shape[1] < 3:
        raise ValueError(f"acceleration error needs at least 3 frames, got {est.shape[1]}")
    err = est - ref
    dist = _norm3(err)
    # A NaN or infinity in either input makes its distance non-finite: one check instead of two full passes.
    if not np.all(np.isfinite(dist)):
        raise ValueError("estimate and reference must be finite")
    return dist.mean(axis=(1, 2)) * _MM, _norm3(np.diff(err, n=2, axis=1)).mean(axis=(1, 2)) * _MM


def _norm3(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis of 3, bit for bit ``np.linalg.norm(v, axis=-1)`` but without its
    reduction over a short strided axis (about twice as fast)."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(x * x + y * y + z * z)
