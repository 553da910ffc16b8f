"""Exporting a trained torch network to ONNX, with the metadata that torch-free inference needs."""

from __future__ import annotations

import io
import json
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import torch

from processing.smoothing.lstm.runtime import FORMAT, META_KEY

__all__ = ["OPSET", "export_onnx"]

# Opset 17: LSTM, Conv and Einsum as the network uses them; onnxruntime >= 1.14 runs it.
OPSET = 17


def export_onnx(net: torch.nn.Module, n_inputs: int, seq_len: int, path: str | Path, meta: dict[str, Any]) -> Path:
    """Write ``net`` (eval mode) as ONNX to ``path``: input ``x`` (N, seq_len, n_inputs) float32, output ``y``.

    The batch and time axes are dynamic (a convolutional network is run on long windows,
    :func:`processing.smoothing.lstm.windows.cut_context`; :func:`processing.training.checkpoint.export_again`
    brings an older file to that). ``meta`` (plain JSON types) is stored under the metadata key ``"jitterlab"``
    with ``"format"`` added. Written to a temporary file and renamed, like the checkpoint.
    """
    import onnx

    path = Path(path)
    net.eval()
    example = torch.zeros(2, seq_len, n_inputs)
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        # The TorchScript exporter warns about batch_first LSTMs and its own deprecation; the graph is checked
        # against torch by tests/processing/test_lstm_onnx.py.
        warnings.simplefilter("ignore")
        # torch types `f` as a path, but writes to a binary file object just as well
        torch.onnx.export(net, (example,), buffer, input_names=["x"], output_names=["y"],  # type: ignore[arg-type]
                          dynamic_axes={"x": {0: "n", 1: "length"}, "y": {0: "n", 1: "length"}},
                          opset_version=OPSET, dynamo=False)
    proto = onnx.load_from_string(buffer.getvalue())
    entry = proto.metadata_props.add()
    entry.key, entry.value = META_KEY, json.dumps({"format": FORMAT, **meta}, sort_keys=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".onnx.tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(proto.SerializeToString())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
