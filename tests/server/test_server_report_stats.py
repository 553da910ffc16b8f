"""The report's tests against the libraries they stand for and against closed-form answers."""

from __future__ import annotations

import numpy as np
import pytest
import scikit_posthocs as sp
from scipy import stats as ss

from server.report import stats


def _tied_matrix(n: int, k: int, seed: int) -> np.ndarray:
    """Per-participant mean ranks over two sets: half-integers, so the differences have ties and zeros."""
    rng = np.random.default_rng(seed)
    two_sets = np.argsort(rng.random((n, 2, k)), axis=-1).argsort(axis=-1) + 1.0
    return two_sets.mean(axis=1)


@pytest.mark.parametrize("n", [6, 9, 13, 20])
def test_signed_rank_p_is_scipys_wilcoxon(n):
    """The same p-values as scipy.stats.wilcoxon's default: exact/permutation up to 13 pairs, then its own."""
    m = _tied_matrix(n, 3, seed=n)   # three pairs: scipy's own small-sample path takes seconds per pair
    i, j = np.triu_indices(3, 1)
    d = (m[:, i] - m[:, j]).T
    ours = stats.signed_rank_p(d)
    for row, p in zip(d, ours, strict=True):
        if np.any(row != 0):
            assert p == pytest.approx(ss.wilcoxon(row).pvalue, rel=1e-12)
        else:
            assert p == 1.0


def test_signed_rank_p_closed_form():
    # n distinct positive differences: T- = 0, the most extreme of 2**n equally likely sign patterns on each
    # side, so p = 2 / 2**n; one negative difference of the smallest size adds the pattern T- = 1: p = 4 / 2**n.
    d = np.array([[1.0, 2, 3, 4, 5, 6, 7], [-1.0, 2, 3, 4, 5, 6, 7], [0.0, 0, 0, 0, 0, 0, 0]])
    np.testing.assert_allclose(stats.signed_rank_p(d), [2 / 2 ** 7, 4 / 2 ** 7, 1.0])


def test_wilcoxon_holm_is_scikit_posthocs_with_holm():
    m = _tied_matrix(9, 3, seed=5)
    m[:, 0] -= 0.8 * np.arange(1, 10) / 9       # a real difference for one column
    ours = stats.wilcoxon_holm(m, ["a", "b", "c"])
    theirs = sp.posthoc_wilcoxon(list(m.T), p_adjust="holm")
    np.testing.assert_allclose(ours.to_numpy(), theirs.to_numpy(), rtol=1e-12)
    assert ours.loc["a", "b"] == ours.loc["b", "a"] and np.all(np.diag(ours.to_numpy()) == 1)


def test_wilcoxon_holm_counts_identical_columns_as_no_difference():
    m = np.column_stack([np.arange(8.0), np.arange(8.0), np.arange(8.0) + np.arange(1, 9) * 0.1])
    out = stats.wilcoxon_holm(m, ["x", "y", "z"])
    assert out.loc["x", "y"] == 1.0
    # x and y against z: every difference negative and distinct, exact p = 2 / 2**8, Holm over 3 tests.
    assert out.loc["x", "z"] == pytest.approx(min(1.0, 3 * 2 / 2 ** 8))


def test_bootstrap_ci_matches_normal_theory_and_is_seeded():
    rng = np.random.default_rng(0)
    data = rng.normal([0.0, 10.0], [1.0, 3.0], size=(400, 2))
    mean, low, high = stats.bootstrap_mean_ci(data, n_boot=4000, seed=1)
    se = data.std(axis=0, ddof=1) / np.sqrt(400)
    # The percentile interval of a mean of 400 normal draws is mean +- 1.96 SE (central limit theorem).
    np.testing.assert_allclose(high - low, 2 * 1.959964 * se, rtol=0.08)
    np.testing.assert_allclose((low + high) / 2, mean, atol=0.15 * se.max())
    again = stats.bootstrap_mean_ci(data, n_boot=4000, seed=1)
    other = stats.bootstrap_mean_ci(data, n_boot=4000, seed=2)
    assert np.array_equal(again[1], low) and not np.array_equal(other[1], low)


def test_kendall_w_is_friedman_over_m_k_minus_1():
    m = _tied_matrix(11, 5, seed=3)
    chi2 = ss.friedmanchisquare(*m.T).statistic
    assert float(stats.kendall_w(m)) == pytest.approx(chi2 / (11 * 4), rel=1e-12)
    perfect = np.tile(np.arange(1.0, 6.0), (7, 1))
    balanced = np.array([np.roll(np.arange(1.0, 6.0), s) for s in range(5)])   # a Latin square: no consensus
    assert float(stats.kendall_w(perfect)) == pytest.approx(1.0)
    assert float(stats.kendall_w(balanced)) == pytest.approx(0.0, abs=1e-12)
    batch = stats.kendall_w(np.stack([perfect[:5], balanced]))
    np.testing.assert_allclose(batch, [1.0, 0.0], atol=1e-12)
    assert np.isnan(stats.kendall_w(np.ones((1, 4))))
    with pytest.raises(ValueError, match="ranks must have shape"):
        stats.kendall_w(np.ones(4))


def test_bootstrap_rejects_bad_parameters():
    with pytest.raises(ValueError, match="n_boot"):
        stats.bootstrap_mean_ci(np.ones((3, 2)), 0, 0)
    with pytest.raises(ValueError, match="level"):
        stats.bootstrap_mean_ci(np.ones((3, 2)), 10, 0, level=1.5)
