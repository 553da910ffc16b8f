"""The vectorised smoothing spline against scipy's per-channel one, and on inputs with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline

from processing.smoothing import resolve, smooth_channels
from processing.smoothing.spline import MAX_FRAMES, smoothing_spline_lam


def _channels(n_frames: int = 120, n_channels: int = 12, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames)[:, None]
    return np.sin(t / rng.uniform(5, 30, n_channels)) + rng.normal(0, rng.uniform(0.001, 0.02, n_channels),
                                                                    (n_frames, n_channels))


@pytest.mark.parametrize("s", [1e-4, 0.0041, 0.03])
def test_each_channel_is_scipys_smoothing_spline_with_residual_s(s) -> None:
    x = _channels()
    g, lam = smoothing_spline_lam(x, s)
    frames = np.arange(x.shape[0], dtype=np.float64)
    solved = np.isfinite(lam) & (lam > 0)
    assert solved.sum() >= 6
    for c in np.flatnonzero(solved):
        reference = make_smoothing_spline(frames, x[:, c], lam=lam[c])(frames)
        np.testing.assert_allclose(g[:, c], reference, rtol=0, atol=1e-7)
        assert np.sum((g[:, c] - x[:, c]) ** 2) == pytest.approx(s, rel=1e-9)


def test_a_line_passes_and_a_loose_s_gives_the_least_squares_line() -> None:
    frames = np.arange(50, dtype=np.float64)
    line = np.column_stack([0.3 + 0.01 * frames, -2.0 * frames])
    np.testing.assert_allclose(smooth_channels(line, "spline", fps=30, s=0.01), line, atol=1e-8)  # 1e-10 of 98
    x = _channels(50, 3)
    fit = np.column_stack([np.polyval(np.polyfit(frames, x[:, c], 1), frames) for c in range(3)])
    loose = float(np.max(np.sum((x - fit) ** 2, axis=0))) * 1.01
    g, lam = smoothing_spline_lam(x, loose)
    assert np.all(np.isinf(lam))
    np.testing.assert_allclose(g, fit, atol=1e-9)


def test_s_zero_interpolates_and_channels_are_independent() -> None:
    x = _channels(40, 5)
    np.testing.assert_allclose(smoothing_spline_lam(x, 0.0)[0], x, atol=1e-10)
    alone = smoothing_spline_lam(x[:, 2:3], 0.001)[0]
    np.testing.assert_allclose(smoothing_spline_lam(x, 0.001)[0][:, 2:3], alone, atol=1e-12)


def test_clip_length_limits_are_errors_naming_the_method() -> None:
    with pytest.raises(ValueError, match="spline: the clip must have 4"):
        resolve("spline", {"s": 0.01}, n_frames=3, fps=30.0)
    with pytest.raises(ValueError, match=str(MAX_FRAMES)):
        resolve("spline", {"s": 0.01}, n_frames=MAX_FRAMES + 1, fps=30.0)
    with pytest.raises(ValueError, match="'s' must be >= 0"):
        resolve("spline", {"s": -1.0}, n_frames=30, fps=30.0)
