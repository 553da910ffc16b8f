"""Held poses: frames where a tracker that lost its subject repeats the last pose, filled by interpolation.

A pose estimator (or a tracker) that loses its subject for a few frames outputs the last pose it had until it
finds the subject again (jitterlab's ``dropout`` noise, :mod:`processing.noise_model`). Such a frame equals the
one before it exactly, every joint's rotation and the root's translation: measured motion never does (its
noise alone moves every number). A filter sees a hold and the jump after it as motion and smooths it into a
ramp that starts late; the frames carry no information, so they are treated as missing instead and filled
by interpolating between the last frame before the hold and the first after it, as motion-capture software
fills gaps: each joint's rotation along the shortest arc (slerp), the translation linearly. A hold that lasts
to the clip's end has nothing after it and is left as it is.

A clip whose subject truly stands still, frame for frame identical (a keyframed pose), is filled the same
way: between two identical poses interpolation changes nothing, and where the pose then starts to move, the
first step is spread over the held frames (an error of at most that one step).
"""

from __future__ import annotations

import numpy as np

from processing import rotations as rot
from processing.motion import Motion

__all__ = ["repeated", "held_frames", "fill_holds"]


def repeated(*arrays: np.ndarray) -> np.ndarray:
    """(T,) bool: frames equal to the frame before them in every number of every array (each (T, ...))."""
    held = np.zeros(len(arrays[0]), dtype=bool)
    held[1:] = np.logical_and.reduce([np.all((a[1:] == a[:-1]).reshape(len(a) - 1, -1), axis=1) for a in arrays])
    return held


def held_frames(motion: Motion) -> np.ndarray:
    """(T,) bool: frames equal to the frame before them in every rotation (T, J, 4) and the translation (T, 3)."""
    return repeated(motion.rotations, motion.translation)


def fill_holds(motion: Motion) -> Motion:
    """``motion`` with its held frames (:func:`held_frames`) interpolated between the frames either side.

    Parameters
    ----------
    motion : Motion, rotations (T, J, 4), translation (T, 3)

    Returns
    -------
    Motion: held frames with a later frame that differs replaced, rotations by slerp and translation
    linearly, at the frame's place in time between the last frame before the hold and the first after it;
    every other frame unchanged (the same object when nothing is held). A filled rotation stays on the
    hemisphere of the frame before the hold, so an unrolled clip stays unrolled.
    """
    held = held_frames(motion)
    if not held.any():
        return motion
    n_frames = motion.n_frames
    frame = np.arange(n_frames)
    before = np.maximum.accumulate(np.where(held, 0, frame))
    after = np.minimum.accumulate(np.where(held, n_frames, frame)[::-1])[::-1]
    fill = held & (after < n_frames)
    if not fill.any():
        return motion
    a, b = before[fill], after[fill]
    w = (frame[fill] - a) / (b - a)
    q, translation = motion.rotations, motion.translation
    arc = rot.quat_to_rotvec(rot.quat_multiply(rot.quat_conjugate(q[a]), q[b]))  # (F, J, 3), angle <= pi
    rotations, moved = q.copy(), translation.copy()
    rotations[fill] = rot.normalise(rot.quat_multiply(q[a], rot.rotvec_to_quat(arc * w[:, None, None])))
    moved[fill] = translation[a] + (translation[b] - translation[a]) * w[:, None]
    return motion.replace(rotations=rotations, translation=moved)
