"""Rotation representations the networks read and write, and differentiable forward kinematics.

Two representations of a joint's local rotation:

``axis_angle``
    The thesis's input (3.4.2): the rotation vector, 3 numbers per joint. Discontinuous at an angle of pi.
``rotvec``
    The rotation vector unwrapped in time: from quaternions unrolled along time (no sign flips), the angle
    2 atan2(|v|, w) runs on past pi instead of jumping to the opposite axis, so a rotation vector scaled by a
    factor (the ``final`` noise's limb distortion) stays the scaled vector. Read by the previous per-joint
    network. One frame far off (a corrupted frame, a tracker that lost its subject) can flip the hemisphere
    for the rest of the clip, and the angle then stays past pi: the ``initial`` noise broke that model.
``rotvec_aligned``
    The rotation vector of the quaternion on an anchored hemisphere (:func:`align_hemispheres`): ``w >= 0``
    (angle in [0, pi], the noise model's own coordinates) wherever the angle is below ``NEAR_PI``; only in
    stretches where it is above does each frame follow its predecessor, so a rotation scaled past pi stays
    continuous there, and the first frame below ``NEAR_PI`` anchors it again: no flip outlives its stretch.
``rot6d``
    The first two columns of the rotation matrix, 6 numbers per joint (Zhou et al. 2019, "On the continuity of
    rotation representations"): continuous, so a small change of rotation is a small change of input; decoded
    by Gram-Schmidt, so any 6 numbers give a valid rotation.

Numpy functions encode quaternions for the network and decode its output (:func:`decode_quats`, for torch-free
inference); :mod:`processing.training.kinematics` decodes it to rotation matrices in torch, so that losses can be
taken on rotations or, through forward kinematics, on joint positions.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from processing import rotations

__all__ = ["REPRESENTATIONS", "NEAR_PI", "width", "encode", "align_hemispheres", "aligned_rotvec", "decode_quats",
           "matrices_to_quat"]

REPRESENTATIONS = {"axis_angle": 3, "rotvec": 3, "rotvec_aligned": 3, "rot6d": 6}
# Rotation angle (rad) above which a frame's hemisphere follows its predecessor instead of w >= 0: far enough
# from pi that jitter (0.01 rad) never crosses it back and forth, and a distortion (beta ~ 1 +- 0.3) of a joint
# below it rarely reaches past pi.
NEAR_PI = 2.6


def width(representation: str) -> int:
    """Numbers per joint in ``representation``; a ValueError names an unknown one."""
    try:
        return REPRESENTATIONS[representation]
    except KeyError:
        raise ValueError(
            f"representation must be one of {sorted(REPRESENTATIONS)}, got {representation!r}"
        ) from None


def encode(q: np.ndarray, representation: str) -> np.ndarray:
    """Quaternions to network features.

    Parameters
    ----------
    q : ndarray, shape (..., J, 4)
        Unit quaternions, scalar-last.
    representation : {"axis_angle", "rotvec", "rot6d"}
        For "rotvec", ``q`` must be unrolled along axis 0 (``processing.rotations.unroll``).

    Returns
    -------
    ndarray, shape (..., J * D), float32, with D = 3 or 6.
    """
    d = width(representation)
    q = np.asarray(q, dtype=np.float64)
    if q.ndim < 2 or q.shape[-1] != 4:
        raise ValueError(f"q must have shape (..., J, 4), got {q.shape}")
    if representation == "axis_angle":
        feats = rotations.quat_to_rotvec(q)
    elif representation == "rotvec":
        feats = _unwrapped_rotvec(q)
    elif representation == "rotvec_aligned":
        feats = _unwrapped_rotvec(align_hemispheres(q))
    else:
        # Columns 0 and 1 of R, concatenated: (..., J, 3, 2) -> (..., J, 6) ordered (col0, col1).
        feats = np.swapaxes(rotations.quat_to_matrix(q)[..., :, :2], -1, -2).reshape(*q.shape[:-1], 6)
    return feats.reshape(*q.shape[:-2], q.shape[-2] * d).astype(np.float32)


def align_hemispheres(q: np.ndarray) -> np.ndarray:
    """Quaternions (T, ..., 4) with ``w >= 0`` except in stretches of angle above ``NEAR_PI``, which follow
    their predecessor along axis 0 (the time axis) from the last frame below it.

    The sign of a frame in such a stretch is the running product of the sign flips (dot product with the
    previous frame < 0) since the stretch began, from one cumulative product and one running maximum of the
    anchor index, so there is no loop over frames. A stretch at the start of the clip is anchored on frame 0.
    """
    q = np.asarray(q, dtype=np.float64)
    c = np.where(q[..., 3:] < 0.0, -q, q)
    near = c[..., 3] < np.cos(NEAR_PI / 2)
    flips = np.ones(c.shape[:-1])
    flips[1:] = np.where(np.sum(c[1:] * c[:-1], axis=-1) < 0.0, -1.0, 1.0)
    running = np.cumprod(flips, axis=0)
    frames = np.arange(c.shape[0]).reshape((-1,) + (1,) * (c.ndim - 2))
    anchor = np.maximum.accumulate(np.where(near, 0, frames), axis=0)
    sign = np.where(near, running * np.take_along_axis(running, anchor, axis=0), 1.0)
    return c * sign[..., None]


def aligned_rotvec(q: np.ndarray) -> np.ndarray:
    """The ``"rotvec_aligned"`` rotation vectors (T, ..., 3) of quaternions (T, ..., 4), float64."""
    return _unwrapped_rotvec(align_hemispheres(q))


def _unwrapped_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3), angle in [0, 2 pi), of quaternions (..., 4) taken as they are (w may be < 0)."""
    v, w = q[..., :3], q[..., 3:]
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(norm, w)
    # angle / sin(angle / 2) -> 2 as the angle -> 0; |v| = sin(angle / 2).
    gain = np.where(norm > 1e-8, angle / np.maximum(norm, 1e-12), 2.0 * np.sign(w + (w == 0)))
    return v * gain


def decode_quats(feats: np.ndarray, representation: str) -> np.ndarray:
    """Network features (..., J * D) to unit quaternions (..., J, 4), in numpy (no torch).

    Rotation vectors through scipy (any angle; the same rotation as the torch decoder's Rodrigues formula),
    6-D features through the same Gram-Schmidt step as the torch decoder.
    """
    d = width(representation)
    feats = np.asarray(feats, dtype=np.float64)
    per_joint = feats.reshape(*feats.shape[:-1], feats.shape[-1] // d, d)
    if representation != "rot6d":
        return rotations.rotvec_to_quat(per_joint)
    a1, a2 = per_joint[..., :3], per_joint[..., 3:]
    b1 = a1 / np.maximum(np.linalg.norm(a1, axis=-1, keepdims=True), 1e-8)
    u = a2 - np.sum(b1 * a2, axis=-1, keepdims=True) * b1
    b2 = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-8)
    return matrices_to_quat(np.stack([b1, b2, np.cross(b1, b2)], axis=-1))


def matrices_to_quat(m: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) to unit quaternions (..., 4), scalar-last."""
    m = np.asarray(m, dtype=np.float64)
    return Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat().reshape(*m.shape[:-2], 4)
