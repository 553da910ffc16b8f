"""The AAE budget (research/aae_budget.py): its "spline" row is the shipped pipeline's spline stage, and its
bias and jitter parts are the two halves of one linear smoother."""

import numpy as np

from processing import resources, smooth
from processing.evaluation.cases import make_cases, score_motion
from processing.evaluation.conditions import conditions
from research.aae_budget import _versions, budget, without_spline


def test_spline_row_is_the_shipped_pipelines_spline(tmp_path):
    # The budget rebuilds the spline stage from the checkpoint without its filter plus its own spline; the
    # figures must be those of the product's spline_gcv after that pipeline, or every other row measures
    # something else.
    sums = budget(["deepmimic/kick"], [0, 1], "final", resources.packaged("deepmimic_lstm.pt"))
    no_filter, gamma = without_spline(resources.packaged("deepmimic_lstm.pt"), tmp_path)
    model, params = conditions()["final"]
    want = np.zeros(4)
    for c in make_cases(["deepmimic/kick"], model, [0, 1], noise_params=params, tile_seconds=0.0):
        seen = smooth(c.noisy, "lstm", checkpoint=no_filter)
        spline = seen.replace(rotations=smooth(seen, "spline_gcv", gamma=gamma).rotations)
        s, n = score_motion(spline, c), c.clean.n_frames
        want += (s.mpjpe * n, s.aae * (n - 2), c.noise.mpjpe * n, c.noise.aae * (n - 2))
    np.testing.assert_allclose(sums["all"]["spline"], want, rtol=1e-6)
    assert sums["left out"] == {}


def test_bias_and_jitter_are_the_halves_of_the_splines_linear_smoother():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, 60)[:, None]
    clean = np.hstack([np.sin(3 * t), np.cos(5 * t) * t, t ** 2])
    y = clean + rng.normal(0.0, 0.05, clean.shape)
    v = _versions(y, clean, gamma=2.0)
    # S(clean) + (clean + S(y - clean)) - clean = S(y): the split holds only if each channel's lam is kept.
    np.testing.assert_allclose(v["bias"] + v["jitter"] - clean, v["spline"], atol=1e-9)
    # The oracle picks, per channel, the grid lam closest to the clean channel: far closer than the noise.
    err = np.sum((v["oracle lam (values)"] - clean) ** 2, axis=0)
    assert np.all(err < 0.5 * np.sum((y - clean) ** 2, axis=0))
