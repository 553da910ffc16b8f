"""The training loop: Adam, early stopping on the validation loss (thesis 3.4.3), seeded and deterministic."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.smoothing.lstm.config import ModelConfig, TrainConfig
from processing.smoothing.lstm.data import Windows, load_clips, make_windows, noisy_pairs
from processing.smoothing.lstm.evaluation import percent_left
from processing.smoothing.lstm.infer import denoise, kept_joints, predict
from processing.smoothing.lstm.loss import LossSpec, window_loss
from processing.smoothing.lstm.model import Net, build_model
from processing.smoothing.lstm.shards import SHARD_CLIPS, TrainingClips

__all__ = ["EpochReport", "TrainResult", "Keeper", "train", "score", "resolve_split", "describe"]

# Separate random streams, so that e.g. the validation noise does not change when augmentation is switched on.
_STREAM_TRAIN, _STREAM_VALIDATION = 0, 1


@dataclass(frozen=True)
class EpochReport:
    """Sent to the progress callback after every epoch."""

    epoch: int
    epochs: int
    train_loss: float
    validation_loss: float
    criterion: float
    best_criterion: float
    seconds: float
    samples: int


@dataclass
class TrainResult:
    """A trained network and everything a checkpoint records about it."""

    net: Net
    model: ModelConfig
    train: TrainConfig
    skeleton: Skeleton
    split: dict[str, list[str]]
    history: list[dict[str, float]] = field(default_factory=list)
    metrics: dict[str, float] = field(default_factory=dict)
    best_epoch: int = 0
    seconds: float = 0.0  # wall time; kept out of the checkpoint, which must not depend on the machine's speed


def resolve_split(train: TrainConfig) -> dict[str, list[str]]:
    """Train/validation/test clip lists: the config's, or the embedded clips' default split."""
    if train.train_clips and train.validation_clips:
        return {"train": list(train.train_clips), "validation": list(train.validation_clips), "test": []}
    if train.train_clips or train.validation_clips:
        raise ValueError("give both train_clips and validation_clips, or neither (the default split)")
    from processing.splits import default_split

    split = default_split()
    return {"train": list(split["train"]), "validation": list(split["validation"]), "test": list(split["test"])}


def _deterministic(seed: int, threads: int) -> None:
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True)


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


def score(net: Net, model: ModelConfig, pairs: list[tuple[Motion, Motion]],
          post_filter: dict[str, Any] | None = None) -> dict[str, float]:
    """:func:`percent_left` of the network (then ``post_filter``, if given) on ``pairs`` (noisy, clean)."""
    net.eval()

    def smoother(noisy: Motion) -> Motion:
        out = noisy.replace(rotations=denoise(net, model, noisy))
        if post_filter:
            from processing.smoothing import smooth

            out = smooth(out, post_filter["method"], **post_filter.get("params", {}))
        return out

    return percent_left(pairs, smoother)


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
    ``shard_clips`` at a time (:mod:`processing.smoothing.lstm.shards`): a set of that many or fewer trains as
    one shard. A scale network (``model.target == "scale"``) trains on its own target
    (:mod:`processing.smoothing.lstm.train_scale`).
    """
    if model.target == "scale":
        from processing.smoothing.lstm.train_scale import train_scale

        return train_scale(model, train_cfg, progress, post_filter)
    _deterministic(train_cfg.seed, train_cfg.threads)
    split = resolve_split(train_cfg)
    train_set = TrainingClips(split["train"], train_cfg, shard_clips)
    skeleton = train_set.skeleton
    validation_clips = load_clips(split["validation"])
    if not validation_clips[0].skeleton.same_as(skeleton):
        raise ValueError(f"validation clips use skeleton {validation_clips[0].skeleton.name!r}, "
                         f"training clips {skeleton.name!r}")
    rng = np.random.default_rng([train_cfg.seed, _STREAM_TRAIN])
    validation_pairs = noisy_pairs(validation_clips, train_cfg,
                                   np.random.default_rng([train_cfg.seed, _STREAM_VALIDATION]), augmented=False)
    validation = make_windows(validation_pairs, model, stride=max(model.seq_len // 2, 1))

    net = build_model(model, skeleton.n_joints)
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


class Keeper:
    """The epoch kept (the lowest validation criterion so far; the untrained network is epoch 0), early
    stopping, and the result's history and metrics; shared by both training loops."""

    def __init__(self, result: TrainResult, initial_loss: float, initial_criterion: float) -> None:
        self.result, self.net = result, result.net
        self.initial_loss, self.initial_criterion = initial_loss, initial_criterion
        self.best, self.state, self.stale = initial_criterion, copy.deepcopy(self.net.state_dict()), 0
        self.start = time.perf_counter()

    def keep(self, row: dict[str, float], criterion: float, samples: int,
             progress: Callable[[EpochReport], None] | None) -> bool:
        """Record epoch ``row["epoch"]``; True when training should stop (``patience`` epochs without a gain)."""
        epoch = int(row["epoch"])
        if criterion < self.best:
            self.best, self.state, self.stale = criterion, copy.deepcopy(self.net.state_dict()), 0
            self.result.best_epoch = epoch
        else:
            self.stale += 1
        self.result.history.append(row)
        train = self.result.train
        if progress is not None:
            progress(EpochReport(epoch, train.epochs, row["train_loss"], row["validation_loss"], criterion, self.best,
                                 time.perf_counter() - self.start, samples))
        return self.stale >= train.patience

    def finish(self, validation_pairs: list[tuple[Motion, Motion]],
               post_filter: dict[str, Any] | None) -> TrainResult:
        """The result with the kept weights and :func:`score` on the validation pairs, without and with
        ``post_filter`` (keys prefixed ``hybrid_``)."""
        result, net = self.result, self.net
        net.load_state_dict(self.state)
        net.eval()
        result.seconds = time.perf_counter() - self.start
        kept_loss = result.history[result.best_epoch - 1]["validation_loss"] if result.best_epoch \
            else self.initial_loss
        result.metrics = {"initial_validation_loss": self.initial_loss, "validation_loss": kept_loss,
                          "initial_criterion": self.initial_criterion, "best_criterion": self.best,
                          **score(net, result.model, validation_pairs)}
        if post_filter:
            hybrid = score(net, result.model, validation_pairs, post_filter)
            result.metrics.update({f"hybrid_{k}": v for k, v in hybrid.items()})
        return result


def describe(result: TrainResult) -> dict[str, Any]:
    """One line of numbers about a training run, for logs and tables."""
    m = result.metrics
    return {"epochs": len(result.history), "best_epoch": result.best_epoch,
            "mpjpe_left_pct": round(m["mpjpe_left_pct"], 2), "aae_left_pct": round(m["aae_left_pct"], 2),
            "seconds": round(result.seconds, 1)}
