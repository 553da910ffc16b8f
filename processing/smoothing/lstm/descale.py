"""The learned run removal's numpy side: what the scale network reads, how its output is applied, its target.

The ``final`` noise multiplies a joint's rotation vector by one factor beta for a run of frames
(:mod:`processing.smoothing.lstm.destep`); the hand-made run removal finds a run only where both of its edges
are clear steps, which on the test split is about a quarter of the distorted frames (models/README.md). The
scale network (:mod:`processing.training.scalenet`) instead predicts, per joint and frame, the log-factor
``log beta`` (0 outside runs) as a correction of the hand-made estimate, and is trained on the true factor,
which the noise gives exactly: the same seed with the jitter switched off is the clean rotation vectors scaled
by beta (every random draw is made either way, so the runs and factors are the same).

Per joint and frame the network reads five numbers that do not depend on the pose itself (so a network trained on a
few clips cannot learn their poses by heart): the frame-to-frame step of the rotation vector along the vector
(radial) and across it (tangential), the log-length ``log(|r| + 0.05)`` and its step, and a first estimate of
the log-factor, which its output corrects: the hand-made run removal's, or with a ``run_model`` (the DeepMimic
default since round 17) the posterior mean of :mod:`processing.smoothing.lstm.runmodel` (the training target
is in :mod:`processing.training.scale_targets`). Everything is in the
noise's own coordinates: canonical rotation vectors (angle in [0, pi]), the root relative to the clip's mean
heading, the ``initial`` model's corrupted frames interpolated
(:func:`processing.smoothing.lstm.destep.replace_outliers`) first.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from processing import rotations as rot
from processing.motion import Motion
from processing.noise import clip_heading
from processing.smoothing.holds import repeated
from processing.smoothing.lstm.destep import DestepParams, outlier_mask, replace_outliers, run_levels

__all__ = ["INPUTS", "LEVEL_CHANNEL", "LEVEL_GAIN", "TARGET_RANGE", "ROOT_FADE_FRAMES", "ScaleInput", "scale_input",
           "first_estimate",
           "resumed", "bound_logscale", "fade_root", "apply_logscale", "canonical_local", "FACTOR_RANGE"]

# Numbers per joint and frame; the channel holding the hand-made log-factor (times LEVEL_GAIN), which the
# network's output corrects.
INPUTS = 5
LEVEL_CHANNEL = 4
# Gains that bring each channel to the order of one: steps of a few hundredths of a radian, log-factors of 0.3.
STEP_GAIN, LOG_STEP_GAIN, LEVEL_GAIN = 10.0, 3.0, 3.0
# Radians added to a length before its log: jitter (0.01 rad) makes shorter lengths meaningless.
LOG_FLOOR = 0.05
# A training frame is scored only where the noise-free noisy vector is the clean one times a factor in this
# range: not at frames scaled past pi (the canonical vector flips), corrupted or held frames.
FACTOR_RANGE = (0.3, 3.0)
# The log-factors the exact training targets take (the scored joint-frames of one epoch of the default training's
# draws, 3.0 M of 5.2 M: every noise of the mix, distortion sd 0.5 included): from -1.2040 (log 0.3, the floor
# of FACTOR_RANGE) to 1.0035. The hand-made estimate alone reaches -2.34 and 1.88 on the same draws.
TARGET_RANGE = (-1.2040, 1.0035)
# fade_root takes each frame's weight as the smallest within this many frames around it: the canonical vector
# jumps where the angle passes pi, and the windowed network's output is wrong a few frames either side of that.
ROOT_FADE_FRAMES = 9


@dataclass(frozen=True)
class ScaleInput:
    """A noisy motion in the noise's coordinates and the network's input for it.

    Attributes
    ----------
    features : ndarray, shape (T, J * INPUTS) float32
    rotvecs : ndarray, shape (T, J, 3): canonical rotation vectors, root in the heading frame, outliers replaced
    heading : ndarray, shape (4,): the noisy clip's mean heading
    levels : ndarray, shape (T, J): the hand-made run removal's log-factor
    """

    features: np.ndarray
    rotvecs: np.ndarray
    heading: np.ndarray
    levels: np.ndarray


def canonical_local(motion: Motion, heading: np.ndarray) -> np.ndarray:
    q = motion.rotations.copy()
    q[:, 0] = rot.quat_multiply(rot.quat_conjugate(heading), q[:, 0])
    return q


def scale_input(motion: Motion, params: dict[str, float] | None = None,
                run_model: dict[str, int | float] | None = None) -> ScaleInput:
    """The scale network's input for ``motion`` (rotations (T, J, 4)); ``params`` as for ``destep``.

    ``run_model``: None, the level channel is the hand-made run removal's (:func:`destep.run_levels`); a dict
    (``{}`` for the defaults), the posterior mean of :func:`processing.smoothing.lstm.runmodel.run_posterior`
    with those :class:`~processing.smoothing.lstm.runmodel.RunModelParams`.
    """
    p = DestepParams.from_dict(params)
    heading = clip_heading(motion.rotations[:, 0])
    q = canonical_local(motion, heading)
    r = replace_outliers(q, rot.quat_to_rotvec(q), p.outlier)
    moving = ~np.asarray(motion.skeleton.fixed)
    levels = np.zeros(r.shape[:2])
    if run_model is None:
        levels[:, moving] = run_levels(r[:, moving], p)
    else:
        from processing.smoothing.lstm.runmodel import RunModelParams, run_posterior

        rm = RunModelParams.from_dict(run_model)
        bad = outlier_mask(q, rm.unseen_angle) | resumed(q[:, moving])[:, None]
        levels[:, moving] = run_posterior(r[:, moving], bad[:, moving], rm)
    length = np.linalg.norm(r, axis=-1)
    log_len = np.log(length + LOG_FLOOR)
    step = np.zeros_like(r)
    step[1:] = np.diff(r, axis=0)
    log_step = np.zeros_like(log_len)
    log_step[1:] = np.diff(log_len, axis=0)
    unit = r / np.maximum(length, 1e-9)[..., None]
    radial = np.sum(step * unit, axis=-1)
    tangential = np.linalg.norm(step - radial[..., None] * unit, axis=-1)
    feats = np.stack([STEP_GAIN * radial, STEP_GAIN * tangential, log_len, LOG_STEP_GAIN * log_step,
                      LEVEL_GAIN * levels], axis=-1)  # (T, J, INPUTS); LEVEL_CHANNEL last
    return ScaleInput(np.ascontiguousarray(feats.reshape(len(r), -1), dtype=np.float32), r, heading, levels)


def first_estimate(windows: np.ndarray, per_joint: bool) -> np.ndarray:
    """A scale network's output when its correction is zero: the first estimate its windows carry.

    What the network computes when its head is zero (``zero_correction`` in an exported file's metadata,
    :func:`processing.training.model.correction_is_zero`), in the same float32 arithmetic (one division by
    :data:`LEVEL_GAIN`, and ``+ 0`` so that a negative zero comes out as the graph's), so without running it.

    Parameters
    ----------
    windows : ndarray, shape (N, L, J * INPUTS), or (N, L, F) with ``per_joint`` (one joint's features, the
        any-skeleton network's), float32
    per_joint : bool

    Returns
    -------
    ndarray, shape (N, L, J), or (N, L) with ``per_joint``, float32
    """
    windows = np.asarray(windows, dtype=np.float32)
    level = windows[..., LEVEL_CHANNEL] if per_joint else windows[..., LEVEL_CHANNEL::INPUTS]
    return level / np.float32(LEVEL_GAIN) + np.float32(0.0)


def resumed(q: np.ndarray) -> np.ndarray:
    """(T,) bool: frames where a held pose ends, the first frame that differs after one or more frames exactly
    equal to the frame before them (rotations ``q`` (T, J, 4), all joints): a tracker that lost its subject
    repeats the last pose, and the step where it finds the subject again is the motion of the frames it
    missed, not a run's edge."""
    held = repeated(q)
    out = np.zeros(len(q), dtype=bool)
    out[1:] = held[:-1] & ~held[1:]
    return out


def bound_logscale(logscale: np.ndarray, levels: np.ndarray,
                   bounds: tuple[float, float] = TARGET_RANGE) -> np.ndarray:
    """The network's log-factors with its correction bounded: never past ``bounds`` unless the hand-made
    estimate already is, and then no further from them than it.

    Parameters
    ----------
    logscale : ndarray, shape (T, J)
        The network's output: the hand-made log-factor plus its correction.
    levels : ndarray, shape (T, J)
        The hand-made log-factor (:attr:`ScaleInput.levels`).
    bounds : (low, high)
        The log-factors a correction may reach, ``low <= 0 <= high``; default :data:`TARGET_RANGE`.

    Returns
    -------
    ndarray, shape (T, J): ``logscale`` clipped to ``[min(low, levels), max(high, levels)]`` per joint and frame.
    """
    low, high = bounds
    if not low <= 0.0 <= high:
        raise ValueError(f"bounds must satisfy low <= 0 <= high, got {bounds!r}")
    logscale = np.asarray(logscale, dtype=np.float64)
    levels = np.asarray(levels, dtype=np.float64)
    if logscale.shape != levels.shape or logscale.ndim != 2:
        raise ValueError(f"logscale and levels must both be (T, J), got {logscale.shape} and {levels.shape}")
    return np.clip(logscale, np.minimum(low, levels), np.maximum(high, levels))


def fade_root(logscale: np.ndarray, levels: np.ndarray, angle: np.ndarray, fade: Sequence[float],
              frames: int = ROOT_FADE_FRAMES) -> np.ndarray:
    """The root's log-factor: the network's where the root's angle is small, the hand-made one near pi.

    Parameters
    ----------
    logscale, levels : ndarray, shape (T,)
        The network's log-factor of the root and the hand-made run removal's.
    angle : ndarray, shape (T,)
        The root's rotation angle in the heading frame, radians in [0, pi] (``|ScaleInput.rotvecs[:, 0]|``).
    fade : (low, high)
        Below ``low`` the network's factor is kept, above ``high`` the hand-made one, linearly in between.
    frames : int
        Odd; each frame's weight is the smallest in the ``frames`` frames centred on it.

    Returns
    -------
    ndarray, shape (T,): ``levels + w (logscale - levels)``, ``w`` in [0, 1].
    """
    from scipy.ndimage import minimum_filter1d

    if len(fade) != 2 or not fade[0] < fade[1]:
        raise ValueError(f"fade must be (low, high) with low < high, got {fade!r}")
    if not (isinstance(frames, int) and frames >= 1 and frames % 2 == 1):
        raise ValueError(f"frames must be an odd positive integer, got {frames!r}")
    low, high = float(fade[0]), float(fade[1])
    logscale, levels, angle = (np.asarray(a, dtype=np.float64) for a in (logscale, levels, angle))
    if not logscale.shape == levels.shape == angle.shape or logscale.ndim != 1:
        raise ValueError(f"logscale, levels and angle must all be (T,), got {logscale.shape}, {levels.shape} and "
                         f"{angle.shape}")
    weight = minimum_filter1d(np.clip((high - angle) / (high - low), 0.0, 1.0), frames, mode="nearest")
    return levels + weight * (logscale - levels)


def apply_logscale(motion: Motion, inp: ScaleInput, logscale: np.ndarray) -> Motion:
    """``motion`` with each joint's rotation vector divided by ``exp(logscale)`` (T, J), turned back from the
    heading frame; fixed joints and translation unchanged."""
    out = rot.rotvec_to_quat(inp.rotvecs * np.exp(-logscale)[..., None])
    out[:, 0] = rot.quat_multiply(inp.heading, out[:, 0])
    fixed = np.asarray(motion.skeleton.fixed)
    out[:, fixed] = motion.rotations[:, fixed]
    return motion.replace(rotations=rot.normalise(rot.unroll(out, axis=0)))
