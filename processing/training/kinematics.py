"""Network features to rotation matrices and joint positions in torch, differentiably: what the training
losses are taken on (the numpy encoders and decoders for inference are in :mod:`processing.smoothing.lstm.features`)."""

from __future__ import annotations

import torch

from processing.smoothing.lstm.features import width

__all__ = ["decode_matrices", "forward_kinematics"]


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
