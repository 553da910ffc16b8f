"""Running a trained torch network on a whole clip (:func:`denoise`), and on training windows (:func:`predict`)."""

from __future__ import annotations

import numpy as np
import torch

from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.pipeline import BATCH_WINDOWS, denoise_with, kept_mask, zero_correction_output
from processing.training.model import Net, correction_is_zero
from processing.training.scalenet import GeometryScaleNet, ScaleNet

__all__ = ["denoise", "predict", "kept_joints", "BATCH_WINDOWS"]


def kept_joints(skeleton: Skeleton, config: ModelConfig) -> torch.Tensor:
    """(J,) bool tensor of :func:`processing.smoothing.lstm.pipeline.kept_mask`."""
    return torch.from_numpy(kept_mask(skeleton, config))


def predict(net: Net, x: torch.Tensor, fixed: torch.Tensor) -> torch.Tensor:
    """``net(x)`` (B, L, F) with the joints marked in ``fixed`` (J,) bool (:func:`kept_joints`) taken from
    the input's last block unchanged."""
    if isinstance(net, ScaleNet | GeometryScaleNet):
        raise ValueError("predict needs a pose network; a scale network outputs log-factors (pipeline.denoise_with)")
    out = net(x)
    if not bool(fixed.any()):
        return out
    mask = fixed.repeat_interleave(net.n_features // fixed.numel())
    return torch.where(mask, net.base(x), out)


def denoise(net: Net, config: ModelConfig, motion: Motion) -> np.ndarray:
    """Smoothed local rotations (T, J, 4) of ``motion`` by the torch network ``net`` (in eval mode); see
    :func:`processing.smoothing.lstm.pipeline.denoise_with`."""

    def run(windows: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return net(torch.from_numpy(windows)).numpy()

    if correction_is_zero(net):  # as the exported file is run (runtime.OnnxModel.run)
        return denoise_with(lambda windows: zero_correction_output(windows, config), config, motion)
    return denoise_with(run, config, motion)
