"""Cutting a clip into network windows, and putting the predictions back together.

Padding is defined, not improvised, so that a clip shorter than the window (or the first frames of any clip)
gets a prediction: frames beyond either end of the clip repeat the clip's first or last frame ("edge" padding,
a character standing still). Training uses the same padding, so the network has seen it.

``causal`` (the thesis): the prediction for frame t is the last output of the window of frames t-L+1 .. t, the
window before frame 0 padded with frame 0. Every frame gets one window.

``centred``: windows of L frames start every H = L - 2 Q frames, Q = L // 4; each window contributes its middle
H frames, so every prediction sees at least Q frames on each side. The clip is padded with Q frames in front and
enough at the end to fill the last window.

``cut_context`` (a convolutional network, whose output at a frame depends on at most ``margin`` frames each
side, :attr:`ModelConfig.context`): as few windows as :data:`CONTEXT_FRAMES` allows, each predicting ``hop``
frames with ``margin`` frames of context on both sides, so that every prediction is the one of the whole clip,
edge-padded by ``margin``, in one sequence, and each frame is computed about once instead of twice.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

__all__ = ["CONTEXT_FRAMES", "edge_pad", "cut", "stitch", "cut_context", "stitch_context"]

# Most frames one window of ``cut_context`` predicts: bounds a network call's memory on long clips; the
# margins cost 2 margin / hop more frames.
CONTEXT_FRAMES = 2048


def edge_pad(x: np.ndarray, before: int, after: int) -> np.ndarray:
    """``x`` (T, ...) with its first frame repeated ``before`` times in front and its last ``after`` times behind."""
    return np.pad(x, [(before, after)] + [(0, 0)] * (x.ndim - 1), mode="edge")


def _centred_geometry(n_frames: int, seq_len: int) -> tuple[int, int, int]:
    margin = seq_len // 4
    hop = seq_len - 2 * margin
    n_windows = -(-n_frames // hop)
    return margin, hop, n_windows


def cut(x: np.ndarray, seq_len: int, window: str, stride: int = 1) -> np.ndarray:
    """Windows of ``x``.

    Parameters
    ----------
    x : ndarray, shape (T, F)
    seq_len : int, frames per window (L)
    window : "causal" or "centred"
    stride : int
        Frames between window starts. Inference uses 1 (causal) and 0, meaning the hop H (centred); training
        may take other strides.

    Returns
    -------
    ndarray, shape (N, L, F): a view where possible. Causal with stride 1 gives N = T windows, one per frame;
    centred with ``stride=0`` gives the inference windows (see the module docstring).
    """
    if x.ndim != 2 or x.shape[0] < 1:
        raise ValueError(f"x must have shape (T, F) with T >= 1, got {x.shape}")
    if window == "causal":
        return _slide(edge_pad(x, seq_len - 1, 0), seq_len, stride)
    if window != "centred":
        raise ValueError(f"window must be 'causal' or 'centred', got {window!r}")
    margin, hop, n_windows = _centred_geometry(x.shape[0], seq_len)
    after = max(n_windows * hop + 2 * margin - x.shape[0] - margin, 0)
    return _slide(edge_pad(x, margin, after), seq_len, hop if stride == 0 else stride)


def _slide(padded: np.ndarray, length: int, step: int) -> np.ndarray:
    """(N, length, F) views of ``padded`` (T', F), one every ``step`` frames from its first."""
    return sliding_window_view(padded, length, axis=0)[::step].transpose(0, 2, 1)


def stitch(windows: np.ndarray, n_frames: int, seq_len: int, window: str) -> np.ndarray:
    """The per-frame predictions from the network's outputs on the inference windows of :func:`cut`.

    Parameters
    ----------
    windows : ndarray, shape (N, L, F): outputs for ``cut(x, seq_len, window, stride=1 or 0)``
    n_frames : int, T of the clip

    Returns
    -------
    ndarray, shape (T, F)
    """
    if window == "causal":
        return windows[:, -1]
    return stitch_context(windows, n_frames, seq_len // 4)  # the middle H = L - 2 Q frames of each


def cut_context(x: np.ndarray, margin: int, longest: int = CONTEXT_FRAMES) -> np.ndarray:
    """Windows of ``x`` for a network whose output at a frame depends on ``margin`` frames each side at most.

    Parameters
    ----------
    x : ndarray, shape (T, F), T >= 1
    margin : int >= 0, frames of context each side (:attr:`ModelConfig.context`)
    longest : int >= 1, most frames a window predicts

    Returns
    -------
    ndarray, shape (N, H + 2 margin, F), a view: N = ceil(T / longest) windows predicting H = ceil(T / N)
    frames each, every ``H`` frames, of ``x`` edge-padded by ``margin`` in front and at least ``margin`` behind.
    """
    if x.ndim != 2 or x.shape[0] < 1:
        raise ValueError(f"x must have shape (T, F) with T >= 1, got {x.shape}")
    if not isinstance(margin, int) or margin < 0:
        raise ValueError(f"margin must be an integer >= 0, got {margin!r}")
    if not isinstance(longest, int) or longest < 1:
        raise ValueError(f"longest must be an integer >= 1, got {longest!r}")
    n_windows = -(-x.shape[0] // longest)
    hop = -(-x.shape[0] // n_windows)
    return _slide(edge_pad(x, margin, n_windows * hop + margin - x.shape[0]), hop + 2 * margin, hop)


def stitch_context(windows: np.ndarray, n_frames: int, margin: int) -> np.ndarray:
    """The per-frame predictions (T, F) from a network's outputs (N, H + 2 margin, F) on :func:`cut_context`'s
    windows: each window's middle H frames, in order."""
    hop = windows.shape[1] - 2 * margin
    if hop < 1:
        raise ValueError(f"windows of {windows.shape[1]} frames hold no prediction inside margins of {margin}")
    return windows[:, margin:margin + hop].reshape(-1, windows.shape[-1])[:n_frames]
