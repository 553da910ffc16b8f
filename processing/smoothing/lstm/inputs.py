"""What a network reads: a (noisy) motion turned into its heading frame and into features, for training and
inference alike (numpy and scipy only)."""

from __future__ import annotations

import numpy as np

from processing import rotations as rot
from processing.motion import Motion
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.features import encode

__all__ = ["heading_of", "turned_root", "network_input"]


def heading_of(motion: Motion, model: ModelConfig) -> np.ndarray:
    """The rotation (4,) the network's root is taken relative to: the clip's mean heading, or the identity."""
    from processing.noise import clip_heading

    return clip_heading(motion.rotations[:, 0]) if model.heading_frame else rot.IDENTITY.copy()


def turned_root(motion: Motion, turn: np.ndarray) -> Motion:
    """``motion`` with its root rotation left-multiplied by the unit quaternion ``turn`` (4,)."""
    q = motion.rotations.copy()
    q[:, 0] = rot.quat_multiply(turn, q[:, 0])
    return motion.replace(rotations=rot.normalise(q))


def network_input(motion: Motion, model: ModelConfig) -> np.ndarray:
    """The network's input for a (noisy) motion, shape (T, C * F) float32.

    Features of the time-unrolled rotations, then those of each of ``model.filters``' outputs, one block each;
    with ``model.destep`` the filters see the motion with its detected distortion runs divided out (by the
    hand-made removal, or with ``model.run_model`` by the run model's posterior mean factor).
    """
    blocks = [motion]
    if model.filters:
        from processing.smoothing import smooth

        source = motion
        if model.destep is not None and model.run_model is None:
            from processing.smoothing.lstm.destep import destep

            source = destep(motion, model.destep)
        elif model.destep is not None:
            from processing.smoothing.lstm.descale import apply_logscale, scale_input

            inp = scale_input(motion, model.destep, model.run_model)
            source = apply_logscale(motion, inp, inp.levels)
        blocks += [smooth(source, f["method"], **f.get("params", {})) for f in model.filters]
    return np.concatenate([encode(rot.unroll(m.rotations, axis=0), model.representation) for m in blocks], axis=1)
