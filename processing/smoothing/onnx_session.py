"""onnxruntime sessions for jitterlab's networks (the learned smoothers, ``spline_prior``): how many threads,
and how a file is opened, in one place."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["THREADS_ENV", "threads_from_env", "open_session"]

# onnxruntime's intra-op threads when a loader is not told: one unless this variable says more (a positive integer).
THREADS_ENV = "JITTERLAB_ONNX_THREADS"


def threads_from_env() -> int:
    """The intra-op thread count :data:`THREADS_ENV` asks for, 1 when it is unset."""
    raw = os.environ.get(THREADS_ENV, "1").strip()
    if not raw.isdigit() or int(raw) < 1:
        raise ValueError(f"{THREADS_ENV} must be a positive integer, got {raw!r}")
    return int(raw)


def open_session(path: str | Path, threads: int) -> Any:
    """An onnxruntime session of ``path`` on the CPU with ``threads`` intra-op threads and one inter-op thread;
    an unreadable file is a ValueError naming it."""
    try:
        import onnxruntime as ort
    except ImportError:
        raise ImportError("running a learned network needs onnxruntime: pip install 'jitterlab[process]'") from None
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.log_severity_level = 3
    try:
        return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own Fail / InvalidGraph / InvalidArgument types
        raise ValueError(f"{path}: not a readable ONNX model ({type(exc).__name__})") from None
