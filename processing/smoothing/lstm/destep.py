"""Finding and undoing limb-distortion runs: the part of the default smoother that sees the runs.

The ``final`` noise (``processing.noise``, thesis eq. 3.5) multiplies a joint's rotation vector by one factor
beta for a run of frames, so its log-length ``l(t) = log |r(t)|`` is the clean one plus ``log beta`` inside the
run: a run begins with a step of ``+log beta`` between two frames and ends with one of ``-log beta``. No
filter can undo a scale held for tens of frames, but the two steps are visible in the signal. Per joint (the
root in the clip's heading frame, as the noise has it):

1. the step of ``l`` between frames, minus the median step of the 7 frames around it (the motion's own change);
2. a candidate run edge where that step is a local maximum in size, larger than ``tau`` and than ``k`` times the
   step that jitter alone gives (``sqrt(2) jitter / |r|``), where ``|r| > min_length``, and where the rotation
   vector's own step (minus its local median) is mostly along the vector (``tangential < ratio * radial + 3
   jitter``): a distortion changes the length and not the direction;
3. two consecutive edges of one joint make a run when their steps have opposite signs and cancel to within
   ``tolerance`` of the larger; the run's factor is ``exp((s_start - s_end) / 2)``, the mean of both ends'
   estimates, and the run's frames are divided by it. An edge that finds no partner changes nothing.

Before that, frames whose rotation is far (``outlier`` rad) from both neighbours', the ``initial`` model's
corrupted frames, are replaced by interpolating their joint's nearest good frames.

Every operation is vectorised over frames and joints; the run edges of all joints are paired in one pass over
the flattened list. The parameters were chosen on the training split (models/README.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

from processing import rotations as rot
from processing.motion import Motion
from processing.noise import clip_heading

__all__ = ["DestepParams", "EdgeTerms", "edge_terms", "run_levels", "outlier_mask", "replace_outliers", "destep"]

# Frames of the median that estimates the motion's own step around each frame.
TREND_FRAMES = 7



@dataclass(frozen=True)
class DestepParams:
    """Thresholds of :func:`run_levels` (see the module docstring); defaults chosen on the training split."""

    tau: float = 0.06  # smallest |log beta| step taken as a run edge
    min_length: float = 0.15  # rad: shorter rotation vectors give no reliable log-length
    k: float = 5.0  # edge step over the step jitter alone gives
    jitter: float = 0.01  # rad: the jitter's sigma per component (the noise model's mean)
    ratio: float = 0.3  # largest tangential / radial step of an edge
    tolerance: float = 0.25  # how well the two edges of a run must cancel
    outlier: float = 1.0  # rad: a frame this far from both neighbours' rotations is an outlier (0: off)

    def to_dict(self) -> dict[str, float]:
        return {name: float(getattr(self, name)) for name in self.__dataclass_fields__}

    @classmethod
    def from_dict(cls, data: dict[str, float] | None) -> DestepParams:
        data = data or {}
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise ValueError(f"destep has unknown parameter(s) {unknown}; known: {sorted(cls.__dataclass_fields__)}")
        out = cls(**data)
        for name in cls.__dataclass_fields__:
            if not (np.isfinite(getattr(out, name)) and getattr(out, name) >= 0):
                raise ValueError(f"destep.{name} must be a number >= 0, got {getattr(out, name)!r}")
        return out


@dataclass(frozen=True)
class EdgeTerms:
    """What a run edge shows per frame and joint, each (T, J): the step of the log-length minus its local median
    (``spike``), the vector's own detrended step along it (``radial``) and across it (``tangential``), and the
    shorter of the two lengths the step joins (``shorter``)."""

    spike: np.ndarray
    radial: np.ndarray
    tangential: np.ndarray
    shorter: np.ndarray


def edge_terms(r: np.ndarray) -> EdgeTerms:
    """:class:`EdgeTerms` of rotation vectors ``r`` (T, J, 3); frame 0 has no step (0)."""
    length = np.linalg.norm(r, axis=-1)
    log_len = np.log(np.maximum(length, 1e-9))
    step = np.zeros_like(log_len)
    step[1:] = np.diff(log_len, axis=0)
    spike = step - median_filter(step, size=(TREND_FRAMES, 1), mode="nearest")
    dr = np.zeros_like(r)
    dr[1:] = np.diff(r, axis=0)
    e = dr - median_filter(dr, size=(TREND_FRAMES, 1, 1), mode="nearest")
    unit = r / np.maximum(length, 1e-9)[..., None]
    radial = np.sum(e * unit, axis=-1)
    tangential = np.linalg.norm(e - radial[..., None] * unit, axis=-1)
    shorter = np.minimum(length, np.concatenate([length[:1], length[:-1]]))
    return EdgeTerms(spike, radial, tangential, shorter)


def run_levels(r: np.ndarray, p: DestepParams) -> np.ndarray:
    """The log-factor of the detected distortion runs per frame and joint, 0 outside them.

    Parameters
    ----------
    r : ndarray, shape (T, J, 3)
        Rotation vectors, angle in [0, pi] (the noise model's coordinates).
    p : DestepParams

    Returns
    -------
    ndarray, shape (T, J): ``log beta`` estimated for the frames of each detected run.
    """
    n_frames, n_joints = r.shape[:2]
    terms = edge_terms(r)
    spike, radial, tangential, shorter = terms.spike, terms.radial, terms.tangential, terms.shorter
    size = np.abs(spike)
    padded = np.pad(size, ((1, 1), (0, 0)))
    edge = ((shorter > p.min_length) & (size > np.maximum(p.tau, p.k * np.sqrt(2) * p.jitter
                                                           / np.maximum(shorter, 1e-9)))
            & (size >= padded[:-2]) & (size >= padded[2:]) & (tangential < p.ratio * np.abs(radial) + 3 * p.jitter))
    # All edges, joint by joint in time order; a run is an edge and the next edge of the same joint.
    joint, frame = np.nonzero(edge.T)
    s = spike[frame, joint]
    same = joint[1:] == joint[:-1]
    cancel = (np.sign(s[1:]) != np.sign(s[:-1])) & (np.abs(s[1:] + s[:-1])
                                                     < p.tolerance * np.maximum(np.abs(s[1:]), np.abs(s[:-1])))
    pair = same & cancel
    # Where pairs chain (edges a-b and b-c both qualify), b can end only one run: keep a pair only when the
    # pair before it was not kept, which for chains of two is the first pair (the earlier run).
    keep = pair & ~np.concatenate([[False], pair[:-1]])
    start, end, value = frame[:-1][keep], frame[1:][keep], 0.5 * (s[:-1] - s[1:])[keep]
    delta = np.zeros((n_frames + 1, n_joints))
    np.add.at(delta, (start, joint[:-1][keep]), value)
    np.add.at(delta, (end, joint[:-1][keep]), -value)
    return np.cumsum(delta, axis=0)[:n_frames]


def outlier_mask(q: np.ndarray, limit: float) -> np.ndarray:
    """(T, J) bool: frames of rotations ``q`` (T, J, 4) more than ``limit`` rad from both neighbours'
    (:func:`replace_outliers`); none when ``limit`` is 0 or the clip is shorter than 3 frames."""
    bad = np.zeros(q.shape[:2], dtype=bool)
    if limit <= 0 or q.shape[0] < 3:
        return bad
    angle = 2.0 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0.0, 1.0))  # (T - 1, J)
    far = angle > limit
    bad[1:-1] = far[:-1] & far[1:]
    bad[0], bad[-1] = far[0] & bad[1], far[-1] & bad[-2]  # an end frame only as part of a corrupted stretch
    return bad


def replace_outliers(q: np.ndarray, r: np.ndarray, limit: float) -> np.ndarray:
    """``r`` (T, J, 3) with outlier frames replaced by the linear interpolation of their joint's nearest good
    frames.

    A frame is an outlier when its rotation ``q`` (T, J, 4) is more than ``limit`` rad from both neighbours'
    (the ``initial`` model's corrupted frames, each off by about 1.6 rad on its own): a motion moves less than
    that in one frame, a distortion run changes a joint once at each edge, and the angle between rotations
    does not see the jump of a rotation vector whose hemisphere anchors again near pi.
    """
    n_frames = r.shape[0]
    bad = outlier_mask(q, limit)
    if not bad.any():
        return r
    frames = np.arange(n_frames)[:, None]
    before = np.maximum.accumulate(np.where(bad, -1, frames), axis=0)
    after = np.flip(np.minimum.accumulate(np.flip(np.where(bad, n_frames, frames), 0), axis=0), 0)
    lo, hi = np.where(before < 0, after, before), np.where(after >= n_frames, before, after)
    lo, hi = np.clip(lo, 0, n_frames - 1), np.clip(hi, 0, n_frames - 1)
    w = np.where(hi > lo, (frames - lo) / np.maximum(hi - lo, 1), 0.0)[..., None]
    joints = np.arange(r.shape[1])[None, :]
    fill = r[lo, joints] * (1 - w) + r[hi, joints] * w
    return np.where(bad[..., None], fill, r)


def destep(motion: Motion, params: dict[str, float] | None = None) -> Motion:
    """``motion`` with its detected distortion runs divided out (root in the clip's heading frame).

    Parameters
    ----------
    motion : Motion, rotations (T, J, 4)
    params : overrides of :class:`DestepParams`

    Returns
    -------
    Motion, same shapes; fixed joints and translation unchanged.
    """
    p = DestepParams.from_dict(params)
    heading = clip_heading(motion.rotations[:, 0])
    q = motion.rotations.copy()
    q[:, 0] = rot.quat_multiply(rot.quat_conjugate(heading), q[:, 0])
    # The noise's own coordinates: canonical rotation vectors (angle in [0, pi]), where a run is an exact scale.
    # (The hemisphere-aligned vectors re-anchor near pi with a jump of the length, which would pass for an edge.)
    r = replace_outliers(q, rot.quat_to_rotvec(q), p.outlier)
    moving = ~np.asarray(motion.skeleton.fixed)
    levels = np.zeros(r.shape[:2])
    levels[:, moving] = run_levels(r[:, moving], p)
    out = rot.rotvec_to_quat(r * np.exp(-levels)[..., None])
    out[:, 0] = rot.quat_multiply(heading, out[:, 0])
    out[:, ~moving] = motion.rotations[:, ~moving]
    return motion.replace(rotations=rot.normalise(rot.unroll(out, axis=0)))
