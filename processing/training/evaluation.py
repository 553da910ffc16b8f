"""Scoring a smoother on (noisy, clean) pairs: MPJPE and acceleration error, and the % of noise left."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from processing.motion import Motion

__all__ = ["percent_left"]


def percent_left(pairs: list[tuple[Motion, Motion]], smoother: Callable[[Motion], Motion]) -> dict[str, float]:
    """Frame-weighted MPJPE (mm) and acceleration error (mm/frame^2) through forward kinematics.

    Parameters
    ----------
    pairs : list of (noisy, clean) Motions of equal length
    smoother : noisy Motion -> smoothed Motion

    Returns
    -------
    dict with ``noisy_mpjpe_mm``, ``mpjpe_mm``, ``mpjpe_left_pct`` (smoothed as % of noisy, the thesis's
    "% of noise", tables 4.8 and 4.10), and the same three for ``aae``.
    """
    from processing import metrics

    if not pairs:
        raise ValueError("pairs must hold at least one (noisy, clean) pair")
    rows = np.empty((len(pairs), 5))
    for i, (noisy, clean) in enumerate(pairs):
        smoothed = smoother(noisy)
        rows[i] = (noisy.n_frames, metrics.mpjpe(noisy, clean), metrics.mpjpe(smoothed, clean),
                   metrics.acceleration_error(noisy, clean), metrics.acceleration_error(smoothed, clean))
    w = rows[:, 0] / rows[:, 0].sum()
    noisy_mpjpe, mpjpe, noisy_aae, aae = (float(w @ rows[:, k]) for k in range(1, 5))
    return {"noisy_mpjpe_mm": noisy_mpjpe, "mpjpe_mm": mpjpe, "mpjpe_left_pct": 100 * mpjpe / noisy_mpjpe,
            "noisy_aae_mm": noisy_aae, "aae_mm": aae, "aae_left_pct": 100 * aae / noisy_aae}
