"""Motions from files in a set: a method's output computed elsewhere (``source:``) and real estimator output
(``noisy: {source: ...}``), checked against the set's clip and brought onto its frames.

A file must be on the clip's skeleton (joint names and parents; offsets within a millimetre). A method's output
must have the clip's fps; an estimator's output may have another fps and is resampled onto the clip's frames
by slerp (rotations) and linear interpolation (translation), after shifting it by ``offset`` frames of its own.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from processing import rotations as rot
from processing.motion import Motion

if TYPE_CHECKING:
    from processing.stimuli.plan import SetPlan

__all__ = ["align_noisy", "check_skeleton", "cut_frames", "cut_motion", "resample", "source_frames"]


def check_skeleton(file: str, motion: Motion, clip: str, reference: Motion) -> None:
    """``ValueError`` naming both sides when ``motion`` is not on ``reference``'s skeleton."""
    a, b = motion.skeleton, reference.skeleton
    if a.joint_names != b.joint_names or not np.array_equal(a.parents, b.parents):
        raise ValueError(f"{file!r} is on skeleton {a.name!r} ({a.n_joints} joints), clip {clip!r} on {b.name!r} "
                         f"({b.n_joints} joints): a variant must be on the clip's skeleton")
    worst = float(np.abs(a.offsets - b.offsets).max())
    if worst > 1e-3:
        raise ValueError(f"{file!r} has bone offsets up to {worst * 1000:.1f} mm from clip {clip!r}'s: not the same "
                         "body")


def cut_motion(plan_cut: tuple[str, int, int], clip: Motion) -> Motion:
    """A set's frames of ``clip`` as they are: ``("slice", start, stop)`` or ``("tile", n_frames, 0)`` (looping)."""
    kind, a, b = plan_cut
    return clip.slice(a, b) if kind == "slice" else clip.tile(a / clip.fps)


def cut_frames(plan_cut: tuple[str, int, int], clip_frames: int) -> tuple[int, int] | None:
    """The clip frames ``[start, stop)`` a set shows, or None when it tiles a loop beyond the clip."""
    kind, a, b = plan_cut
    if kind == "slice":
        return a, b
    return (0, a) if a <= clip_frames else None


def source_frames(file: str, motion: Motion, clip: str, clip_motion: Motion, cut: tuple[str, int, int],
                  n_frames: int, frames: tuple[int, int] | None) -> tuple[int, int]:
    """Which frames ``[start, stop)`` of a method's output file show the set's ``n_frames`` frames.

    The file may hold exactly the set's frames, the whole clip (then the set's cut applies to it too) or any
    length with ``frames`` saying which of its frames are the set's. ``ValueError`` names both sides otherwise.
    """
    check_skeleton(file, motion, clip, clip_motion)
    theirs = f"{file!r} has {motion.n_frames} frames at {motion.fps:g} fps"
    ours = (f"the set shows {n_frames} frames of clip {clip!r} ({clip_motion.n_frames} frames at "
            f"{clip_motion.fps:g} fps)")
    if abs(motion.fps - clip_motion.fps) > 1e-6 * clip_motion.fps:
        raise ValueError(f"{theirs}, {ours}: a method's output must have the clip's fps")
    if frames is not None:
        start, stop = frames
        if stop - start != n_frames or stop > motion.n_frames:
            raise ValueError(f"{theirs}; frames [{start}, {stop}) of it are not the {n_frames} frames {ours[4:]}")
        return start, stop
    if motion.n_frames == n_frames:
        return 0, n_frames
    shown = cut_frames(cut, clip_motion.n_frames)
    if motion.n_frames == clip_motion.n_frames and shown is not None:
        return shown
    raise ValueError(f"{theirs}, {ours}: give the file the set's frames, the whole clip, or say which of its "
                     "frames are the set's with frames: [start, stop)")


def resample(motion: Motion, times: np.ndarray) -> Motion:
    """``motion`` at ``times`` seconds (from its frame 0): slerp between the two nearest frames, translation
    interpolated linearly. ``times`` (N,) must lie within ``[0, (T - 1) / fps]``."""
    t = np.asarray(times, dtype=np.float64) * motion.fps
    last = motion.n_frames - 1
    if t.size == 0 or t.min() < -1e-9 or t.max() > last + 1e-9:
        raise ValueError(f"times must lie within the motion's {motion.n_frames} frames")
    t = np.clip(t, 0.0, last)
    lo = np.minimum(np.floor(t).astype(np.int64), max(last - 1, 0))
    hi = np.minimum(lo + 1, last)
    u = (t - lo)[:, None]  # (N, 1)
    q = rot.unroll(motion.rotations, axis=0)  # neighbours on the same hemisphere: the short arc
    rel = rot.quat_multiply(rot.quat_conjugate(q[lo]), q[hi])  # (N, J, 4)
    step = rot.rotvec_to_quat(rot.quat_to_rotvec(rel) * u[..., None])
    rotations = rot.normalise(rot.quat_multiply(q[lo], step))
    translation = motion.translation[lo] * (1.0 - u) + motion.translation[hi] * u
    return motion.replace(rotations=rot.unroll(rotations, axis=0), translation=translation, fps=motion.fps)


def align_noisy(file: str, noisy: Motion, clip: str, clip_motion: Motion, offset: int, start: int,
                stop: int) -> tuple[Motion, str | None]:
    """Clip frames ``[start, stop)`` of an estimator's output whose frame ``offset`` (its own fps) is clip frame 0.

    Returns the motion at the clip's fps and how it was resampled (None: same fps, whole frames taken as they
    are). ``ValueError`` naming both sides when the file is on another skeleton or does not cover the frames.
    """
    check_skeleton(file, noisy, clip, clip_motion)
    fps = clip_motion.fps
    # Clip frame i is at i / fps seconds; in the file that is offset / fps_file + i / fps.
    times = offset / noisy.fps + np.arange(start, stop) / fps
    end = (noisy.n_frames - 1) / noisy.fps
    if times[0] < -1e-9 or times[-1] > end + 1e-9:
        first = -offset * fps / noisy.fps
        covers = f"[{max(first, 0):g}, {min(first + end * fps, clip_motion.n_frames - 1) + 1:g})"
        raise ValueError(f"{file!r} ({noisy.n_frames} frames at {noisy.fps:g} fps, offset {offset}) covers clip "
                         f"{clip!r}'s frames {covers}; the set shows [{start}, {stop})")
    if abs(noisy.fps - fps) <= 1e-6 * fps:
        idx = offset + np.arange(start, stop)  # whole frames: nothing interpolated
        return noisy.replace(rotations=noisy.rotations[idx], translation=noisy.translation[idx], fps=fps), None
    return resample(noisy, times).replace(fps=fps), f"slerp from {noisy.fps:g} fps to {fps:g} fps"


def noisy_key(plan: SetPlan) -> dict[str, Any]:
    """What key.json says about a set's real noisy input."""
    info = dict(plan.noisy or {})
    return {"source": info.get("file"), "sha256": info.get("sha256"), "offset": info.get("offset"),
            "fps": info.get("fps"), "resampled": info.get("resampled")}
