"""The ``.pt`` checkpoint: weights plus everything needed to use and to reproduce them, in plain types.

Layout (a dict saved by ``torch.save``)::

    format      "jitterlab-lstm/1"
    weights     the network's state_dict (tensors)
    model       ModelConfig.to_dict()
    train       TrainConfig.to_dict()  (seed, noise model and its parameters, augmentation, loss weights)
    skeleton    {"name", "joint_names", "parents", "offsets"}
    split       {"train": [...], "validation": [...], "test": [...]} clip names
    metrics     validation metrics (MPJPE/AAE, noisy and smoothed, % of noise left)
    history     [{"epoch", "train_loss", "validation_loss"}, ...]
    post_filter null or {"method": name, "params": {...}}: a filter run after the network (the hybrid, 5.2.6)

It is read with ``torch.load(weights_only=True)``, which unpickles tensors and plain containers only, so a
checkpoint from elsewhere cannot run code.
"""

from __future__ import annotations

import io
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from processing.skeletons import Skeleton
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.pipeline import cached_loader, check_skeleton
from processing.training.config import TrainConfig
from processing.training.model import Net, build_model

__all__ = ["FORMAT", "Checkpoint", "save", "load", "load_cached", "export_again"]

FORMAT = "jitterlab-lstm/1"
_KEYS = ("format", "weights", "model", "train", "skeleton", "split", "metrics", "history", "post_filter")
# What the .onnx beside a checkpoint records (runtime.OnnxModel reads it).
_ONNX_KEYS = ("model", "train", "skeleton", "split", "metrics", "post_filter")


@dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint: the network in eval mode and its recorded metadata."""

    path: str
    net: Net
    model: ModelConfig
    train: TrainConfig
    skeleton: dict[str, Any]
    split: dict[str, list[str]]
    metrics: dict[str, float]
    history: list[dict[str, float]]
    post_filter: dict[str, Any] | None

    def check_skeleton(self, skeleton: Skeleton, where: str = "motion") -> None:
        """ValueError unless ``skeleton`` has the joint names and parents this network was trained for."""
        check_skeleton(self.skeleton, skeleton, self.path, where, self.model.any_skeleton)


def save(path: str | Path, result: Any, post_filter: dict[str, Any] | None = None, onnx: bool = True) -> Path:
    """Write ``result`` (a :class:`processing.training.train.TrainResult`) to ``path``.

    Written to a temporary file and renamed, so an interrupted save never leaves a half-written checkpoint.
    With ``onnx`` the same network goes to ``path`` with ``.onnx`` for its suffix, with the metadata that
    torch-free inference reads (:mod:`processing.smoothing.lstm.runtime`); the ``"lstm"`` method prefers it.
    """
    path = Path(path)
    if path.suffix != ".pt":
        raise ValueError(f"checkpoint path must end in .pt, got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "weights": {k: v.detach().clone() for k, v in result.net.state_dict().items()},
        "model": result.model.to_dict(),
        "train": result.train.to_dict(),
        "skeleton": result.skeleton.to_dict(),
        "split": {k: list(v) for k, v in result.split.items()},
        "metrics": {k: float(v) for k, v in result.metrics.items()},
        "history": [dict(row) for row in result.history],
        "post_filter": post_filter,
    }
    # Serialised in memory: torch names the zip's inner folder after the file, and the temporary file has a
    # random name, which would make the same checkpoint differ byte for byte.
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".pt.tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(buffer.getvalue())
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a checkpoint is meant to be shared and committed
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    if onnx:
        meta = {k: payload[k] for k in _ONNX_KEYS}
        _export(result.net, result.model, result.skeleton.n_joints, path, meta)
    return path


def _export(net: Net, model: ModelConfig, n_joints: int, path: Path, meta: dict[str, Any]) -> Path:
    from processing.training.export import export_onnx
    from processing.training.model import correction_is_zero

    # Inference skips a graph whose output is its first estimate (runtime.OnnxModel.zero_correction).
    meta = {**meta, "zero_correction": correction_is_zero(net)}
    return export_onnx(net, model.input_width(n_joints), model.seq_len, path.with_suffix(".onnx"), meta)


def export_again(path: str | Path) -> Path:
    """Write the ``.onnx`` beside the checkpoint ``path`` again from its weights and metadata, and return its path:
    brings a file exported with a fixed window length (before round 12, CHANGELOG) to a dynamic time axis."""
    ckpt = load(path)
    as_saved = {"model": ckpt.model.to_dict(), "train": ckpt.train.to_dict()}  # the configs in plain types
    meta = {k: as_saved[k] if k in as_saved else getattr(ckpt, k) for k in _ONNX_KEYS}
    return _export(ckpt.net, ckpt.model, len(ckpt.skeleton["joint_names"]), Path(path), meta)


def load(path: str | Path) -> Checkpoint:
    """Read a checkpoint; a missing, corrupt or foreign file is an error naming it.

    Raises
    ------
    FileNotFoundError : no such file
    ValueError : not a jitterlab LSTM checkpoint, or one whose contents do not fit together
    """
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"{where}: no such checkpoint file")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError, zipfile errors ...
        raise ValueError(f"{where}: not a readable checkpoint ({type(exc).__name__}: {_first_line(exc)})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"{where}: not a jitterlab LSTM checkpoint (format {found!r}, expected {FORMAT!r})")
    missing = [k for k in _KEYS if k not in data]
    if missing:
        raise ValueError(f"{where}: checkpoint lacks {missing}")
    model = ModelConfig.from_dict(data["model"], where=f"{where}: model")
    train = TrainConfig.from_dict(data["train"], where=f"{where}: train")
    skeleton = data["skeleton"]
    if not isinstance(skeleton, dict) or not {"name", "joint_names", "parents"} <= set(skeleton):
        raise ValueError(f"{where}: checkpoint skeleton must hold name, joint_names and parents")
    net = build_model(model, len(skeleton["joint_names"]))
    try:
        net.load_state_dict(data["weights"])
    except (RuntimeError, TypeError, AttributeError) as exc:
        raise ValueError(f"{where}: weights do not fit the recorded model config ({_first_line(exc)})") from None
    net.eval()
    return Checkpoint(where, net, model, train, skeleton, data["split"], data["metrics"], data["history"],
                      data["post_filter"])


load_cached = cached_loader(load, "checkpoint")
""":func:`load`, remembering the last few files; a file changed on disk is read again."""


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0][:200] if text else "no detail"
