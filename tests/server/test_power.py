"""Power simulation: its tests are scipy's and the report's, and its power matches closed-form answers."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import stats
from statsmodels.stats.multitest import multipletests

from server.report import power as pw
from server.report import stats as report_stats


def _scipy_wilcoxon(d: np.ndarray) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(stats.wilcoxon(d).pvalue) if np.any(d != 0) else 1.0


@pytest.mark.parametrize("n", [4, 9, 13, 14, 30, 51, 80])
def test_wilcoxon_matches_scipy_in_each_of_its_methods(n):
    # Continuous data (scipy: exact up to 50), half-rank steps with ties and zeros (sign-flip distribution up
    # to 13, then the normal approximation) and rounded data.
    rng = np.random.default_rng(n)
    # scipy's own sign-flip test (ties or zeros, n <= 13) runs its statistic in a Python loop over the 2**n flips:
    # two rows of each kind at n = 13 (about 3 s each), where the largest such distribution is reached.
    rows = 20 if n > 13 else 2 if n == 13 else 4
    d = np.concatenate([rng.standard_normal((rows, n)), rng.integers(-4, 5, size=(rows, n)) / 2,
                        np.round(rng.standard_normal((rows, n)), 1), np.zeros((1, n))])
    np.testing.assert_allclose(pw.wilcoxon_p(d), [_scipy_wilcoxon(x) for x in d], rtol=1e-9, atol=1e-15)


def test_friedman_and_holm_match_scipy_and_statsmodels():
    rng = np.random.default_rng(1)
    for k in (3, 5, 8):
        m = rng.integers(1, 2 * k, size=(30, 12, k)) / 2  # ties within blocks
        np.testing.assert_allclose(pw.friedman_p(m), [stats.friedmanchisquare(*x.T).pvalue for x in m], rtol=1e-9)
    p = rng.uniform(0, 0.2, size=(12, 15))  # statsmodels' holm collects garbage on every call: 0.1-0.2 s each
    p[0, 3:6] = p[0, 2]  # tied p-values keep their order
    np.testing.assert_allclose(pw.holm(p), [multipletests(x, method="holm")[1] for x in p], rtol=1e-12)


@pytest.mark.parametrize(("n", "m", "replicates"), [(12, 1, 6), (16, 2, 30), (20, 3, 30)])
def test_detect_is_the_reports_analysis(n, m, replicates):
    """The simulation's decision equals the one the report's own functions give on the same responses."""
    rng = np.random.default_rng(n)
    mu = pw.utilities(5, 1.5)
    matrix = pw.simulate_thurstone(rng, replicates, n, m, mu)
    methods = [f"m{i}" for i in range(5)]
    hits = pw.detect(matrix, 0.05)
    i, j = pw.pair_index(5)
    for r in range(replicates):
        _, p, _ = report_stats.friedman(matrix[r])
        adjusted = report_stats.wilcoxon_holm(matrix[r], methods).to_numpy()[i, j]
        np.testing.assert_allclose(pw.holm(pw.wilcoxon_p(
            (matrix[r][:, i] - matrix[r][:, j]).T[None], joint=True))[0], adjusted, rtol=1e-9)
        np.testing.assert_array_equal(hits[r], (adjusted < 0.05) & (p < 0.05))
    assert hits.any() and not hits.all()  # some pairs found, some not


def test_utilities_give_the_stated_difference_in_mean_rank():
    mu = pw.utilities(6, 0.5, tau=0.5)
    ranks = pw.expected_ranks(mu, tau=0.5)
    assert ranks[1] - ranks[0] == pytest.approx(0.5, abs=1e-8)
    assert ranks.sum() == pytest.approx(21.0)  # ranks 1..6 always sum to 21
    sim = pw.simulate_thurstone(np.random.default_rng(3), 4000, 1, 1, mu, tau=0.5)[:, 0, :]
    np.testing.assert_allclose(sim.mean(axis=0), ranks, atol=4 * 1.8 / np.sqrt(4000))  # rank sd <= 1.8


def _sign_test_power(n: int, q: float, alpha: float) -> float:
    """Closed-form power with two methods and one set each: the report's test is then a sign test.

    Every difference is +-1, so scipy's Wilcoxon ranks are all tied: the exact sign-flip distribution up to
    13 participants (the two-sided binomial test) and, above, the normal approximation of the same count.
    """
    x = np.arange(n + 1)
    if n <= 13:
        p = np.minimum(1.0, 2 * np.minimum(stats.binom.cdf(x, n, 0.5), stats.binom.sf(x - 1, n, 0.5)))
    else:
        p = 2 * stats.norm.sf(np.abs(x - n / 2) / (np.sqrt(n) / 2))
    return float(stats.binom.pmf(x, n, q)[p < alpha].sum())


@pytest.mark.parametrize(("n", "effect"), [(10, 0.6), (13, 0.5), (30, 0.3), (60, 0.3), (100, 0.2)])
def test_two_methods_match_the_binomial_sign_test_power(n, effect):
    # With two methods, E[rank B] - E[rank A] = 2 P(A ranked first) - 1, so P(A first) = (1 + effect) / 2.
    replicates = 4000
    exact = _sign_test_power(n, (1 + effect) / 2, 0.05)
    simulated = pw.power(pw.thurstone_sampler(2, 1, effect), n, 0.05, replicates, seed=n)[0]
    se = np.sqrt(max(exact * (1 - exact), 0.01) / replicates)
    assert abs(simulated - exact) < 4 * se, (simulated, exact)


def test_participants_needed_brackets_the_target():
    sampler = pw.thurstone_sampler(2, 1, 0.4)
    res = pw.participants_needed(sampler, 0.05, 0.8, step=2, n_max=120, replicates=2000, seed=5)
    assert res.needed is not None and res.needed % 2 == 0
    by_n = dict(zip(res.n.tolist(), res.power.tolist(), strict=True))
    assert by_n[res.needed] >= 0.8 and by_n[res.needed - 2] < 0.8
    # The closed form agrees within Monte-Carlo error around the crossing.
    assert _sign_test_power(res.needed, 0.7, 0.05) > 0.8 - 4 * np.sqrt(0.16 / 2000)
    again = pw.participants_needed(sampler, 0.05, 0.8, step=2, n_max=120, replicates=2000, seed=5)
    assert again.needed == res.needed and np.array_equal(again.power, res.power)  # seeded


def test_detectable_difference_is_where_power_crosses_the_target():
    found = pw.detectable_difference(40, 2, 4, 0.05, 0.8, replicates=600, seed=1)
    assert found is not None and 0 < found < 3
    at = pw.power(pw.thurstone_sampler(4, 2, found), 40, 0.05, 600, 1)[0]
    below = pw.power(pw.thurstone_sampler(4, 2, found - 0.1), 40, 0.05, 600, 1)[0]
    assert at >= 0.8 > below


def test_bad_effect_is_refused():
    with pytest.raises(ValueError, match="effect must be"):
        pw.utilities(3, 2.5)
