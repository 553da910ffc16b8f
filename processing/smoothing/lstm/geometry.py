"""What a joint is, in numbers any skeleton has: the any-skeleton network's stand-in for a learned joint embedding.

A per-skeleton network (:mod:`processing.training.scalenet`) learns a few numbers per joint index, so it serves
only the skeleton it was trained on. The any-skeleton network reads instead, per joint, numbers measured on the
skeleton's bones (offsets), so that a joint of a skeleton it never saw is described like the joints it did see:

0. reach: the longest chain of bones from the joint down to a joint under it (a hip reaches the toes);
1. height in the body: the bone path from the root to the joint;
2. depth in the tree (parent steps from the root), capped at 10;
3. children, capped at 3 (a chest with two shoulders and a neck is a branching point);
4. the moving joints under it, as a share of all joints (what its rotation moves, as MPJPE averages them);
5. 1 at the root, whose rotation is read in the clip's heading frame, 0 elsewhere.

Lengths are divided by the body's size, the two longest chains leaving the root through different children
(head to toe on a human), so that the same body in centimetres or inches, or a child, gives the same numbers.
Each column is scaled to the order of one, where the network's input convolution is sensitive. Nothing here
depends on joint names or their order.
"""

from __future__ import annotations

import numpy as np

from processing.skeletons import Skeleton

__all__ = ["GEOMETRY", "DEPTH_CAP", "CHILDREN_CAP", "joint_geometry", "body_size", "per_joint", "from_per_joint"]

GEOMETRY = 6
DEPTH_CAP, CHILDREN_CAP = 10, 3
# Column gains: reach and height are fractions of the body (0 to about 0.5), depth up to 10, shares 0 to 1.
_GAINS = np.array([3.0, 3.0, 0.2, 1.0 / CHILDREN_CAP, 2.0, 1.0])


def _below(skeleton: Skeleton) -> np.ndarray:
    """(J, J) bool: ``below[a, b]`` where joint b is a or under a (the tree walked by depth, not by joint)."""
    below = np.eye(skeleton.n_joints, dtype=bool)
    for d in range(1, int(skeleton.depth.max()) + 1):
        js = np.flatnonzero(skeleton.depth == d)
        below[:, js] |= below[:, skeleton.parents[js]]
    return below


def _from_root(skeleton: Skeleton, bone: np.ndarray) -> np.ndarray:
    """(J,) bone-path length from the root to each joint."""
    out = np.zeros(skeleton.n_joints)
    for d in range(1, int(skeleton.depth.max()) + 1):
        js = np.flatnonzero(skeleton.depth == d)
        out[js] = out[skeleton.parents[js]] + bone[js]
    return out


def body_size(skeleton: Skeleton) -> float:
    """The two longest bone chains that leave the root through different children, summed (head to toe on a
    human; file units); the longest alone where the root has one child, 1 for a skeleton of one joint."""
    bone = np.linalg.norm(np.asarray(skeleton.offsets, dtype=np.float64), axis=-1)
    bone[0] = 0.0
    below = _below(skeleton)
    from_root = _from_root(skeleton, bone)
    kids = np.flatnonzero(np.asarray(skeleton.parents) == 0)
    kids = kids[kids != 0]
    chains = np.sort([np.max(np.where(below[k], from_root, 0.0)) for k in kids])[::-1]
    size = float(np.sum(chains[:2])) if len(chains) else 0.0
    return size if size > 0 else 1.0


def joint_geometry(skeleton: Skeleton) -> np.ndarray:
    """The :data:`GEOMETRY` numbers of each joint (module docstring), shape (J, GEOMETRY) float32."""
    j = skeleton.n_joints
    parents = np.asarray(skeleton.parents)
    bone = np.linalg.norm(np.asarray(skeleton.offsets, dtype=np.float64), axis=-1)
    bone[0] = 0.0
    below = _below(skeleton)
    from_root = _from_root(skeleton, bone)
    size = body_size(skeleton)
    reach = np.max(np.where(below, from_root[None] - from_root[:, None], 0.0), axis=1)
    children = np.bincount(parents[1:], minlength=j) if j > 1 else np.zeros(1)
    moving = ~np.asarray(skeleton.fixed, dtype=bool)
    under = (below & moving[None]).sum(axis=1) - moving
    g = np.stack([reach / size, np.minimum(from_root / size, 1.0), np.minimum(skeleton.depth, DEPTH_CAP),
                  np.minimum(children, CHILDREN_CAP), under / j, (np.arange(j) == 0)], axis=-1)
    return (g * _GAINS).astype(np.float32)


def per_joint(windows: np.ndarray, width: int) -> np.ndarray:
    """(N, L, J * width) windows to (N * J, L, width) sequences, one per window and joint (window-major)."""
    n, length, f = windows.shape
    if f % width:
        raise ValueError(f"windows have {f} numbers per frame, not a multiple of width {width}")
    j = f // width
    return np.ascontiguousarray(windows.reshape(n, length, j, width).transpose(0, 2, 1, 3).reshape(n * j, length,
                                                                                                   width))


def from_per_joint(out: np.ndarray, n_joints: int) -> np.ndarray:
    """(N * J, L) per-sequence outputs back to (N, L, J), the inverse of :func:`per_joint`'s ordering."""
    m, length = out.shape
    if m % n_joints:
        raise ValueError(f"{m} sequences are not a multiple of n_joints {n_joints}")
    return np.ascontiguousarray(out.reshape(m // n_joints, n_joints, length).transpose(0, 2, 1))
