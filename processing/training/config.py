"""How a model is trained, as a pydantic model that a checkpoint stores as a plain dict (see
:mod:`processing.smoothing.lstm.config` for the rules every config follows)."""

from __future__ import annotations

from typing import Any

from pydantic import Field, model_validator

from processing.smoothing.lstm.config import StrictConfig, check_float, check_int

__all__ = ["TrainConfig"]


class TrainConfig(StrictConfig):
    """Data, loss and optimiser.

    Attributes
    ----------
    train_clips, validation_clips : clip names or paths for ``processing.load``; empty means the embedded
        clips' default split.
    noise : {"model": name, "params": {...}} for ``processing.noise.apply``; the validation noise, and the
        training noise unless ``noise_mix`` is given.
    noise_mix : [{"model": name, "params": {...}}, ...]: each training pair draws one of these, uniformly, from
        the training stream (repeat an entry to weight it); empty means ``noise`` alone.
    fresh_noise : draw new noise every epoch (else one fixed draw per clip).
    noise_copies : noisy versions of each clip per epoch.
    validation_copies : noisy versions of each validation clip (fixed for the whole run): more make the
        validation criterion less dependent on one noise draw.
    mirror, yaw : augmentations (left-right mirroring; random rotation about the vertical axis).
    speed : (low, high) time-resampling factor range, or None for no resampling.
    tile_seconds : looping clips are tiled to this duration before windowing (0: no tiling).
    acc_weight : weight of the acceleration term (thesis: rotational acceleration over the last 3 frames).
    position_weight : weight of the joint-position MSE through forward kinematics, in metres^2 (0 in the thesis).
    rotation_weight : weight of the MSE of the rotation features (1 in the thesis).
    position_loss : "squared" (MSE, m^2) or "euclidean" (mean joint distance and acceleration-error length,
        in m: the quantities MPJPE and AAE average).
    epochs : the most epochs; patience : stop after this many epochs without a better validation criterion.
    select : the validation criterion for early stopping and for the epoch kept: "loss" (the thesis) or
        "metrics", the sum of the MPJPE and AAE % of noise left through forward kinematics (the loss is
        mostly squared error and can fall while MPJPE rises).
    stride : frames between the starts of training windows (centred windows; a causal model uses every frame).
    clips_per_epoch : for an any-skeleton model (:mod:`processing.training.train_any`), how many of the
        training clips that are files (not embedded or SMPL-retargeted clips) each epoch draws, one noisy copy
        each; 0 takes them all.
    init : a checkpoint (``.pt``) whose weights the network starts from instead of its initialisation (a
        fine-tune: e.g. the any-skeleton network trained on motion capture, trained further on one skeleton's
        clips); its model config must build the same network. Empty: start from the initialisation.
    threads : torch CPU threads. 1 by default: on a shared 2-core machine two threads that each wait for the
        other run several times slower than one (measured by bench/bench_lstm.py).
    """

    train_clips: list[str] = Field(default_factory=list)
    validation_clips: list[str] = Field(default_factory=list)
    noise: dict[str, Any] = Field(default_factory=lambda: {"model": "final", "params": {}})
    noise_mix: list[dict[str, Any]] = Field(default_factory=list)
    fresh_noise: bool = False
    noise_copies: int = 1
    validation_copies: int = 1
    mirror: bool = False
    yaw: bool = False
    speed: list[float] | None = None
    tile_seconds: float = 0.0
    acc_weight: float = 0.25
    position_weight: float = 0.0
    rotation_weight: float = 1.0
    position_loss: str = "squared"
    epochs: int = 100
    patience: int = 3
    select: str = "loss"
    batch_size: int = 64
    lr: float = 1e-3
    stride: int = 8
    seed: int = 0
    threads: int = 1
    clips_per_epoch: int = 0
    init: str = ""

    @model_validator(mode="after")
    def _check(self) -> TrainConfig:
        for name in ("train_clips", "validation_clips"):
            clips = getattr(self, name)
            if not isinstance(clips, list) or not all(isinstance(c, str) for c in clips):
                raise ValueError(f"{name} must be a list of clip names or paths, got {clips!r}")
        if not isinstance(self.noise_mix, list):
            raise ValueError(f"noise_mix must be a list of noise mappings, got {self.noise_mix!r}")
        for name, spec in [("noise", self.noise)] + [(f"noise_mix[{i}]", n) for i, n in enumerate(self.noise_mix)]:
            if not isinstance(spec, dict) or not isinstance(spec.get("model"), str):
                raise ValueError(f"{name} must be a mapping with a 'model' name, got {spec!r}")
            if not isinstance(spec.get("params", {}), dict):
                raise ValueError(f"{name}.params must be a mapping, got {spec.get('params')!r}")
        if self.speed is not None:
            if not (isinstance(self.speed, list | tuple) and len(self.speed) == 2):
                raise ValueError(f"speed must be [low, high] or null, got {self.speed!r}")
            check_float("speed[0]", self.speed[0], 0.1)
            check_float("speed[1]", self.speed[1], self.speed[0])
        check_float("tile_seconds", self.tile_seconds, 0.0)
        for name in ("acc_weight", "position_weight", "rotation_weight"):
            check_float(name, getattr(self, name), 0.0)
        if self.position_weight == 0 and self.rotation_weight == 0:
            raise ValueError("position_weight and rotation_weight are both 0: the loss would not see the pose")
        check_float("lr", self.lr, 1e-7, 1.0)
        if self.position_loss not in ("squared", "euclidean"):
            raise ValueError(f"position_loss must be 'squared' or 'euclidean', got {self.position_loss!r}")
        if not isinstance(self.init, str) or (self.init and not self.init.endswith(".pt")):
            raise ValueError(f"init must be a checkpoint path ending in .pt (or empty), got {self.init!r}")
        if self.select not in ("loss", "metrics"):
            raise ValueError(f"select must be 'loss' or 'metrics', got {self.select!r}")
        for name, low in (("noise_copies", 1), ("validation_copies", 1), ("epochs", 1), ("patience", 1),
                          ("batch_size", 1),
                          ("stride", 1), ("seed", 0), ("threads", 1), ("clips_per_epoch", 0)):
            check_int(name, getattr(self, name), low)
        return self

    @classmethod
    def from_dict(cls, data: Any, where: str = "train config") -> TrainConfig:
        return cls._parse(data, where)

    def replace(self, **changes: Any) -> TrainConfig:
        """A copy with ``changes``, validated again."""
        return TrainConfig.from_dict({**self.to_dict(), **changes}, where="train config")
