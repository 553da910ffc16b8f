"""The AAE budget (research/aae_budget.py): its "as shipped" row is the shipped smoother, and its bias and
jitter parts are the two halves of one linear smoother."""

import numpy as np

from processing import resources, smooth
from processing.evaluation.cases import make_cases, score_motion
from processing.evaluation.conditions import conditions
from research.aae_budget import _versions, budget


def test_as_shipped_row_is_the_shipped_smoothers_score():
    # The budget rebuilds the output from the checkpoint without its spline plus its own spline; the figures
    # must be those of processing.smooth(m, "lstm") on the same cases, or every other row measures something else.
    sums = budget(["deepmimic/kick"], [0, 1], "final", resources.packaged("deepmimic_lstm.pt"))
    model, params = conditions()["final"]
    want = np.zeros(4)
    for c in make_cases(["deepmimic/kick"], model, [0, 1], noise_params=params, tile_seconds=0.0):
        s, n = score_motion(smooth(c.noisy, "lstm"), c), c.clean.n_frames
        want += (s.mpjpe * n, s.aae * (n - 2), c.noise.mpjpe * n, c.noise.aae * (n - 2))
    np.testing.assert_allclose(sums["all"]["as shipped"], want, rtol=1e-6)
    assert sums["left out"] == {}


def test_bias_and_jitter_are_the_halves_of_the_splines_linear_smoother():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, 60)[:, None]
    clean = np.hstack([np.sin(3 * t), np.cos(5 * t) * t, t ** 2])
    y = clean + rng.normal(0.0, 0.05, clean.shape)
    v = _versions(y, clean, gamma=2.0)
    # S(clean) + (clean + S(y - clean)) - clean = S(y): the split holds only if each channel's lam is kept.
    np.testing.assert_allclose(v["bias"] + v["jitter"] - clean, v["as shipped"], atol=1e-9)
    # The oracle picks, per channel, the grid lam closest to the clean channel: far closer than the noise.
    err = np.sum((v["oracle lam (values)"] - clean) ** 2, axis=0)
    assert np.all(err < 0.5 * np.sum((y - clean) ** 2, axis=0))
