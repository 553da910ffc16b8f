"""A running median over time, as a jitterlab smoothing method (an example plugin).

A median of ``window_length`` frames removes a spike shorter than half the window entirely, where a mean
would smear it over the window; it is the classic filter for outliers (Tukey 1977). jitterlab calls it with
the unrolled quaternion channels of all joints, shape (T, 4 J), and renormalises the result.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import median_filter

from processing.smoothing import Method, Param

__all__ = ["MEDIAN", "running_median"]
__version__ = "0.1.0"


def running_median(x: np.ndarray, fps: float, *, window_length: int = 5) -> np.ndarray:
    """Median of each channel over a centred window of ``window_length`` frames.

    Parameters
    ----------
    x : ndarray, shape (T, C)
        Channels over time.
    fps : float
        Frame rate (unused: the window is in frames; jitterlab converts ``"0.2s"`` before the call).
    window_length : int
        Odd number of frames. The ends repeat the first and last frame (``mode="nearest"``).

    Returns
    -------
    ndarray, shape (T, C)
    """
    # size=(w, 1): along time only, every channel at once.
    return median_filter(np.asarray(x, dtype=np.float64), size=(window_length, 1), mode="nearest")


def _check(params: dict, n_frames: int, fps: float) -> None:
    if params["window_length"] > n_frames:
        raise ValueError(f"median: parameter 'window_length' ({params['window_length']} frames) is longer than "
                         f"the clip ({n_frames} frames)")


MEDIAN = Method(
    name="median",
    summary="running median over time (example plugin)",
    params=(Param("window_length", int, default=5, low=1, unit="frames", seconds=True, odd=True,
                  help="odd window in frames, or seconds such as '0.2s'", grid=(3, 5, 7, 9, 13)),),
    filter=running_median,
    check=_check,
)
