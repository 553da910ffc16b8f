"""Rotation utilities on top of :class:`scipy.spatial.transform.Rotation`.

Quaternions are scalar-last ``(x, y, z, w)`` everywhere, as in scipy and glTF. Every function works on arrays of
any leading shape ``(..., 4)`` or ``(..., 3)``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "quat_to_rotvec",
    "rotvec_to_quat",
    "quat_to_matrix",
    "quat_multiply",
    "quat_conjugate",
    "unroll",
    "normalise",
    "yaw_quaternion",
    "IDENTITY",
]

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def _flat(a: np.ndarray, width: int, name: str) -> tuple[np.ndarray, tuple[int, ...]]:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != width:
        raise ValueError(f"{name} must have shape (..., {width}), got {a.shape}")
    return a.reshape(-1, width), a.shape[:-1]


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` to rotation vectors (axis times angle in radians, the angle in [0, pi]) ``(..., 3)``.

    Through scipy's modified Rodrigues parameters ``p = axis tan(angle / 4)``, the shorter of the two
    (``|p| <= 1``), so ``angle = 4 arctan |p|``: scipy 1.17's ``as_rotvec`` costs about 1 us a rotation and
    ``as_mrp`` a hundredth of that, and the learned smoothers convert every joint of every frame (models/README.md,
    "Speed"). Equal to ``as_rotvec`` to 1e-12 (tests/processing/test_rotations.py; about 1e-15 in practice).
    """
    flat, lead = _flat(q, 4, "q")
    p = Rotation.from_quat(flat).as_mrp()
    n = np.linalg.norm(p, axis=-1, keepdims=True)
    # 4 arctan(n) / n tends to 4 at the identity (n = 0), where the division is left out.
    factor = np.divide(4.0 * np.arctan(n), n, out=np.full_like(n, 4.0), where=n > 0)
    return (p * factor).reshape(*lead, 3)


def rotvec_to_quat(r: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` to unit quaternions ``(..., 4)`` with ``w >= 0``."""
    flat, lead = _flat(r, 3, "r")
    return Rotation.from_rotvec(flat).as_quat(canonical=True).reshape(*lead, 4)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` to rotation matrices ``(..., 3, 3)``."""
    flat, lead = _flat(q, 4, "q")
    return Rotation.from_quat(flat).as_matrix().reshape(*lead, 3, 3)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of broadcastable quaternion arrays ``(..., 4)`` (apply ``b`` first)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Inverse of unit quaternions ``(..., 4)``."""
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def normalise(q: np.ndarray) -> np.ndarray:
    """Unit quaternions from ``(..., 4)``; a zero or non-finite quaternion is a ValueError."""
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(over="ignore"):  # an overflowing norm gives a zero quaternion, refused downstream by name
        norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(q)) or np.any(norm < 1e-12):
        raise ValueError("q holds zero-length or non-finite quaternions, which have no rotation")
    return q / norm


def unroll(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """Put each quaternion on the hemisphere nearest its predecessor along ``axis`` (thesis 2.2.3).

    ``q`` and ``-q`` are the same rotation; a filter that sees a sign flip sees a jump of length 2. The sign of
    frame ``t`` is the running product of the signs of the dot products with frame ``t - 1``, so the whole
    array is unrolled with one cumulative product instead of a loop over frames.

    Parameters
    ----------
    q : ndarray, shape (..., T, ..., 4)
        Quaternions, time along ``axis``.
    axis : int
        The time axis (not the last one).

    Returns
    -------
    ndarray, same shape as ``q``: the first frame unchanged, each later one equal to ``+q`` or ``-q``.
    """
    q = np.asarray(q, dtype=np.float64)
    if q.ndim < 2 or q.shape[-1] != 4:
        raise ValueError(f"q must have shape (..., T, ..., 4), got {q.shape}")
    axis = axis % q.ndim
    if axis == q.ndim - 1:
        raise ValueError("axis must be the time axis, not the quaternion axis")
    qt = np.moveaxis(q, axis, 0)
    if qt.shape[0] < 2:
        return q.copy()
    dots = np.sum(qt[1:] * qt[:-1], axis=-1)
    flips = np.where(dots < 0.0, -1.0, 1.0)
    signs = np.concatenate([np.ones((1,) + flips.shape[1:]), np.cumprod(flips, axis=0)], axis=0)
    return np.moveaxis(qt * signs[..., None], 0, axis)


def yaw_quaternion(q: np.ndarray, up: int = 1) -> np.ndarray:
    """The rotation about the vertical axis (index ``up``) closest to each quaternion ``(..., 4)``: its heading."""
    q = np.asarray(q, dtype=np.float64)
    twist = np.zeros_like(q)
    twist[..., up] = q[..., up]
    twist[..., 3] = q[..., 3]
    norm = np.linalg.norm(twist, axis=-1, keepdims=True)
    return np.where(norm > 1e-12, twist / np.maximum(norm, 1e-12), IDENTITY)
