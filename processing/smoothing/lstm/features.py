"""Rotation representations the networks read and write, and differentiable forward kinematics.

Two representations of a joint's local rotation:

``axis_angle``
    The thesis's input (3.4.2): the rotation vector, 3 numbers per joint. Discontinuous at an angle of pi.
``rotvec``
    The rotation vector unwrapped in time: from quaternions unrolled along time (no sign flips), the angle
    2 atan2(|v|, w) runs on past pi instead of jumping to the opposite axis, so a rotation vector scaled by a
    factor (the ``final`` noise's limb distortion) stays the scaled vector. Read by the per-joint network.
``rot6d``
    The first two columns of the rotation matrix, 6 numbers per joint (Zhou et al. 2019, "On the continuity of
    rotation representations"): continuous, so a small change of rotation is a small change of input; decoded
    by Gram-Schmidt, so any 6 numbers give a valid rotation.

Numpy functions encode quaternions for the network; torch functions decode the network's output to rotation
matrices, so that losses can be taken on rotations or, through forward kinematics, on joint positions.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from processing import rotations

__all__ = ["REPRESENTATIONS", "width", "encode", "decode_matrices", "matrices_to_quat", "forward_kinematics"]

REPRESENTATIONS = {"axis_angle": 3, "rotvec": 3, "rot6d": 6}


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
    else:
        # Columns 0 and 1 of R, concatenated: (..., J, 3, 2) -> (..., J, 6) ordered (col0, col1).
        feats = np.swapaxes(rotations.quat_to_matrix(q)[..., :, :2], -1, -2).reshape(*q.shape[:-1], 6)
    return feats.reshape(*q.shape[:-2], q.shape[-2] * d).astype(np.float32)


def _unwrapped_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3), angle in [0, 2 pi), of quaternions (..., 4) taken as they are (w may be < 0)."""
    v, w = q[..., :3], q[..., 3:]
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(norm, w)
    # angle / sin(angle / 2) -> 2 as the angle -> 0; |v| = sin(angle / 2).
    gain = np.where(norm > 1e-8, angle / np.maximum(norm, 1e-12), 2.0 * np.sign(w + (w == 0)))
    return v * gain


def _rodrigues(r: torch.Tensor) -> torch.Tensor:
    """Rotation vectors (..., 3) to matrices (..., 3, 3), smooth at zero angle."""
    theta2 = (r * r).sum(-1, keepdim=True)[..., None]
    theta = torch.sqrt(theta2 + 1e-12)
    # Series expansions near zero keep the gradient finite where sin(t)/t is 0/0.
    small = theta2 < 1e-6
    a = torch.where(small, 1 - theta2 / 6, torch.sin(theta) / theta)
    b = torch.where(small, 0.5 - theta2 / 24, (1 - torch.cos(theta)) / (theta2 + 1e-12))
    x, y, z = r.unbind(-1)
    zero = torch.zeros_like(x)
    k = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], dim=-1).reshape(*r.shape[:-1], 3, 3)
    eye = torch.eye(3, dtype=r.dtype, device=r.device).expand_as(k)
    return eye + a * k + b * (k @ k)


def _gram_schmidt(six: torch.Tensor) -> torch.Tensor:
    """6-D vectors (..., 6) to rotation matrices (..., 3, 3) whose first two columns span the same plane."""
    a1, a2 = six[..., :3], six[..., 3:]
    b1 = torch.nn.functional.normalize(a1, dim=-1, eps=1e-8)
    b2 = torch.nn.functional.normalize(a2 - (b1 * a2).sum(-1, keepdim=True) * b1, dim=-1, eps=1e-8)
    b3 = torch.linalg.cross(b1, b2, dim=-1)
    return torch.stack([b1, b2, b3], dim=-1)


def decode_matrices(feats: torch.Tensor, representation: str) -> torch.Tensor:
    """Network features (..., J * D) to local rotation matrices (..., J, 3, 3)."""
    d = width(representation)
    per_joint = feats.reshape(*feats.shape[:-1], feats.shape[-1] // d, d)
    return _gram_schmidt(per_joint) if representation == "rot6d" else _rodrigues(per_joint)


def matrices_to_quat(m: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) to unit quaternions (..., 4), scalar-last."""
    m = np.asarray(m, dtype=np.float64)
    return Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat().reshape(*m.shape[:-2], 4)


def forward_kinematics(local: torch.Tensor, parents: list[int], offsets: torch.Tensor) -> torch.Tensor:
    """Joint positions relative to the root from local rotation matrices.

    Parameters
    ----------
    local : Tensor, shape (..., J, 3, 3)
        Local rotations; joint 0 is the root and its rotation is global.
    parents : list of int, length J
        Parent index of each joint, -1 for the root; every parent precedes its children.
    offsets : Tensor, shape (J, 3)
        Each joint's offset from its parent in the parent's frame, metres.

    Returns
    -------
    Tensor, shape (..., J, 3): positions with the root at the origin.
    """
    # One step per joint (J is 15-22), each vectorised over every window and frame.
    glob: list[torch.Tensor] = []
    pos: list[torch.Tensor] = []
    for j, p in enumerate(parents):
        if p < 0:
            glob.append(local[..., j, :, :])
            pos.append(torch.zeros_like(local[..., j, :, 0]))
        else:
            glob.append(glob[p] @ local[..., j, :, :])
            pos.append(pos[p] + glob[p] @ offsets[j])
    return torch.stack(pos, dim=-2)
