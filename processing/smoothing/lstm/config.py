"""What a model is and how it is trained, as plain dataclasses that a checkpoint stores as plain dicts.

Checkpoints are read with ``torch.load(weights_only=True)``, which accepts tensors, numbers, strings, lists and
dicts only; so every config here round-trips through :meth:`to_dict` / ``from_dict`` and holds nothing else.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from processing.smoothing.lstm.features import width

__all__ = [
    "ModelConfig", "TrainConfig", "WINDOWS", "DEFAULT_POST_FILTER", "thesis_model", "default_model", "default_train",
    "residual_model", "residual_train", "preset",
]

# "causal": the window ends at the predicted frame and only its last frame is used (the thesis, 3.4.2).
# "centred": every frame of the window is predicted; inference keeps the middle half of overlapping windows.
WINDOWS = ("causal", "centred")

# The hybrid (thesis 5.2.6): the default network's output goes through this filter, chosen on the validation
# split's MPJPE % + AAE % among Butterworth cutoffs 3.8, 4.5, 5 and 6 Hz; see models/README.md.
DEFAULT_POST_FILTER: dict[str, Any] | None = {"method": "butterworth", "params": {"cutoff": 4.5}}


def _from_dict(cls, data: Any, where: str):
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a mapping, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"{where} has unknown key(s) {unknown}; known keys are {sorted(names)}")
    return cls(**data)


def _check_int(name: str, value: Any, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")


def _check_float(name: str, value: Any, low: float, high: float | None = None) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and value >= low
    if not ok or (high is not None and value > high):
        bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be a number {bound}, got {value!r}")


@dataclass(frozen=True)
class ModelConfig:
    """The network and its input/output.

    Attributes
    ----------
    representation : "axis_angle" (thesis) or "rot6d" (continuous 6-D).
    hidden_size, num_layers : LSTM size (thesis: 330 and 2).
    bidirectional : read the window both ways (needs ``window="centred"``).
    residual : predict a correction to the last input block (the noisy pose, or the last filter's output).
    blend : predict, per frame and joint, softmax weights over the input blocks and output their weighted
        mean: a learned, locally adaptive choice between the noisy pose and its filtered versions, which can
        never leave the span of its inputs (so it cannot invent poses on motions unlike its training data).
    window : "causal" or "centred", see ``WINDOWS``.
    seq_len : frames per window.
    dropout : between LSTM layers, training only.
    detail_only : the LSTM reads only the noisy pose minus the last filter's output (the detail the filter
        removed), not the pose itself, so it cannot memorise the few training clips' poses and must learn the
        noise's structure instead. Needs a filter.
    correct_root : let the network change the root's rotation. Off, the root comes from the last input block
        unchanged: a root error moves every joint, and on clips unlike the training data a learned root
        correction cost more MPJPE than it saved (models/README.md).
    filters : [{"method": name, "params": {...}}, ...]: smoothing methods whose outputs are fed to the network
        as further input blocks after the noisy pose. An untrained residual network is then the last filter,
        an untrained blending one mostly the first, and training learns what the filters get wrong.
    per_joint : one bidirectional LSTM with weights shared by all joints, reading each joint's own axis-angle
        channels and correcting the last filter's output by a scale and an offset
        (:mod:`processing.smoothing.lstm.perjoint`). Needs "axis_angle" or "rotvec", a filter, a centred window and
        ``bidirectional``; ``residual``, ``blend`` and ``detail_only`` do not apply.
    """

    representation: str = "axis_angle"
    hidden_size: int = 330
    num_layers: int = 2
    bidirectional: bool = False
    residual: bool = False
    blend: bool = False
    correct_root: bool = True
    detail_only: bool = False
    window: str = "causal"
    seq_len: int = 5
    dropout: float = 0.0
    filters: list[dict[str, Any]] = field(default_factory=list)
    per_joint: bool = False

    def __post_init__(self) -> None:
        width(self.representation)
        if self.per_joint and (self.representation == "rot6d" or not self.filters or self.window != "centred"
                               or not self.bidirectional or self.residual or self.blend or self.detail_only):
            raise ValueError("per_joint=True needs representation 'axis_angle' or 'rotvec', at least one filter, "
                             "window='centred' and bidirectional=True, and excludes residual, blend and detail_only")
        if not isinstance(self.filters, list) or not all(
            isinstance(f, dict) and isinstance(f.get("method"), str) and isinstance(f.get("params", {}), dict)
            for f in self.filters
        ):
            raise ValueError(f"filters must be a list of {{'method': name, 'params': {{...}}}}, got {self.filters!r}")
        if self.detail_only and not self.filters:
            raise ValueError("detail_only=True needs at least one filter (the detail is noisy minus filtered)")
        if self.blend and (self.residual or not self.filters):
            raise ValueError("blend=True needs at least one filter and excludes residual=True")
        _check_int("hidden_size", self.hidden_size, 1)
        _check_int("num_layers", self.num_layers, 1)
        _check_int("seq_len", self.seq_len, 1)
        _check_float("dropout", self.dropout, 0.0, 0.9)
        if self.window not in WINDOWS:
            raise ValueError(f"window must be one of {list(WINDOWS)}, got {self.window!r}")
        if self.bidirectional and self.window == "causal":
            raise ValueError("bidirectional=True needs window='centred': a causal window has no future to read")
        if self.window == "centred" and self.seq_len < 4:
            raise ValueError(f"seq_len must be >= 4 for a centred window, got {self.seq_len}")

    @property
    def feature_width(self) -> int:
        return width(self.representation)

    @property
    def input_copies(self) -> int:
        """Feature blocks per frame in the network's input: the noisy pose, then one per filter."""
        return 1 + len(self.filters)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str = "model config") -> ModelConfig:
        return _from_dict(cls, data, where)


@dataclass(frozen=True)
class TrainConfig:
    """Data, loss and optimiser.

    Attributes
    ----------
    train_clips, validation_clips : clip names or paths for ``processing.load``; empty means the embedded
        clips' default split.
    noise : {"model": name, "params": {...}} for ``processing.noise.apply``.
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
    threads : torch CPU threads. 1 by default: on a shared 2-core machine two threads that each wait for the
        other run several times slower than one (measured by bench/bench_lstm.py).
    """

    train_clips: list[str] = field(default_factory=list)
    validation_clips: list[str] = field(default_factory=list)
    noise: dict[str, Any] = field(default_factory=lambda: {"model": "final", "params": {}})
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

    def __post_init__(self) -> None:
        for name in ("train_clips", "validation_clips"):
            clips = getattr(self, name)
            if not isinstance(clips, list) or not all(isinstance(c, str) for c in clips):
                raise ValueError(f"{name} must be a list of clip names or paths, got {clips!r}")
        if not isinstance(self.noise, dict) or not isinstance(self.noise.get("model"), str):
            raise ValueError(f"noise must be a mapping with a 'model' name, got {self.noise!r}")
        if not isinstance(self.noise.get("params", {}), dict):
            raise ValueError(f"noise.params must be a mapping, got {self.noise.get('params')!r}")
        if self.speed is not None:
            if not (isinstance(self.speed, list | tuple) and len(self.speed) == 2):
                raise ValueError(f"speed must be [low, high] or null, got {self.speed!r}")
            _check_float("speed[0]", self.speed[0], 0.1)
            _check_float("speed[1]", self.speed[1], self.speed[0])
        _check_float("tile_seconds", self.tile_seconds, 0.0)
        for name in ("acc_weight", "position_weight", "rotation_weight"):
            _check_float(name, getattr(self, name), 0.0)
        if self.position_weight == 0 and self.rotation_weight == 0:
            raise ValueError("position_weight and rotation_weight are both 0: the loss would not see the pose")
        _check_float("lr", self.lr, 1e-7, 1.0)
        if self.position_loss not in ("squared", "euclidean"):
            raise ValueError(f"position_loss must be 'squared' or 'euclidean', got {self.position_loss!r}")
        if self.select not in ("loss", "metrics"):
            raise ValueError(f"select must be 'loss' or 'metrics', got {self.select!r}")
        for name, low in (("noise_copies", 1), ("validation_copies", 1), ("epochs", 1), ("patience", 1),
                          ("batch_size", 1),
                          ("stride", 1), ("seed", 0), ("threads", 1)):
            _check_int(name, getattr(self, name), low)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["speed"] = list(self.speed) if self.speed is not None else None
        return d

    @classmethod
    def from_dict(cls, data: Any, where: str = "train config") -> TrainConfig:
        return _from_dict(cls, data, where)

    def replace(self, **changes: Any) -> TrainConfig:
        return dataclasses.replace(self, **changes)


def thesis_model(seq_len: int = 5) -> ModelConfig:
    """The thesis's network (3.4.2): causal, axis-angle, 2 x 330, the last frame of ``seq_len`` predicted."""
    return ModelConfig(seq_len=seq_len)


def residual_model() -> ModelConfig:
    """The previous default: a bidirectional LSTM on 6-D rotations correcting a Gaussian-filtered copy of its input.

    The LSTM reads the detail the Gaussian filter (sigma 2 frames) removed, noisy minus filtered, and outputs a
    correction added to the filtered pose (the root excepted). Centred 32-frame windows, 2 x 64 hidden units
    each way (about 200 000 weights, under 1 MB). Kept for :mod:`processing.smoothing.lstm.ablation`.
    """
    return ModelConfig(representation="rot6d", hidden_size=64, num_layers=2, bidirectional=True,
                       residual=True, window="centred", seq_len=32, correct_root=False, detail_only=True,
                       filters=[{"method": "gaussian", "params": {"sigma": 2.0}}])


def residual_train(seed: int = 0) -> TrainConfig:
    """Training for :func:`residual_model`: fresh noise, every augmentation, a loss on joint positions.

    The position terms are the mean joint distance and acceleration-error length (what MPJPE and AAE measure),
    with ``acc_weight`` 1.5 because the noise's AAE is about 1.5 times smaller than its MPJPE in mm, so both
    "% of noise left" count alike. The kept epoch is the one best on MPJPE % + AAE % over 5 validation draws.
    """
    return TrainConfig(fresh_noise=True, noise_copies=2, validation_copies=5, mirror=True, yaw=True, speed=[0.5, 2.5],
                       tile_seconds=8.0, acc_weight=1.5, position_weight=1.0, rotation_weight=0.01,
                       position_loss="euclidean",
                       epochs=30, patience=8, select="metrics", batch_size=32, lr=1e-3, stride=8, seed=seed)


def default_model() -> ModelConfig:
    """jitterlab's default: the per-joint network (:mod:`processing.smoothing.lstm.perjoint`).

    One bidirectional 2 x 32 LSTM, shared by all joints, reads each joint's unwrapped rotation vector (the
    ``"rotvec"`` representation) and the detail a Gaussian filter (sigma 2 frames) removed, over centred
    64-frame windows, and corrects the filtered rotation by a scale and an offset; the root is the filter's.
    About 38 000 weights. The choice and its figures are in models/README.md.
    """
    return ModelConfig(representation="rotvec", hidden_size=32, num_layers=2, bidirectional=True,
                       window="centred", seq_len=64, correct_root=False, per_joint=True,
                       filters=[{"method": "gaussian", "params": {"sigma": 2.0}}])


def default_train(seed: int = 0) -> TrainConfig:
    """Training for :func:`default_model`: :func:`residual_train` with smaller batches, denser windows, 10 epochs.

    Windows every 4 frames in batches of 16 give the shared network more Adam steps per epoch; 10 epochs keep
    it within about 2.5 minutes on an idle 2-core machine.
    """
    return residual_train(seed).replace(epochs=10, batch_size=16, stride=4)


def preset(name: str) -> tuple[ModelConfig, TrainConfig, dict[str, Any] | None]:
    """(model, training, post filter) of a named preset: ``"default"`` or ``"thesis"``."""
    if name == "default":
        return default_model(), default_train(), DEFAULT_POST_FILTER
    if name == "thesis":
        return thesis_model(), TrainConfig(), None
    raise ValueError(f"preset must be 'default' or 'thesis', got {name!r}")
