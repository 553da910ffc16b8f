"""What both training loops share: the report of an epoch, the result, the epoch kept (early stopping), the
split and the score of a network on (noisy, clean) pairs."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import torch

from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.pipeline import held_filled
from processing.training.config import TrainConfig
from processing.training.evaluation import percent_left
from processing.training.infer import denoise
from processing.training.model import Net

# Separate random streams, so that e.g. the validation noise does not change when augmentation is switched on.
STREAM_TRAIN, STREAM_VALIDATION = 0, 1

__all__ = ["STREAM_TRAIN", "STREAM_VALIDATION", "EpochReport", "TrainResult", "Keeper", "deterministic",
           "resolve_split", "score", "start_from"]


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


def deterministic(seed: int, threads: int) -> None:
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True)


def start_from(net: Net, model: ModelConfig, train: TrainConfig) -> None:
    """Load ``train.init``'s weights into ``net`` (built for ``model``), when it names a checkpoint.

    Raises
    ------
    FileNotFoundError, ValueError : the checkpoint is missing or unreadable, or its network is not ``model``'s
    """
    if not train.init:
        return
    from processing.training import checkpoint

    try:
        source = checkpoint.load(train.init)
    except FileNotFoundError:
        raise FileNotFoundError(f"init {train.init}: no such checkpoint file") from None
    if (source.model.target, source.model.joints) != (model.target, model.joints):
        raise ValueError(f"init {train.init}: a {source.model.target!r} network with joints={source.model.joints!r}; "
                         f"this model is {model.target!r} with joints={model.joints!r}")
    try:
        net.load_state_dict(source.net.state_dict())
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()[0]
        raise ValueError(f"init {train.init}: its weights do not fit this model ({first})") from None


def score(net: Net, model: ModelConfig, pairs: list[tuple[Motion, Motion]],
          post_filter: dict[str, Any] | None = None) -> dict[str, float]:
    """:func:`percent_left` of the network (then ``post_filter``, if given) on ``pairs`` (noisy, clean)."""
    net.eval()

    def smoother(noisy: Motion) -> Motion:
        filled = held_filled(noisy, model)  # as at inference (processing.smoothing.lstm.method)
        out = filled.replace(rotations=denoise(net, model, filled))
        if post_filter:
            from processing.smoothing import smooth

            out = smooth(out, post_filter["method"], **post_filter.get("params", {}))
        return out

    return percent_left(pairs, smoother)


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
