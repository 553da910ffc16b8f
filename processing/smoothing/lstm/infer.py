"""Running a trained network on a whole clip."""

from __future__ import annotations

import numpy as np
import torch

from processing import rotations as rot
from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.data import network_input
from processing.smoothing.lstm.features import decode_matrices, matrices_to_quat
from processing.smoothing.lstm.model import Net
from processing.smoothing.lstm.windows import cut, stitch

__all__ = ["denoise", "predict", "kept_joints", "BATCH_WINDOWS"]

# Windows per forward pass: bounds memory on long clips (a causal window per frame) without a per-frame loop.
BATCH_WINDOWS = 4096


def kept_joints(skeleton: Skeleton, config: ModelConfig) -> torch.Tensor:
    """(J,) bool: joints whose output is the input's last block unchanged.

    Fixed joints (DeepMimic's wrists) carry no data of their own, so the network must not invent motion for them;
    the root too unless ``config.correct_root``.
    """
    keep = torch.tensor(skeleton.fixed, dtype=torch.bool)
    if not config.correct_root:
        keep[0] = True
    return keep


def predict(net: Net, x: torch.Tensor, fixed: torch.Tensor) -> torch.Tensor:
    """``net(x)`` (B, L, F) with the joints marked in ``fixed`` (J,) bool (:func:`kept_joints`) taken from
    the input's last block unchanged."""
    out = net(x)
    if not bool(fixed.any()):
        return out
    mask = fixed.repeat_interleave(net.n_features // fixed.numel())
    return torch.where(mask, net.base(x), out)


def denoise(net: Net, config: ModelConfig, motion: Motion) -> np.ndarray:
    """Smoothed local rotations of ``motion``.

    Parameters
    ----------
    net : the trained network, in eval mode
    config : its ModelConfig
    motion : Motion with rotations (T, J, 4); any T >= 1 (see :mod:`windows` for the padding)

    Returns
    -------
    ndarray, shape (T, J, 4): unit quaternions, unrolled in time.
    """
    q = rot.unroll(motion.rotations, axis=0)
    feats = network_input(motion, config)
    stride = 1 if config.window == "causal" else 0
    windows = torch.from_numpy(np.array(cut(feats, config.seq_len, config.window, stride=stride)))
    fixed = kept_joints(motion.skeleton, config)
    with torch.inference_mode():
        outs = [
            predict(net, chunk, fixed)
            for chunk in torch.split(windows, BATCH_WINDOWS)
        ]
        out = stitch(torch.cat(outs).numpy(), motion.n_frames, config.seq_len, config.window)
        matrices = decode_matrices(torch.from_numpy(out).double(), config.representation).numpy()
    smoothed = matrices_to_quat(matrices)
    # Fixed joints are copied exactly, not round-tripped through a matrix.
    smoothed[:, np.asarray(motion.skeleton.fixed)] = q[:, np.asarray(motion.skeleton.fixed)]
    return rot.normalise(rot.unroll(smoothed, axis=0))
