"""The scale network's training target (exact, from the noise itself) and each joint's weight in its loss.

See :mod:`processing.smoothing.lstm.descale` for what the network reads and how its output is applied.
"""

from __future__ import annotations

import numpy as np

from processing import rotations as rot
from processing.motion import Motion
from processing.noise import clip_heading
from processing.skeletons import Skeleton
from processing.smoothing.lstm.descale import FACTOR_RANGE, canonical_local
from processing.stimuli.character import rest_positions

__all__ = ["lever", "true_logscale"]


def lever(skeleton: Skeleton) -> np.ndarray:
    """(J,) the mean distance (m, rest pose) from each joint to the joints below it, over all J joints: a
    rotation error of ``d`` rad at joint ``j`` moves the joints on average by about ``lever[j] * d``, what MPJPE
    averages (a joint with nothing below it, such as an ankle or the neck, moves no joint)."""
    rest = rest_positions(skeleton)
    below = np.eye(skeleton.n_joints, dtype=bool)  # below[j, k]: k is j or under j
    for d in range(1, int(skeleton.depth.max()) + 1):  # over tree depth, not joints
        js = np.flatnonzero(skeleton.depth == d)
        below[:, js] |= below[:, skeleton.parents[js]]
    dist = np.linalg.norm(rest[None] - rest[:, None], axis=-1)
    return (below * dist).sum(axis=1) / skeleton.n_joints


def true_logscale(clean: Motion, scaled: Motion, lost: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The training target: the log-factor of each joint and frame, and its weight.

    Parameters
    ----------
    clean : Motion, rotations (T, J, 4)
    scaled : the same noise (model, seed, parameters) drawn with ``jitter_mean=jitter_sd=0``
    lost : (T,) bool frames the ``dropout`` model held, or None

    Returns
    -------
    (ndarray (T, J) float32, ndarray (T, J) float32)
        ``log beta`` and the weight ``min(|r|, 2)``: the rotation error a wrong log-factor makes is about ``|r|``
        times its size. Weight 0 where the noise-free vector is not the clean one scaled by a
        factor in :data:`FACTOR_RANGE` (scaled past pi, corrupted, held) and on fixed joints.
    """
    heading = clip_heading(clean.rotations[:, 0])  # the frame the noise acted in
    rc = rot.quat_to_rotvec(canonical_local(clean, heading))
    rs = rot.quat_to_rotvec(canonical_local(scaled, heading))
    norm2 = np.sum(rc * rc, axis=-1)
    factor = np.where(norm2 > 1e-8, np.sum(rs * rc, axis=-1) / np.maximum(norm2, 1e-12), 1.0)
    exact = np.linalg.norm(rs - factor[..., None] * rc, axis=-1) < 1e-6
    ok = exact & (factor > FACTOR_RANGE[0]) & (factor < FACTOR_RANGE[1])
    ok[:, np.asarray(clean.skeleton.fixed)] = False
    if lost is not None:
        ok[lost] = False
    target = np.log(np.clip(factor, *FACTOR_RANGE))
    return target.astype(np.float32), np.where(ok, np.minimum(np.sqrt(norm2), 2.0), 0.0).astype(np.float32)
