"""Augmentations of a clean clip before noise is added: each gives another plausible motion of the same body.

The embedded DeepMimic data are 15 short clips, far less than the thesis's 10 000 BEDLAM sequences (3.1.2), so
the training set is multiplied: left-right mirroring, a turn about the vertical axis, time resampling (the same
movement faster or slower) and tiling of looping clips. Noise is drawn afterwards, so its statistics stay those
of the noise model.
"""

from __future__ import annotations

import numpy as np

from processing import rotations as rot
from processing.motion import Motion

__all__ = ["mirror", "turn", "resample", "augment"]


def mirror(motion: Motion) -> Motion:
    """The motion reflected through the body's sagittal plane, left and right joints swapped.

    A reflection ``M`` (the lateral axis negated) maps a rotation ``R`` to ``M R M``, which for a quaternion keeps
    the lateral component of its vector part and negates the other two.
    """
    sk = motion.skeleton
    flip = -np.ones(4)
    flip[sk.lateral] = 1.0
    flip[3] = 1.0
    q = motion.rotations[:, sk.mirror_map()] * flip
    t = motion.translation.copy()
    t[:, sk.lateral] *= -1.0
    return motion.replace(rotations=q, translation=t)


def turn(motion: Motion, angle: float, up: int = 1) -> Motion:
    """The motion turned by ``angle`` radians about the vertical axis (index ``up``) through the origin."""
    axis = np.zeros(3)
    axis[up] = angle
    yaw = rot.rotvec_to_quat(axis)
    q = motion.rotations.copy()
    q[:, 0] = rot.quat_multiply(yaw, q[:, 0])
    t = motion.translation @ rot.quat_to_matrix(yaw).T
    return motion.replace(rotations=rot.normalise(q), translation=t)


def resample(motion: Motion, speed: float) -> Motion:
    """The movement played ``speed`` times as fast at the same frame rate.

    Frame ``k`` of the result is the pose at source time ``k * speed`` frames, interpolated between its two
    neighbours: linearly for the translation, normalised linear interpolation (nlerp) of the time-unrolled
    quaternions for the rotations, which at the small steps between frames is within 1e-4 rad of slerp.
    """
    if not (np.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be a positive number, got {speed!r}")
    n = motion.n_frames
    n_out = int(np.floor((n - 1) / speed)) + 1
    src = np.arange(n_out) * speed
    lo = np.minimum(np.floor(src).astype(np.int64), n - 1)
    hi = np.minimum(lo + 1, n - 1)
    a = (src - lo)[:, None]
    q = rot.unroll(motion.rotations, axis=0)
    qi = q[lo] * (1 - a[..., None]) + q[hi] * a[..., None]
    ti = motion.translation[lo] * (1 - a) + motion.translation[hi] * a
    return motion.replace(rotations=rot.normalise(qi), translation=ti, loop=False)


def augment(motion: Motion, rng: np.random.Generator, *, mirror_p: float, yaw: bool,
            speed: tuple[float, float] | None, tile_seconds: float) -> Motion:
    """One random augmentation of ``motion``; every choice is drawn from ``rng``, in a fixed order.

    Parameters
    ----------
    motion : Motion, T frames
    rng : numpy Generator, the only source of randomness
    mirror_p : probability of mirroring (0 never, 0.5 half the time)
    yaw : turn by an angle uniform in [0, 2 pi)
    speed : (low, high): resample at a speed log-uniform in that range; None keeps the timing
    tile_seconds : a looping clip is first tiled to this duration (0: not tiled)
    """
    # Draw everything first, so that a disabled augmentation does not shift the stream of the others.
    do_mirror = rng.random() < mirror_p
    angle = rng.uniform(0.0, 2 * np.pi)
    u = rng.random()
    factor = float(np.exp(np.log(speed[0]) + u * (np.log(speed[1]) - np.log(speed[0])))) if speed else 1.0
    out = motion
    if tile_seconds > 0 and motion.loop and motion.duration < tile_seconds:
        out = out.tile(tile_seconds)
    if factor != 1.0:
        out = resample(out, factor)
    if do_mirror:
        out = mirror(out)
    if yaw:
        out = turn(out, angle)
    return out
