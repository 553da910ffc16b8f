"""The training loss: the thesis's (3.4.3), generalised to joint positions and to centred windows."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from processing.training.kinematics import decode_matrices, forward_kinematics

__all__ = ["LossSpec", "window_loss"]


@dataclass(frozen=True)
class LossSpec:
    """What the loss compares.

    Attributes
    ----------
    causal : only the last frame is scored, and the acceleration over the last three (the thesis); otherwise
        every frame of the window and every acceleration in it.
    representation : feature representation, for decoding to rotations.
    rotation_weight, position_weight, acc_weight : see :class:`processing.training.config.TrainConfig`.
    parents : (J,) parent indices, offsets : (J, 3) tensor; used when ``position_weight > 0``.
    euclidean : position terms as mean joint distance (metres) and mean acceleration-error length, the
        quantities MPJPE and AAE report, instead of squared errors.
    """

    causal: bool
    representation: str
    rotation_weight: float
    position_weight: float
    acc_weight: float
    parents: list[int]
    offsets: torch.Tensor
    euclidean: bool = False


def _second_difference(x: torch.Tensor) -> torch.Tensor:
    return x[:, 2:] - 2 * x[:, 1:-1] + x[:, :-2]


def _error(diff: torch.Tensor, euclidean: bool) -> torch.Tensor:
    # Euclidean: the mean length of 3-D error vectors, which is what MPJPE and AAE average.
    return torch.linalg.vector_norm(diff, dim=-1).mean() if euclidean else torch.mean(diff ** 2)


def _value_and_acc(pred: torch.Tensor, target: torch.Tensor, causal: bool, acc_weight: float,
                   euclidean: bool = False) -> torch.Tensor:
    """Error of the scored frames plus ``acc_weight`` times that of their accelerations; time on axis 1.

    The error is the MSE, or with ``euclidean`` the mean norm over the last axis.
    """
    value = pred[:, -1:] if causal else pred
    loss = _error(value - (target[:, -1:] if causal else target), euclidean)
    if acc_weight > 0 and pred.shape[1] >= 3:
        tail_p, tail_t = (pred[:, -3:], target[:, -3:]) if causal else (pred, target)
        loss = loss + acc_weight * _error(_second_difference(tail_p) - _second_difference(tail_t), euclidean)
    return loss


def window_loss(pred: torch.Tensor, target: torch.Tensor, spec: LossSpec) -> torch.Tensor:
    """Loss of predicted windows against clean ones.

    Parameters
    ----------
    pred, target : Tensor, shape (B, L, J * D): network output and clean features
    spec : LossSpec

    Returns
    -------
    Tensor, scalar.
    """
    loss = pred.new_zeros(())
    if spec.rotation_weight > 0:
        loss = loss + spec.rotation_weight * _value_and_acc(pred, target, spec.causal, spec.acc_weight)
    if spec.position_weight > 0:
        # Only the frames the loss reads go through forward kinematics.
        if spec.causal:
            pred, target = pred[:, -3:], target[:, -3:]
        p = forward_kinematics(decode_matrices(pred, spec.representation), spec.parents, spec.offsets)
        with torch.no_grad():
            t = forward_kinematics(decode_matrices(target, spec.representation), spec.parents, spec.offsets)
        if spec.euclidean:
            loss = loss + spec.position_weight * _value_and_acc(p, t, spec.causal, spec.acc_weight, euclidean=True)
        else:
            b, n = p.shape[:2]
            loss = loss + spec.position_weight * _value_and_acc(p.reshape(b, n, -1), t.reshape(b, n, -1),
                                                                spec.causal, spec.acc_weight)
    return loss
