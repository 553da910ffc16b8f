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
from processing.smoothing.lstm.pipeline import cached_loader, check_skeleton, denoise_with, zero_correction_output
from processing.smoothing.onnx_session import THREADS_ENV, open_session, threads_from_env

__all__ = ["FORMAT", "META_KEY", "THREADS_ENV", "OnnxModel", "load", "load_cached", "threads_from_env", "denoise"]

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

    @property
    def any_length(self) -> bool:
        """Whether the graph takes windows of any length. Older exports (CHANGELOG, round 12) fixed it at the
        training window's; such a file is run in windows of that length, as before."""
        return not isinstance(self.session.get_inputs()[0].shape[1], int)

    def check_skeleton(self, skeleton: Any, where: str = "motion") -> None:
        check_skeleton(self.skeleton, skeleton, self.path, where, self.model.any_skeleton)

    @property
    def zero_correction(self) -> bool:
        """Whether the file is a network whose correction is zero (recorded at export: its head's weights are
        all zero, the untrained network that the DeepMimic, SMPL and any-skeleton defaults kept), so that its
        output is its first estimate and :meth:`run` computes that instead of running the graph."""
        return self.meta.get("zero_correction") is True

    def run(self, windows: np.ndarray) -> np.ndarray:
        """(N, L, C * F) float32 windows -> (N, L, F) network outputs."""
        if self.zero_correction:  # the same numbers as the graph (tests/processing/test_zero_correction.py)
            return zero_correction_output(windows, self.model)
        return self.session.run(None, {"x": np.ascontiguousarray(windows, dtype=np.float32)})[0]


def load(path: str | Path, threads: int | None = None) -> OnnxModel:
    """Read an exported smoother; a missing, corrupt or foreign file is an error naming it.

    ``threads``: onnxruntime's intra-op threads (default :func:`threads_from_env`, i.e. one: polite beside the
    builder's own worker processes). The output does not depend on it: the LSTM kernels split the batch, not
    a sum, so 1 and 2 threads give the same bits (tests/processing/test_lstm_onnx.py). One inter-op thread.
    """
    threads = threads_from_env() if threads is None else threads
    if not isinstance(threads, int) or isinstance(threads, bool) or threads < 1:
        raise ValueError(f"threads must be a positive integer, got {threads!r}")
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"{where}: no such model file")
    session = open_session(path, threads)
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
""":func:`load` (threads from :data:`THREADS_ENV`), remembering the last few files; a file changed on disk is read
again; ``load_cached.cache_clear()`` forgets them (after a change of the variable)."""


def denoise(model: OnnxModel, motion: Motion) -> np.ndarray:
    """Smoothed local rotations (T, J, 4) of ``motion`` by the exported network."""
    return denoise_with(model.run, model.model, motion, any_length=model.any_length)
