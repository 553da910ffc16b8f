"""The network: ``torch.nn.LSTM`` layers and a linear head, as in the thesis (3.4.1), with two optional changes.

``bidirectional``
    The thesis's model only sees the past (causal); its discussion (5.2.3, 6) blames that for losing to the
    filters, which see both sides. A bidirectional LSTM reads the window forwards and backwards.
``residual``
    The head predicts a correction added to the noisy input instead of the whole pose, and starts at zero, so
    an untrained network is the identity and training only has to learn the noise.
"""

from __future__ import annotations

import torch
from torch import nn

from processing.smoothing.lstm.config import ModelConfig

__all__ = ["SmootherNet", "build_model"]


class SmootherNet(nn.Module):
    """Sequence to sequence: (B, L, C * F) input features to (B, L, F) smoothed features.

    The input holds ``C`` blocks of ``F`` features per frame; with ``residual`` the correction is added to the
    last block (the noisy pose, or its prefiltered copy when there are two).
    """

    def __init__(self, n_features: int, hidden_size: int, num_layers: int, bidirectional: bool,
                 residual: bool, dropout: float = 0.0, input_copies: int = 1) -> None:
        super().__init__()
        self.residual = residual
        self.n_features = n_features
        self.lstm = nn.LSTM(n_features * input_copies, hidden_size, num_layers, batch_first=True,
                            bidirectional=bidirectional, dropout=dropout if num_layers > 1 else 0.0)
        self.head = nn.Linear(hidden_size * (2 if bidirectional else 1), n_features)
        if residual:
            nn.init.zeros_(self.head.weight)
            nn.init.zeros_(self.head.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.head(self.lstm(x)[0])
        return self.base(x) + out if self.residual else out

    def base(self, x: torch.Tensor) -> torch.Tensor:
        """The input block a residual correction is added to, (B, L, F)."""
        return x[..., -self.n_features:]


def build_model(config: ModelConfig, n_joints: int) -> SmootherNet:
    """The network that ``config`` describes for a skeleton of ``n_joints`` joints."""
    return SmootherNet(n_joints * config.feature_width, config.hidden_size, config.num_layers,
                       config.bidirectional, config.residual, config.dropout, config.input_copies)
