"""A per-joint smoother: one small bidirectional LSTM, its weights shared by every joint.

Why per joint. The ``final`` noise (``processing.noise``, thesis eq. 3.5-3.8) is jitter on each rotation-vector
component plus runs of about 25 frames in which one joint's rotation vector is multiplied by one factor
beta ~ N(1, 0.3). A filter cannot undo a scale held for 25 frames, but each run begins and ends with a step
of (beta - 1) r in that joint's rotation vector, which a network can see in the joint's own channels. Reading
one joint at a time, in its local frame, with weights shared across joints, the network has joints x frames x
clips samples and cannot learn the training clips' whole poses by heart (the full-pose models overfit the 9
training clips, models/README.md).

Input and output. The input holds, per frame, ``C`` blocks of ``J * 3`` axis-angle features (the noisy pose,
then each filter's output, :func:`processing.training.data.network_input`). For joint ``j`` the LSTM reads
its noisy rotation vector, the detail the last filter removed (noisy minus filtered) and a learned embedding of
``j``; the head gives a log-scale ``s`` and an additive correction ``d`` per frame, and the output is
``filtered * exp(s) + d``. The head starts at zero, so an untrained network is its filter.

``PerJointConvNet`` reads the same per-joint channels with a stack of dilated 1-D convolutions (kernel 5,
dilation 1, 2, 4, ...; residual blocks) instead of an LSTM: the same sequence-to-sequence map with a fixed
receptive field (125 frames for 5 blocks, both sides of a 25-frame distortion run), several times faster to
train on a CPU because every frame is computed at once.
"""

from __future__ import annotations

import torch
from torch import nn

from processing.smoothing.lstm.config import KERNEL

__all__ = ["PerJointNet", "PerJointConvNet", "EMBEDDING", "TEMPORAL", "dilated_stack", "run_blocks"]

# How a joint's sequence is read: a bidirectional LSTM, or a stack of dilated 1-D convolutions.
TEMPORAL = ("lstm", "conv")

# Width of the learned joint embedding: a joint's typical range of motion (a knee bends one way) in a few numbers.
EMBEDDING = 4
# Input gains: the detail (about 0.01 rad of jitter) and the frame-to-frame step (a run's edge, 0.05 to 0.3 rad)
# brought to the order of one, where an LSTM's gates are sensitive.
DETAIL_GAIN, STEP_GAIN, LOG_STEP_GAIN = 20.0, 10.0, 3.0
# Radians added before the log of a rotation vector's length: jitter (0.01 rad) makes shorter lengths meaningless.
LOG_FLOOR = 0.05
INPUTS = 11


def _step(x: torch.Tensor) -> torch.Tensor:
    """Frame-to-frame difference along axis 1, 0 at the first frame (``torch.diff`` with the first frame
    prepended, written with slices because ONNX has no diff operator)."""
    return x - torch.cat([x[:, :1], x[:, :-1]], dim=1)


class _PerJointBase(nn.Module):
    """The per-joint inputs and the scale-and-offset output, shared by the LSTM and the convolutional reader."""

    def __init__(self, n_joints: int, input_copies: int) -> None:
        super().__init__()
        if input_copies < 2:
            raise ValueError(f"input_copies must be >= 2 (the noisy pose and a filtered copy), got {input_copies}")
        self.n_joints = n_joints
        self.n_features = n_joints * 3
        self.copies = input_copies
        self.embedding = nn.Embedding(n_joints, EMBEDDING)

    def base(self, x: torch.Tensor) -> torch.Tensor:
        """The last input block, which the correction applies to, (B, L, J * 3)."""
        return x[..., -self.n_features:]

    def read(self, seq: torch.Tensor) -> torch.Tensor:
        """(B * J, L, INPUTS + EMBEDDING) per-joint sequences to (B * J, L, 4) head outputs."""
        raise NotImplementedError

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, length = x.shape[:2]
        j = self.n_joints
        noisy = x[..., :self.n_features].reshape(b, length, j, 3)
        filtered = self.base(x).reshape(b, length, j, 3)
        emb = self.embedding.weight[None, None].expand(b, length, j, EMBEDDING)
        step = _step(noisy)
        # A distortion run multiplies the rotation vector's length by beta: a step of log(beta) in the log-length,
        # the same whatever the pose, which is the easiest trace of a run's start and end to read.
        log_len = torch.log(torch.linalg.vector_norm(noisy, dim=-1, keepdim=True) + LOG_FLOOR)
        log_step = _step(log_len)
        seen = torch.cat([noisy, DETAIL_GAIN * (noisy - filtered), STEP_GAIN * step, log_len,
                          LOG_STEP_GAIN * log_step, emb], dim=-1)  # (B, L, J, INPUTS + E)
        # Every joint is its own sequence: (B * J, L, INPUTS + E), one pass for all.
        seq = seen.permute(0, 2, 1, 3).reshape(b * j, length, -1)
        out = self.read(seq).reshape(b, j, length, 4).permute(0, 2, 1, 3)
        smoothed = filtered * torch.exp(out[..., :1]) + out[..., 1:]
        return smoothed.reshape(b, length, self.n_features)


class PerJointNet(_PerJointBase):
    """(B, L, C * J * 3) input features to (B, L, J * 3) smoothed axis-angle features, joint by joint (LSTM)."""

    def __init__(self, n_joints: int, hidden_size: int, num_layers: int, input_copies: int,
                 dropout: float = 0.0) -> None:
        super().__init__(n_joints, input_copies)
        self.lstm = nn.LSTM(INPUTS + EMBEDDING, hidden_size, num_layers, batch_first=True, bidirectional=True,
                            dropout=dropout if num_layers > 1 else 0.0)
        self.head = nn.Linear(2 * hidden_size, 4)
        nn.init.zeros_(self.head.weight)
        if self.head.bias is not None:  # always: Conv1d has a bias by default
            nn.init.zeros_(self.head.bias)

    def read(self, seq: torch.Tensor) -> torch.Tensor:
        return self.head(self.lstm(seq)[0])


class PerJointConvNet(_PerJointBase):
    """The same map as :class:`PerJointNet`, read by ``num_layers`` residual blocks of dilated convolutions.

    A block is ReLU(conv(h)) added to h, ``hidden_size`` channels, dilation 2^k for block k; "same" padding
    with zeros, so a window's output has its length. The head is a 1 x 1 convolution that starts at zero.
    """

    def __init__(self, n_joints: int, hidden_size: int, num_layers: int, input_copies: int) -> None:
        super().__init__(n_joints, input_copies)
        self.inp, self.blocks, self.head = dilated_stack(INPUTS + EMBEDDING, hidden_size, num_layers, 4)

    def read(self, seq: torch.Tensor) -> torch.Tensor:
        return self.head(run_blocks(self.blocks, self.inp(seq.transpose(1, 2)))).transpose(1, 2)


def dilated_stack(inputs: int, hidden_size: int, num_layers: int,
                  outputs: int) -> tuple[nn.Conv1d, nn.ModuleList, nn.Conv1d]:
    """A 1 x 1 input convolution, ``num_layers`` dilated blocks (dilation 2^k, "same" zero padding) and a 1 x 1
    head that starts at zero, created in that order (so a seed gives the same weights)."""
    inp = nn.Conv1d(inputs, hidden_size, 1)
    blocks = nn.ModuleList(
        nn.Conv1d(hidden_size, hidden_size, KERNEL, dilation=2 ** k, padding=2 ** k * (KERNEL // 2))
        for k in range(num_layers)
    )
    head = nn.Conv1d(hidden_size, outputs, 1)
    nn.init.zeros_(head.weight)
    if head.bias is not None:  # always: Conv1d has a bias by default
        nn.init.zeros_(head.bias)
    return inp, blocks, head


def run_blocks(blocks: nn.ModuleList, h: torch.Tensor) -> torch.Tensor:
    """``h`` (N, C, L) through residual blocks: h + ReLU(conv(h)) each."""
    for conv in blocks:
        h = h + torch.relu(conv(h))
    return h
