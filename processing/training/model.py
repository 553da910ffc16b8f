"""The network: ``torch.nn.LSTM`` layers and a linear head, as in the thesis (3.4.1), with optional changes.

``bidirectional``
    The thesis's model only sees the past (causal); its discussion (5.2.3, 6) blames that for losing to the
    filters, which see both sides. A bidirectional LSTM reads the window forwards and backwards.
``residual``
    The head predicts a correction added to the last input block (the noisy pose, or its filtered copy) instead
    of the whole pose, and starts at zero, so an untrained network is that block and training only has to
    learn what is left of the noise.
``detail_only``
    With a filtered copy in the input, the LSTM reads only the noisy pose minus the filtered one, so it cannot
    learn the poses of the few training clips by heart, only the noise's structure.
``blend``
    The head predicts softmax weights over the input blocks (the noisy pose and filtered copies of it) per frame
    and joint; the output is their weighted mean, a filter whose strength the network sets locally.
"""

from __future__ import annotations

import torch
from torch import nn

from processing.smoothing.lstm.config import ModelConfig
from processing.training.perjoint import PerJointConvNet, PerJointNet
from processing.training.scalenet import GeometryScaleNet, ScaleNet

__all__ = ["SmootherNet", "Net", "build_model", "correction_is_zero"]


class SmootherNet(nn.Module):
    """Sequence to sequence: (B, L, C * F) input features to (B, L, F) smoothed features.

    The input holds ``C`` blocks of ``F = J * D`` features per frame; with ``residual`` the correction is added
    to the last block, with ``blend`` the output mixes the ``C`` blocks joint by joint.
    """

    # Initial logit of the first filtered block when blending: softmax weight e / (e + C - 1), 0.48 of 4 blocks.
    BLEND_START = 1.0

    def __init__(self, n_features: int, hidden_size: int, num_layers: int, bidirectional: bool,
                 residual: bool, dropout: float = 0.0, input_copies: int = 1, blend: bool = False,
                 n_joints: int = 1, detail_only: bool = False) -> None:
        super().__init__()
        self.residual = residual
        self.blend = blend
        self.copies = input_copies
        self.n_joints = n_joints
        self.n_features = n_features
        self.detail_only = detail_only
        self.lstm = nn.LSTM(n_features * (1 if detail_only else input_copies), hidden_size, num_layers,
                            batch_first=True, bidirectional=bidirectional,
                            dropout=dropout if num_layers > 1 else 0.0)
        width = n_joints * input_copies if blend else n_features
        self.head = nn.Linear(hidden_size * (2 if bidirectional else 1), width)
        if residual or blend:
            nn.init.zeros_(self.head.weight)
            nn.init.zeros_(self.head.bias)
        if blend:
            with torch.no_grad():
                self.head.bias.view(n_joints, input_copies)[:, 1] = self.BLEND_START

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        seen = x[..., :self.n_features] - self.base(x) if self.detail_only else x
        out = self.head(self.lstm(seen)[0])
        if self.blend:
            lead = x.shape[:-1]
            weights = torch.softmax(out.reshape(*lead, self.n_joints, self.copies), dim=-1)
            blocks = x.reshape(*lead, self.copies, self.n_joints, -1)  # (B, L, C, J, D)
            return torch.einsum("bljc,blcjd->bljd", weights, blocks).reshape(*lead, self.n_features)
        return self.base(x) + out if self.residual else out

    def base(self, x: torch.Tensor) -> torch.Tensor:
        """The input block a residual correction is added to, (B, L, F)."""
        return x[..., -self.n_features:]


# Either network: both map (B, L, C * F) to (B, L, F) and expose n_features and base().
Net = SmootherNet | PerJointNet | PerJointConvNet | ScaleNet | GeometryScaleNet


def build_model(config: ModelConfig, n_joints: int) -> Net:
    """The network that ``config`` describes for a skeleton of ``n_joints`` joints."""
    if config.target == "scale" and config.any_skeleton:
        return GeometryScaleNet(config.hidden_size, config.num_layers, config.min_correction)
    if config.target == "scale":
        return ScaleNet(n_joints, config.hidden_size, config.num_layers, config.min_correction)
    if config.per_joint and config.temporal == "conv":
        return PerJointConvNet(n_joints, config.hidden_size, config.num_layers, config.input_copies)
    if config.per_joint:
        return PerJointNet(n_joints, config.hidden_size, config.num_layers, config.input_copies, config.dropout)
    return SmootherNet(n_joints * config.feature_width, config.hidden_size, config.num_layers,
                       config.bidirectional, config.residual, config.dropout, config.input_copies,
                       config.blend, n_joints, config.detail_only)


def correction_is_zero(net: nn.Module) -> bool:
    """Whether ``net`` outputs its first estimate whatever its input: a scale network (the log-factor in its
    input) or a per-joint pose network (the filtered pose in its input) whose head's weights and bias are all
    zero (``tanh(0) = 0``; ``exp(0) = 1``), the untrained network, which a training keeps when no epoch beats
    it. Recorded as ``zero_correction`` in the exported file, where inference skips the graph
    (:func:`processing.smoothing.lstm.pipeline.zero_correction_output`)."""
    if not isinstance(net, ScaleNet | GeometryScaleNet | PerJointNet | PerJointConvNet):
        return False
    return not any(bool(p.any()) for p in net.head.parameters())
