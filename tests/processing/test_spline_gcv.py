"""The GCV smoothing spline against scipy's (which minimises the same score one channel at a time), and on
inputs with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline

from processing.smoothing import resolve, smooth_channels
from processing.smoothing.gcv import CHUNK_FRAMES, gcv_lam


def _channels(n_frames: int, seed: int = 5) -> np.ndarray:
    """Sines of several periods with white noise of several levels: GCV's optimum lies well inside
    scipy's search range (0, T) for these."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames)[:, None]
    periods, levels = rng.uniform(3, 8, 6), rng.uniform(0.01, 0.1, 6)
    return np.sin(t / periods) + rng.normal(0, 1, (n_frames, 6)) * levels


@pytest.mark.parametrize("n_frames", [30, 90, 400])
def test_classical_gcv_gives_scipys_lam_none_spline(n_frames) -> None:
    x = _channels(n_frames)
    g, lam = gcv_lam(x, gamma=1.0)
    frames = np.arange(n_frames, dtype=np.float64)
    # Near interpolation (lam -> 0) the score can have several shallow minima, where scipy's bounded Brent
    # search and this grid search may settle in different ones; elsewhere both find the same one.
    clear = np.flatnonzero((lam > 0.1) & (lam < n_frames))
    assert len(clear) >= 5
    for c in clear:
        reference = make_smoothing_spline(frames, x[:, c])  # lam=None: scipy minimises the GCV score
        # log(lam) is refined to 1e-4 (gcv.LOG_LAM_TOLERANCE), scipy's lam to its Brent tolerance
        np.testing.assert_allclose(g[:, c], reference(frames), rtol=0, atol=1e-5)


def test_a_larger_gamma_smooths_more() -> None:
    x = _channels(150)
    _, lam1 = gcv_lam(x, gamma=1.0)
    _, lam2 = gcv_lam(x, gamma=1.4)
    assert np.all(lam2 > lam1)


def test_white_noise_gives_the_least_squares_line_and_a_line_passes() -> None:
    rng = np.random.default_rng(0)
    frames = np.arange(80, dtype=np.float64)
    noise = rng.normal(0, 0.05, (80, 4)) + 0.3 + 0.01 * frames[:, None]
    fit = np.column_stack([np.polyval(np.polyfit(frames, noise[:, c], 1), frames) for c in range(4)])
    out = smooth_channels(noise, "spline_gcv", fps=30)
    assert np.abs(out - fit).max() < 0.01  # a fifth of the noise's sd: no structure left to keep
    line = np.column_stack([0.3 + 0.01 * frames, -2.0 * frames])
    np.testing.assert_allclose(smooth_channels(line, "spline_gcv", fps=30), line, atol=1e-8)


def test_a_long_clip_in_pieces_matches_scipy_on_the_whole_clip() -> None:
    n_frames = 2 * CHUNK_FRAMES + 300
    rng = np.random.default_rng(1)
    t = np.arange(n_frames, dtype=np.float64)
    clean = np.sin(t / 15.0)
    x = (clean + rng.normal(0, 0.1, n_frames))[:, None]
    out = smooth_channels(x, "spline_gcv", fps=60, gamma=1.0)[:, 0]
    whole = make_smoothing_spline(t, x[:, 0])(t)
    # each piece chooses its own lam, so the fits differ a little; both are far closer to the clean signal
    # than the noise (sd 0.1) is, and close to each other
    assert np.abs(out - whole).max() < 0.02
    assert np.sqrt(np.mean((out - clean) ** 2)) < 1.1 * np.sqrt(np.mean((whole - clean) ** 2))


def test_each_channel_is_fitted_as_if_alone() -> None:
    # What lets a long clip's pieces be fitted in one call (gcv_spline): channels side by side do not interact,
    # neither in the spline nor in the refinement of each one's lam.
    x = _channels(CHUNK_FRAMES, seed=2)
    together, lam = gcv_lam(x, gamma=2.0)
    for part in (slice(0, 1), slice(1, 4), slice(4, 6)):
        alone, lam_alone = gcv_lam(x[:, part], gamma=2.0)
        # Equal but for the last bits of a matrix product whose blocking depends on the number of columns.
        np.testing.assert_allclose(lam[part], lam_alone, rtol=1e-9)
        np.testing.assert_allclose(together[:, part], alone, rtol=0, atol=1e-10)


def test_gamma_below_one_and_too_short_clips_are_refused() -> None:
    with pytest.raises(ValueError, match="gamma"):
        resolve("spline_gcv", {"gamma": 0.9}, n_frames=50, fps=30)
    with pytest.raises(ValueError, match="at least 4 frames"):
        resolve("spline_gcv", {}, n_frames=3, fps=30)
