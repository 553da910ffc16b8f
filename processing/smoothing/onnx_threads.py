"""How many threads onnxruntime may use for jitterlab's networks (the learned smoothers, ``spline_prior``)."""

from __future__ import annotations

import os

__all__ = ["THREADS_ENV", "threads_from_env"]

# onnxruntime's intra-op threads when a loader is not told: one unless this variable says more (a positive integer).
THREADS_ENV = "JITTERLAB_ONNX_THREADS"


def threads_from_env() -> int:
    """The intra-op thread count :data:`THREADS_ENV` asks for, 1 when it is unset."""
    raw = os.environ.get(THREADS_ENV, "1").strip()
    if not raw.isdigit() or int(raw) < 1:
        raise ValueError(f"{THREADS_ENV} must be a positive integer, got {raw!r}")
    return int(raw)
