"""The residual prior's network (research/residual_prior.py trains, scores and exports it): per-channel dilated
convolutions, the mean of several of them, reading a trained one, adding its correction to a spline, and the
forward kinematics its loss is taken through."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

__all__ = ["Residual", "Ensemble", "load_residual", "corrected", "quaternion_fk"]


class Residual(torch.nn.Module):
    """Per-channel correction: (N, 2, T) features to (N, T), residual blocks of dilated convolutions.

    Receptive field 1 + 4 (1 + 2 + 4 + 8 + 1) = 65 frames; the output layer starts at zero, so the untrained
    network is the spline.
    """

    def __init__(self, width: int = 32, dilations: Sequence[int] = (1, 2, 4, 8, 1)) -> None:
        super().__init__()
        self.inp = torch.nn.Conv1d(2, width, 1)
        self.blocks = torch.nn.ModuleList([torch.nn.Conv1d(width, width, 5, padding=2 * d, dilation=d,
                                                           padding_mode="replicate") for d in dilations])
        self.out = torch.nn.Conv1d(width, 1, 1, bias=False)
        torch.nn.init.zeros_(self.out.weight)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.inp(x)
        for block in self.blocks:
            h = h + torch.nn.functional.gelu(block(h))
        return self.out(h)[:, 0]


class Ensemble(torch.nn.Module):
    """The mean of several trained residuals' corrections (``evaluate A.pt B.pt ...``): networks trained from
    other seeds differ by more than the variants tried in round 21 do, and their mean is better than each."""

    def __init__(self, nets: Sequence[Residual]) -> None:
        super().__init__()
        self.nets = torch.nn.ModuleList(nets)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.stack([net(x) for net in self.nets]).mean(0)


def load_residual(path: Path) -> tuple[Residual, dict[str, Any]]:
    """A trained residual from its checkpoint (``train --out``), in eval mode, and the checkpoint."""
    saved = torch.load(path, weights_only=True)
    net = Residual(int(saved["width"]))
    net.load_state_dict(saved["state"])
    net.eval()
    return net, saved


def corrected(net: torch.nn.Module, y: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The spline's channels ``g`` (T, C) plus the network's correction (moving channels only)."""
    from processing.smoothing.prior import features

    moving = np.ptp(y, axis=0) > 1e-9
    f, scale = features(y[:, moving], g[:, moving])
    with torch.no_grad():
        corr = net(torch.from_numpy(f)).numpy().T
    out = g.copy()
    out[:, moving] += corr * scale
    return out


def quaternion_fk(q: torch.Tensor, translation: torch.Tensor, offsets: torch.Tensor,
                  parents: Sequence[int]) -> torch.Tensor:
    """Positions (B, L, J, 3) from local unit quaternions (B, L, J, 4) scalar-last, root translation (B, L, 3)
    and each window's offsets (B, J, 3); parents precede children. Not the training losses' forward kinematics
    (:func:`processing.training.kinematics.forward_kinematics`): that one takes matrices and one skeleton's
    offsets, where a batch here mixes windows of clips whose bones may differ in length."""
    def mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        ax, ay, az, aw = a.unbind(-1)
        bx, by, bz, bw = b.unbind(-1)
        return torch.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz], -1)

    def turn(a: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
        t = 2.0 * torch.linalg.cross(a[..., :3], v, dim=-1)
        return v + a[..., 3:] * t + torch.linalg.cross(a[..., :3], t, dim=-1)

    glob: list[torch.Tensor] = []
    pos: list[torch.Tensor] = []
    for j, p in enumerate(parents):
        if p < 0:
            glob.append(q[:, :, j])
            pos.append(translation)
        else:
            glob.append(mul(glob[p], q[:, :, j]))
            pos.append(pos[p] + turn(glob[p], offsets[:, None, j].expand_as(translation)))
    return torch.stack(pos, dim=2)
