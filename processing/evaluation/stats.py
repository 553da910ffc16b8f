"""Confidence intervals for the tables: each pooled error, and each method's paired difference from the best filter.

The unit is a case (clip, noise seed). A table's figure is the frame-weighted mean over cases, which is a mean
over clips weighted by their share of the frames of per-clip means over seeds. The interval treats the clips
as strata, fixed, and the noise seeds as independent draws within each clip: its variance is
``sum_c W_c^2 s_c^2 / n_c`` (``W_c`` the clip's share of the frames, ``s_c^2`` the variance over its ``n_c``
seeds), with a Student t quantile at Welch-Satterthwaite's degrees of freedom. It says how much a figure would
move with other noise draws on the same clips; it does not cover other clips. A paired comparison applies the
same to the per-case difference between two methods on the same cases, which removes what the cases share.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = ["LEVEL", "stratified_mean_ci"]

LEVEL = 0.95


def stratified_mean_ci(values: np.ndarray, strata: Sequence[str], weights: np.ndarray,
                       level: float = LEVEL) -> tuple[float, float, float]:
    """Frame-weighted mean of per-case ``values`` and its ``level`` interval, clips as strata.

    Parameters
    ----------
    values : ndarray, shape (N,)
        One figure per case.
    strata : sequence of str, length N
        The clip of each case; a clip's cases are its noise seeds and have the same weight.
    weights : ndarray, shape (N,)
        Frames of each case.
    level : float
        Coverage in (0, 1).

    Returns
    -------
    mean, low, high : float
        ``low = high = nan`` when no clip has two seeds (no spread to estimate).
    """
    v = np.asarray(values, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if v.ndim != 1 or v.shape != w.shape or len(strata) != v.size or v.size == 0:
        raise ValueError(f"values, strata and weights must be 1-D of one length, got {v.shape}, {len(strata)}, "
                         f"{w.shape}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    mean = float(np.sum(w * v) / np.sum(w))
    labels, inverse = np.unique(np.asarray(strata), return_inverse=True)
    n = np.bincount(inverse, minlength=labels.size).astype(np.float64)
    share = np.bincount(inverse, weights=w, minlength=labels.size) / np.sum(w)
    if np.all(n < 2):
        return mean, float("nan"), float("nan")
    clip_mean = np.bincount(inverse, weights=v, minlength=labels.size) / n
    squares = np.bincount(inverse, weights=(v - clip_mean[inverse]) ** 2, minlength=labels.size)
    several = n >= 2
    part = share[several] ** 2 * squares[several] / (n[several] - 1) / n[several]
    var = float(np.sum(part))
    if var == 0.0:
        return mean, mean, mean
    df = var**2 / float(np.sum(part**2 / (n[several] - 1)))
    half = float(stats.t.ppf(0.5 + level / 2, df)) * np.sqrt(var)
    return mean, mean - half, mean + half
