"""Torch-free inference: a network exported to ONNX at training time, run with onnxruntime.

:func:`processing.training.checkpoint.save` writes, next to every ``.pt`` checkpoint, an ``.onnx`` file
with the same network (:mod:`processing.training.export`) and, in its metadata under the key
``"jitterlab"``, the JSON of the model config, skeleton, post filter, split and validation metrics. Building
stimuli needs only this file, numpy, scipy and onnxruntime. Its output equals the torch network's within 1e-5
(float32 arithmetic in a different order; ``tests/processing/test_lstm_onnx.py``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from processing.motion import Motion
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.pipeline import cached_loader, check_skeleton, denoise_with

__all__ = ["FORMAT", "META_KEY", "OnnxModel", "load", "load_cached", "denoise"]

FORMAT = "jitterlab-smoother-onnx/1"
META_KEY = "jitterlab"


@dataclass(frozen=True)
class OnnxModel:
    """A loaded ONNX smoother: the onnxruntime session and the metadata recorded at export."""

    path: str
    session: Any
    model: ModelConfig
    skeleton: dict[str, Any]
    post_filter: dict[str, Any] | None
    meta: dict[str, Any]

    def check_skeleton(self, skeleton: Any, where: str = "motion") -> None:
        check_skeleton(self.skeleton, skeleton, self.path, where, self.model.any_skeleton)

    def run(self, windows: np.ndarray) -> np.ndarray:
        """(N, L, C * F) float32 windows -> (N, L, F) network outputs."""
        return self.session.run(None, {"x": np.ascontiguousarray(windows, dtype=np.float32)})[0]


def load(path: str | Path) -> OnnxModel:
    """Read an exported smoother; a missing, corrupt or foreign file is an error naming it.

    One intra-op and one inter-op thread: deterministic, and polite on a shared machine.
    """
    try:
        import onnxruntime as ort
    except ImportError:
        raise ImportError("running a learned smoother needs onnxruntime: pip install 'jitterlab[process]'") from None
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"{where}: no such model file")
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.log_severity_level = 3
    try:
        session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own Fail / InvalidGraph / InvalidArgument types
        raise ValueError(f"{where}: not a readable ONNX model ({type(exc).__name__})") from None
    raw = session.get_modelmeta().custom_metadata_map.get(META_KEY)
    try:
        meta = json.loads(raw) if raw else None
    except json.JSONDecodeError:
        meta = None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"{where}: not a jitterlab smoother (no {META_KEY!r} metadata of format {FORMAT!r})")
    model = ModelConfig.from_dict(meta["model"], where=f"{where}: model")
    return OnnxModel(where, session, model, meta["skeleton"], meta.get("post_filter"), meta)


load_cached = cached_loader(load, "model")
""":func:`load`, remembering the last few files; a file changed on disk is read again."""


def denoise(model: OnnxModel, motion: Motion) -> np.ndarray:
    """Smoothed local rotations (T, J, 4) of ``motion`` by the exported network."""
    return denoise_with(model.run, model.model, motion)
