"""The scale network: per joint, the log-factor of the limb distortion, as a correction of the hand-made one.

Input (B, L, J * INPUTS) features of :func:`processing.smoothing.lstm.descale.scale_input`; output (B, L, J)
log-factors ``log beta``. Weights are shared by all joints (each joint is its own sequence, with a learned
joint embedding), read by residual blocks of dilated 1-D convolutions (kernel 5, dilation 1, 2, 4, ...: 5
blocks see 125 frames, both ends of a 25-frame run). The output is the hand-made estimate (the input's level
channel) plus ``tanh`` of a head that starts at zero, so the untrained network is the hand-made run removal; in
eval mode a correction smaller than ``min_correction`` (in log-factor) is dropped.
"""

from __future__ import annotations

import torch
from torch import nn

from processing.smoothing.lstm.descale import INPUTS, LEVEL_CHANNEL, LEVEL_GAIN
from processing.training.perjoint import EMBEDDING, dilated_stack, run_blocks

__all__ = ["ScaleNet", "GeometryScaleNet"]


class ScaleNet(nn.Module):
    """(B, L, J * INPUTS) features to (B, L, J) log-factors; ``hidden_size`` channels, ``num_layers`` blocks."""

    def __init__(self, n_joints: int, hidden_size: int, num_layers: int, min_correction: float = 0.0) -> None:
        super().__init__()
        self.min_correction = min_correction
        self.n_joints = n_joints
        self.n_features = n_joints * INPUTS
        self.embedding = nn.Embedding(n_joints, EMBEDDING)
        self.inp, self.blocks, self.head = dilated_stack(INPUTS + EMBEDDING, hidden_size, num_layers, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, length = x.shape[:2]
        j = self.n_joints
        feats = x.reshape(b, length, j, INPUTS)
        emb = self.embedding.weight[None, None].expand(b, length, j, EMBEDDING)
        seq = torch.cat([feats, emb], dim=-1).permute(0, 2, 3, 1).reshape(b * j, INPUTS + EMBEDDING, length)
        correction = torch.tanh(self.head(run_blocks(self.blocks, self.inp(seq)))).reshape(b, j, length).transpose(1, 2)
        if not self.training and self.min_correction > 0:
            # A decision, not an average: a squared-error fit hedges (a half correction where a run is
            # uncertain), which costs MPJPE; smaller corrections than this are dropped at inference.
            correction = torch.where(correction.abs() > self.min_correction, correction, torch.zeros_like(correction))
        return feats[..., LEVEL_CHANNEL] / LEVEL_GAIN + correction


class GeometryScaleNet(nn.Module):
    """The any-skeleton scale network: (M, L, INPUTS + GEOMETRY) sequences, one per window and joint, to (M, L)
    log-factors.

    :class:`ScaleNet` with its learned joint embedding replaced by the joint's measured geometry
    (:mod:`processing.smoothing.lstm.geometry`, appended to the joint's features by the pipeline), so nothing in
    it depends on a skeleton: the number of joints is the batch's business. Same blocks, head, output and
    ``min_correction`` as :class:`ScaleNet`.
    """

    def __init__(self, hidden_size: int, num_layers: int, min_correction: float = 0.0) -> None:
        super().__init__()
        from processing.smoothing.lstm.geometry import GEOMETRY

        self.min_correction = min_correction
        self.n_features = INPUTS + GEOMETRY
        self.inp, self.blocks, self.head = dilated_stack(self.n_features, hidden_size, num_layers, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        correction = torch.tanh(self.head(run_blocks(self.blocks, self.inp(x.transpose(1, 2)))))[:, 0]
        if not self.training and self.min_correction > 0:
            correction = torch.where(correction.abs() > self.min_correction, correction, torch.zeros_like(correction))
        return x[..., LEVEL_CHANNEL] / LEVEL_GAIN + correction
