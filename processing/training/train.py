"""The training loop: Adam, early stopping on the validation loss (thesis 3.4.3), seeded and deterministic."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from processing.skeletons import Skeleton
from processing.smoothing.lstm.config import ModelConfig
from processing.training.config import TrainConfig
from processing.training.data import Windows, load_clips, make_windows, noisy_pairs
from processing.training.epochs import (
    STREAM_TRAIN,
    STREAM_VALIDATION,
    EpochReport,
    Keeper,
    TrainResult,
    deterministic,
    resolve_split,
    score,
    start_from,
)
from processing.training.infer import kept_joints, predict
from processing.training.loss import LossSpec, window_loss
from processing.training.model import Net, build_model
from processing.training.shards import SHARD_CLIPS, TrainingClips
from processing.training.train_scale import train_scale

__all__ = ["EpochReport", "TrainResult", "train", "describe"]



def _loss_spec(model: ModelConfig, train: TrainConfig, skeleton: Skeleton) -> LossSpec:
    return LossSpec(
        causal=model.window == "causal", representation=model.representation,
        rotation_weight=train.rotation_weight, position_weight=train.position_weight,
        acc_weight=train.acc_weight, parents=[int(p) for p in skeleton.parents],
        offsets=torch.tensor(skeleton.offsets, dtype=torch.float32), euclidean=train.position_loss == "euclidean",
    )


def _mean_loss(net: Net, w: Windows, spec: LossSpec, fixed: torch.Tensor, batch: int) -> float:
    total, n = 0.0, 0
    with torch.inference_mode():
        for x, y in zip(torch.split(torch.from_numpy(w.noisy), batch),
                        torch.split(torch.from_numpy(w.clean), batch), strict=True):
            total += float(window_loss(predict(net, x, fixed), y, spec)) * len(x)
            n += len(x)
    return total / max(n, 1)


def train(model: ModelConfig, train_cfg: TrainConfig, progress: Callable[[EpochReport], None] | None = None,
          post_filter: dict[str, Any] | None = None, shard_clips: int = SHARD_CLIPS) -> TrainResult:
    """Train ``model`` as ``train_cfg`` says.

    Each epoch draws its (augmented, noisy) training windows, takes Adam steps over them in a seeded random
    order, and measures the validation criterion (``train_cfg.select``) on the validation clips (one fixed noise
    draw, no augmentation). Training stops after ``patience`` epochs without a better criterion, or after
    ``epochs``; the weights of the best epoch are kept. The same configs give the same weights on the same
    machine and thread count.

    Returns
    -------
    TrainResult, with ``metrics`` from :func:`score` on the validation clips: the network alone, and with
    ``post_filter`` after it (keys prefixed ``hybrid_``) when one is given. Training clips are loaded
    ``shard_clips`` at a time (:mod:`processing.training.shards`): a set of that many or fewer trains as
    one shard. A scale network (``model.target == "scale"``) trains on its own target
    (:mod:`processing.training.train_scale`).
    """
    if model.any_skeleton:
        from processing.training.train_any import train_any

        return train_any(model, train_cfg, progress, post_filter)
    if model.target == "scale":
        return train_scale(model, train_cfg, progress, post_filter)
    deterministic(train_cfg.seed, train_cfg.threads)
    split = resolve_split(train_cfg)
    train_set = TrainingClips(split["train"], train_cfg, shard_clips)
    skeleton = train_set.skeleton
    validation_clips = load_clips(split["validation"])
    if not validation_clips[0].skeleton.same_as(skeleton):
        raise ValueError(f"validation clips use skeleton {validation_clips[0].skeleton.name!r}, "
                         f"training clips {skeleton.name!r}")
    rng = np.random.default_rng([train_cfg.seed, STREAM_TRAIN])
    validation_pairs = noisy_pairs(validation_clips, train_cfg,
                                   np.random.default_rng([train_cfg.seed, STREAM_VALIDATION]), augmented=False)
    validation = make_windows(validation_pairs, model, stride=max(model.seq_len // 2, 1))

    net = build_model(model, skeleton.n_joints)
    start_from(net, model, train_cfg)
    optimiser = torch.optim.Adam(net.parameters(), lr=train_cfg.lr)
    spec = _loss_spec(model, train_cfg, skeleton)
    fixed = kept_joints(skeleton, model)
    order = torch.Generator().manual_seed(train_cfg.seed)

    result = TrainResult(net, model, train_cfg, skeleton, split)
    net.eval()
    initial = _mean_loss(net, validation, spec, fixed, batch=256)

    def criterion_of(loss: float) -> tuple[float, dict[str, float]]:
        if train_cfg.select == "loss":
            return loss, {}
        s = score(net, model, validation_pairs)
        return s["mpjpe_left_pct"] + s["aae_left_pct"], {k: s[k] for k in ("mpjpe_left_pct", "aae_left_pct")}

    # The untrained network is a candidate too ("epoch 0"): a residual network then equals its filter, so
    # training can only be kept where it beats that on the validation clips.
    keeper = Keeper(result, initial, criterion_of(initial)[0])
    for epoch in range(1, train_cfg.epochs + 1):
        total, samples = 0.0, 0
        for pairs in train_set.epoch(rng, train_cfg.seed):  # one shard at a time (usually the only one)
            windows = make_windows(pairs, model, stride=train_cfg.stride)
            x_all, y_all = torch.from_numpy(windows.noisy), torch.from_numpy(windows.clean)
            net.train()
            for idx in torch.randperm(len(windows), generator=order).split(train_cfg.batch_size):
                x, y = x_all[idx], y_all[idx]
                loss = window_loss(predict(net, x, fixed), y, spec)
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
                total += float(loss.detach()) * len(idx)
            samples += len(windows)
        net.eval()
        val = _mean_loss(net, validation, spec, fixed, batch=256)
        criterion, extra = criterion_of(val)
        row = {"epoch": epoch, "train_loss": total / samples, "validation_loss": val, **extra}
        if keeper.keep(row, criterion, samples, progress):
            break
    return keeper.finish(validation_pairs, post_filter)


def describe(result: TrainResult) -> dict[str, Any]:
    """One line of numbers about a training run, for logs and tables."""
    m = result.metrics
    return {"epochs": len(result.history), "best_epoch": result.best_epoch,
            "mpjpe_left_pct": round(m["mpjpe_left_pct"], 2), "aae_left_pct": round(m["aae_left_pct"], 2),
            "seconds": round(result.seconds, 1)}
