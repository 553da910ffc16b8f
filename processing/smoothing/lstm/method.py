"""The ``"lstm"`` smoothing method: a Motion through a checkpoint's network (and its post filter, if any)."""

from __future__ import annotations

from pathlib import Path

from processing.motion import Motion
from processing.smoothing.lstm.checkpoint import load_cached
from processing.smoothing.lstm.infer import denoise

__all__ = ["smooth_with_checkpoint", "find_checkpoint"]

# The repository root, where the committed models/ live: processing/smoothing/lstm/method.py -> 3 levels up.
_PROJECT = Path(__file__).resolve().parents[3]


def find_checkpoint(checkpoint: str | Path) -> Path:
    """``checkpoint`` as given if it exists, else a relative path looked up under the project root."""
    p = Path(checkpoint)
    if p.is_file() or p.is_absolute():
        return p
    candidate = _PROJECT / p
    return candidate if candidate.is_file() else p


def smooth_with_checkpoint(motion: Motion, checkpoint: str | Path) -> Motion:
    """Smooth ``motion``'s rotations with the network in ``checkpoint``.

    Parameters
    ----------
    motion : Motion, rotations (T, J, 4), any T >= 1
    checkpoint : path of a ``.pt`` file from ``jitterlab train-lstm``

    Returns
    -------
    Motion with smoothed rotations (T, J, 4); translation and metadata unchanged.

    Raises
    ------
    FileNotFoundError : no such checkpoint; ValueError : corrupt checkpoint, or one for another skeleton.
    """
    ckpt = load_cached(find_checkpoint(checkpoint))
    ckpt.check_skeleton(motion.skeleton, where=f"motion {motion.clip or motion.source or ''}".rstrip())
    out = motion.replace(rotations=denoise(ckpt.net, ckpt.model, motion))
    if ckpt.post_filter:
        from processing.smoothing import smooth

        out = smooth(out, ckpt.post_filter["method"], **ckpt.post_filter.get("params", {}))
    return out
