"""Power of a ranking study by seeded simulation, with the analysis the report runs (numpy/scipy only).

The report's analysis of a panel (``server.report.stats``): each participant's ranks are averaged over their
sets of the panel, Friedman's test runs over participants (blocks) x methods, then every pair of methods gets
a Wilcoxon signed-rank test (``scipy.stats.wilcoxon`` defaults) and the family of pairs Holm's correction. A
difference between two methods is *detected* when Friedman's p and the pair's adjusted p are both below
alpha (with two methods there is no Friedman test: the Wilcoxon test alone). The simulation runs exactly
these tests, vectorised over replicates; ``tests/server/test_power.py`` checks them against scipy's.

Responses come from a Thurstone model: participant i ranks the k versions of a set by the latent utilities
``mu_v + tau * b_iv + e_isv`` (b, e standard normal; rank 1 = highest utility), or are resampled from a
pilot's participants. :func:`utilities` puts two methods at ``+-d/2`` and the others at 0, with ``d`` chosen
so that their expected ranks differ by the stated effect (in ranks).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

__all__ = ["PowerResult", "detect", "detectable_difference", "expected_ranks", "friedman_p", "holm",
           "pair_index", "participants_needed", "power", "resampling_sampler", "simulate_thurstone",
           "thurstone_sampler", "utilities", "wilcoxon_p"]

# scipy.stats.wilcoxon's method="auto": exact below 51 pairs without ties or zeros, the exact sign-flip
# (permutation) distribution up to 13 pairs with them, the normal approximation otherwise.
_EXACT_MAX = 50
_PERMUTATION_MAX = 13
_LATTICE = 840  # lcm(1..8): a mean of up to 8 integer ranks is a multiple of 1/840


# -- the report's tests, vectorised ----------------------------------------------------------------------------
def _ranks(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Average ranks along the last axis and, per slice, the sum over tie groups of t^3 - t.

    ``scipy.stats.rankdata(x, axis=-1)``'s ranks (NaN: no rank, sorted last, never tied), from one sort: each
    element's group of equal values runs from its first to its last sorted position.
    """
    order = np.argsort(x, axis=-1, kind="stable")
    v = np.take_along_axis(x, order, axis=-1)
    n = x.shape[-1]
    idx = np.broadcast_to(np.arange(n), v.shape)
    new = np.ones(v.shape, dtype=bool)
    new[..., 1:] = v[..., 1:] != v[..., :-1]  # NaN != NaN: every NaN starts its own group
    start = np.maximum.accumulate(np.where(new, idx, 0), axis=-1)
    last = np.ones(v.shape, dtype=bool)
    last[..., :-1] = new[..., 1:]
    end = np.flip(np.minimum.accumulate(np.flip(np.where(last, idx, n - 1), -1), axis=-1), -1)
    size = end - start + 1
    ranks = np.empty(x.shape)
    np.put_along_axis(ranks, order, (start + end) / 2 + 1, axis=-1)
    ranks[np.isnan(x)] = np.nan
    # A group of t adds t^3 - t = t (t^2 - 1): each of its t elements adds t^2 - 1.
    return ranks, (size ** 2 - 1).sum(axis=-1).astype(float)


def _signed_rank_sum(absd: np.ndarray, positive: np.ndarray, max_values: int = 256
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Per row of ``absd`` (B, n; NaN = dropped): the sum of the average ranks where ``positive``, and the ties.

    Mean ranks take few distinct values (multiples of 1 / sets), so the rows are counted per distinct value
    instead of sorted: the average rank of a value is the count below it plus (its count + 1) / 2. Values
    are told apart exactly as scipy does (as floats). Data with many distinct values fall back to a sort.
    """
    b = absd.shape[0]
    valid = ~np.isnan(absd)
    present = absd[valid]
    code = np.rint(present * _LATTICE)
    if present.size and code.max() < 1e7 and np.array_equal(code / _LATTICE, present):
        # Values that are exactly code / 840 (means over 1, 2, 4 or 8 sets are) are equal exactly when their
        # codes are: count them by code, no sort needed.
        seen = np.bincount(code.astype(np.int64))
        dense = np.cumsum(seen > 0) - 1
        code, v = dense[code.astype(np.int64)], int((seen > 0).sum())
    else:
        values, code = np.unique(present, return_inverse=True)
        v = values.size
    if v > max_values:
        r, ties = _ranks(absd)
        return np.sum(np.where(positive, np.nan_to_num(r), 0.0), axis=-1), ties
    flat = np.nonzero(valid)[0] * v + code.ravel()
    count = np.bincount(flat, minlength=b * v).reshape(b, v)
    plus = np.bincount(flat, weights=positive[valid], minlength=b * v).reshape(b, v)
    average = np.cumsum(count, axis=1) - count + (count + 1) / 2
    return (plus * average).sum(axis=1), (count ** 3 - count).sum(axis=1).astype(float)


def friedman_p(matrix: np.ndarray) -> np.ndarray:
    """Friedman's test p-value as ``scipy.stats.friedmanchisquare`` gives it (tie-corrected chi-square).

    Parameters
    ----------
    matrix : ndarray, shape (..., n, k)
        n blocks (participants) x k treatments (methods); leading axes are replicates.

    Returns
    -------
    ndarray, shape (...)
        NaN where ``n < 2`` or ``k < 3`` (scipy's test needs three treatments) or every block ties everything.
    """
    matrix = np.asarray(matrix, dtype=float)
    n, k = matrix.shape[-2:]
    if n < 2 or k < 3:
        return np.full(matrix.shape[:-2], np.nan)
    # k is small: each element's rank and tie group by comparing it with the block's others, (..., n, k, k).
    less = (matrix[..., None, :] < matrix[..., :, None]).sum(axis=-1)
    equal = (matrix[..., None, :] == matrix[..., :, None]).sum(axis=-1)
    r = less + (equal + 1) / 2
    ties = (equal ** 2 - 1).sum(axis=-1)
    sums = r.sum(axis=-2)
    chi2 = 12.0 / (n * k * (k + 1)) * (sums ** 2).sum(axis=-1) - 3.0 * n * (k + 1)
    c = 1.0 - ties.sum(axis=-1) / (n * k * (k * k - 1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c > 0, stats.chi2.sf(chi2 / np.where(c > 0, c, 1.0), k - 1), np.nan)


def _sign_flip_p(doubled: np.ndarray, which: np.ndarray, observed: np.ndarray) -> np.ndarray:
    """Two-sided p of sum(positive ranks) under the sign-flip null.

    ``doubled`` (U, n): distinct rows of doubled (integer) ranks, 0 for a dropped zero; ``which`` (B,) the row
    of each test and ``observed`` (B,) its doubled statistic. p = min(1, 2 min(P(S <= s), P(S >= s))), as
    scipy's exact and permutation methods give it.
    """
    u, n = doubled.shape
    top = int(doubled.sum(axis=1).max()) if u else 0
    dist = np.zeros((u, top + 1))
    dist[:, 0] = 1.0
    for a in range(1, int(doubled.max(initial=0)) + 1):  # include each rank or not: a shift by its value
        times = (doubled == a).sum(axis=1)
        for c in range(1, int(times.max(initial=0)) + 1):
            rows = times >= c
            shifted = np.zeros((int(rows.sum()), top + 1))
            shifted[:, a:] = dist[rows, :-a]
            dist[rows] += shifted
    dist /= dist.sum(axis=1, keepdims=True)
    cdf = np.cumsum(dist, axis=1)
    less = cdf[which, observed]
    greater = 1.0 - np.where(observed > 0, cdf[which, np.maximum(observed - 1, 0)], 0.0)
    return np.minimum(1.0, 2.0 * np.minimum(less, greater))


def wilcoxon_p(d: np.ndarray, joint: bool = False) -> np.ndarray:
    """Two-sided p of the Wilcoxon signed-rank test of paired differences, as ``scipy.stats.wilcoxon(x, y)``.

    scipy's defaults: zeros dropped (``zero_method="wilcox"``), no continuity correction, ``method="auto"``
    (see the module constants). A slice whose differences are all zero, where scipy gives NaN, gets p = 1 as
    in the report (nothing tells the two methods apart).

    Parameters
    ----------
    d : ndarray, shape (..., n)
        Differences x - y; leading axes are independent tests.
    joint : bool
        Decide between the exact test and the normal approximation once per family along the second-last
        axis, as one vectorised ``scipy.stats.wilcoxon(..., axis=-1)`` call over the family does (the
        report's post-hoc test calls it so above 13 participants): any tie or zero in the family means the
        approximation for all of it.

    Returns
    -------
    ndarray, shape (...)
    """
    d = np.asarray(d, dtype=float)
    lead, n = d.shape[:-1], d.shape[-1]
    flat = d.reshape(-1, n)
    absd = np.where(flat == 0, np.nan, np.abs(flat))
    # zeros are NaN here: dropped, as zero_method="wilcox" does
    r_plus, ties = _signed_rank_sum(absd, flat > 0)
    count = np.sum(flat != 0, axis=-1).astype(float)
    has_zero = count < n
    has_tie = ties > 0
    se = np.sqrt(np.maximum(count * (count + 1) * (2 * count + 1) - ties / 2, 0.0) / 24)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (r_plus - count * (count + 1) / 4) / se
    p = np.where(count > 0, 2 * stats.norm.sf(np.abs(z)), 1.0)
    clean = ~has_zero & ~has_tie
    if joint and d.ndim >= 2:
        clean = np.broadcast_to(clean.reshape(lead).all(axis=-1, keepdims=True), lead).ravel()
    exact = clean if n <= _EXACT_MAX else np.zeros(len(flat), bool)
    # Up to 13 pairs every test enumerates the sign flips (the exact test is the same distribution without ties).
    flip = count > 0 if n <= _PERMUTATION_MAX else np.zeros(len(flat), bool)
    enumerate_rows = exact | flip
    if enumerate_rows.any():
        ranks = _ranks(absd[enumerate_rows])[0]
        doubled = np.sort(np.rint(2 * np.nan_to_num(ranks)).astype(np.int64), axis=1)
        observed = np.rint(2 * r_plus[enumerate_rows]).astype(np.int64)
        # Small samples of discrete ranks repeat the same ranks often: each null distribution is built once.
        keys, inverse = np.unique(doubled, axis=0, return_inverse=True)
        p[enumerate_rows] = _sign_flip_p(keys, inverse.ravel(), observed)
    return p.reshape(lead)


def holm(p: np.ndarray) -> np.ndarray:
    """Holm's step-down adjusted p-values along the last axis (the family), as statsmodels' ``holm``."""
    p = np.asarray(p, dtype=float)
    m = p.shape[-1]
    order = np.argsort(p, axis=-1, kind="stable")
    ranked = np.take_along_axis(p, order, axis=-1) * (m - np.arange(m))
    stepped = np.minimum(np.maximum.accumulate(ranked, axis=-1), 1.0)
    out = np.empty_like(stepped)
    np.put_along_axis(out, order, stepped, axis=-1)
    return out


def pair_index(k: int) -> tuple[np.ndarray, np.ndarray]:
    """The report's pairs of k methods: (i, j) with i < j in row-major order."""
    return np.triu_indices(k, 1)


def detect(matrix: np.ndarray, alpha: float) -> np.ndarray:
    """Which pairs of methods the report's analysis finds different, per replicate.

    Parameters
    ----------
    matrix : ndarray, shape (R, n, k)
        Per-participant mean ranks, R replicates.
    alpha : float

    Returns
    -------
    ndarray, shape (R, k (k - 1) / 2), bool
        Pairs in :func:`pair_index` order: Holm-adjusted Wilcoxon p < alpha and (k >= 3) Friedman p < alpha.
    """
    matrix = np.asarray(matrix, dtype=float)
    k = matrix.shape[-1]
    i, j = pair_index(k)
    adjusted = holm(wilcoxon_p(np.moveaxis(matrix[..., i] - matrix[..., j], -2, -1), joint=True))
    hit = adjusted < alpha
    if k >= 3:
        hit &= (friedman_p(matrix) < alpha)[..., None]
    return hit


# -- the response model ----------------------------------------------------------------------------------------
def expected_ranks(mu: np.ndarray, tau: float = 0.0) -> np.ndarray:
    """Expected rank of each version under the Thurstone model (rank 1 = highest utility), shape (k,)."""
    mu = np.asarray(mu, dtype=float)
    diff = (mu[None, :] - mu[:, None]) / np.sqrt(2.0 * (1.0 + tau ** 2))  # [v, w]: w beats v
    beats = stats.norm.cdf(diff)
    np.fill_diagonal(beats, 0.0)
    return 1.0 + beats.sum(axis=1)


def utilities(k: int, effect: float, tau: float = 0.0) -> np.ndarray:
    """Utilities (k,) with method 0 at +d/2, method 1 at -d/2, the others at 0, and ranks differing by ``effect``.

    ``effect`` = E[rank of method 1] - E[rank of method 0], in (0, k - 1).
    """
    if k < 2:
        raise ValueError(f"k must be at least 2 methods, got {k}")
    if not 0.0 < effect < k - 1:
        raise ValueError(f"effect must be a difference in mean rank in (0, {k - 1}) for {k} methods, got {effect}")

    def gap(d: float) -> float:
        mu = np.zeros(k)
        mu[:2] = d / 2, -d / 2
        r = expected_ranks(mu, tau)
        return r[1] - r[0] - effect

    hi = 1.0
    while gap(hi) < 0:
        hi *= 2.0
    d = optimize.brentq(gap, 0.0, hi, xtol=1e-10)
    mu = np.zeros(k)
    mu[:2] = d / 2, -d / 2
    return mu


def simulate_thurstone(rng: np.random.Generator, replicates: int, n: int, m: int, mu: np.ndarray,
                       tau: float = 0.0) -> np.ndarray:
    """Per-participant mean ranks (replicates, n, k) of n participants each ranking m sets of k versions."""
    mu = np.asarray(mu, dtype=float)
    k = mu.size
    # Participant-major draws: n participants are the first n of n + 1, so power at neighbouring counts uses
    # common random numbers and the curve is smooth.
    z = np.moveaxis(rng.standard_normal((n, replicates, m + 1, k)), 0, 1)
    latent = mu + tau * z[:, :, m:, :] + z[:, :, :m, :]
    # Rank 1 = the largest utility: rank of -latent in each set (ties have probability 0).
    ranks = np.argsort(np.argsort(-latent, axis=-1), axis=-1) + 1
    return ranks.mean(axis=-2)


# -- power and sample size -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PowerResult:
    """Power at each participant count of a grid, and the smallest count reaching the target."""

    n: np.ndarray          # (G,) participant counts
    power: np.ndarray      # (G,) P(detect) at each count
    needed: int | None     # smallest count on the grid with power >= target, None if none reaches it
    target: float
    replicates: int


Sampler = Callable[[np.random.Generator, int, int], np.ndarray]  # (rng, replicates, n) -> (replicates, n, k)


def power(sample: Sampler, n: int, alpha: float, replicates: int, seed: int) -> np.ndarray:
    """P(the report detects each pair), shape (k (k - 1) / 2,), with ``n`` participants drawn by ``sample``."""
    rng = np.random.default_rng(seed)
    return detect(sample(rng, replicates, n), alpha).mean(axis=0)


def participants_needed(sample: Sampler, alpha: float, target: float, pair: int = 0, *, step: int = 1,
                        n_min: int = 2, n_max: int = 200, replicates: int = 1000, seed: int = 0,
                        grid: int = 10, cache: dict[int, np.ndarray] | None = None) -> PowerResult:
    """Power over participant counts (multiples of ``step``) and the smallest count reaching ``target``.

    Power is computed on a coarse grid of about ``grid`` counts from ``n_min`` to ``n_max`` (the curve), then
    the bracket where it crosses ``target`` is bisected. Each count uses the same seed: common random numbers
    keep the curve smooth, and the same arguments give the same numbers. ``cache`` (count -> power of every
    pair) lets several pairs of one sampler share the simulations.
    """
    if step < 1 or n_min < 2 or n_max < n_min:
        raise ValueError(f"need step >= 1 and 2 <= n_min <= n_max, got step={step}, n_min={n_min}, n_max={n_max}")
    if not 0 < alpha < 1 or not 0 < target < 1:
        raise ValueError(f"alpha and the power target must be in (0, 1), got {alpha} and {target}")
    lo_j, hi_j = max(1, -(-n_min // step)), n_max // step
    if hi_j < lo_j:
        raise ValueError(f"no multiple of {step} participants between {n_min} and {n_max}")
    js = np.unique(np.round(np.geomspace(lo_j, hi_j, num=min(grid, hi_j - lo_j + 1))).astype(int))
    cache = {} if cache is None else cache

    def at(j: int) -> float:
        if j * step not in cache:
            cache[j * step] = power(sample, j * step, alpha, replicates, seed)
        return float(cache[j * step][pair])

    values = [at(int(j)) for j in js]
    needed = None
    above = [int(j) for j, v in zip(js, values, strict=True) if v >= target]
    if above:
        hi = above[0]
        below = [int(j) for j in js if j < hi]
        lo = below[-1] if below else hi
        while hi - lo > 1:  # at(lo) < target <= at(hi)
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if at(mid) < target else (lo, mid)
        needed = hi * step
    counts = np.array(sorted(c for c in cache if c % step == 0 and n_min <= c <= n_max))
    return PowerResult(counts, np.array([cache[c][pair] for c in counts]), needed, target, replicates)


def thurstone_sampler(k: int, m: int, effect: float, tau: float = 0.0) -> Sampler:
    """Sampler of per-participant mean ranks: k methods (0 and 1 differing by ``effect``), m sets each."""
    mu = utilities(k, effect, tau)
    return lambda rng, replicates, n: simulate_thurstone(rng, replicates, n, m, mu, tau)


def resampling_sampler(matrix: np.ndarray) -> Sampler:
    """Sampler drawing participants (rows of a pilot's (n, k) per-participant mean ranks) with replacement."""
    matrix = np.asarray(matrix, dtype=float)
    if matrix.ndim != 2 or matrix.shape[0] < 2:
        raise ValueError(f"the pilot needs at least 2 participants with every method, got shape {matrix.shape}")
    return lambda rng, replicates, n: matrix[rng.integers(0, matrix.shape[0], size=(n, replicates)).T]


def detectable_difference(n: int, m: int, k: int, alpha: float, target: float, *, tau: float = 0.0,
                          replicates: int = 400, seed: int = 0, tol: float = 0.02) -> float | None:
    """The smallest difference in mean rank that ``n`` participants detect with power ``target``.

    Bisection over the effect with the Thurstone model (two methods apart, the others between them); None
    when even a difference of nearly k - 1 ranks is not detected that often.
    """
    if n < 2 or m < 1 or k < 2:
        raise ValueError(f"need n >= 2 participants, m >= 1 sets and k >= 2 methods, got {n}, {m}, {k}")

    def reached(effect: float) -> bool:
        return power(thurstone_sampler(k, m, effect, tau), n, alpha, replicates, seed)[0] >= target

    lo, hi = 0.0, (k - 1) * 0.98
    if not reached(hi):
        return None
    while hi - lo > tol:
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if reached(mid) else (mid, hi)
    return round(hi, 2)
