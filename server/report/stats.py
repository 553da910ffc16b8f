"""Statistics of the report, per panel of the study's design (``server.report.design``), on tidy rows.

A panel's unit of analysis is the participant: their ranks are averaged over their sets in the panel first
(a participant who saw four jitter/MPJPE sets is one block of the Friedman test, not four), which keeps the
blocks independent. The tests are library calls: ``scipy.stats.friedmanchisquare``, scikit-posthocs'
Nemenyi, scipy's Wilcoxon signed-rank test with Holm's step-down (checked against statsmodels'),
``scipy.stats.bootstrap``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scikit_posthocs as sp
from scipy import stats

from server.report.design import PanelSpec
from server.report.power import holm

VARIANT_ORDER = ("ground_truth", "noisy", "bspline", "savgol", "des", "lstm")


def ordered_methods(names: Sequence[str]) -> list[str]:
    """The thesis's variants first in their usual order, any others after them alphabetically."""
    known = [v for v in VARIANT_ORDER if v in names]
    return known + sorted(set(names) - set(known))


@dataclass(frozen=True)
class PanelResult:
    spec: PanelSpec
    methods: list[str]
    n_participants: int
    n_sets: int
    ranks: dict[str, np.ndarray]          # method -> every individual rank given, (n_judgements,)
    mean_rank: np.ndarray                 # (k,) mean over participants of their per-panel mean rank
    ci_low: np.ndarray                    # (k,) bootstrap 95 % CI, participants resampled
    ci_high: np.ndarray
    friedman_chi2: float
    friedman_p: float
    kendall_w: float
    posthoc: pd.DataFrame                 # (k, k) Nemenyi p-values, index and columns = methods
    wilcoxon: pd.DataFrame                # (k, k) Wilcoxon signed-rank p-values, Holm-corrected
    notes: tuple[str, ...] = ()           # what the design or the data do not allow, in words

    @property
    def criterion(self) -> str:
        return self.spec.criterion_id

    @property
    def priority(self) -> str:
        return self.spec.priority


def attention_checks(rows: Sequence[dict]) -> list[dict]:
    """Per participant: attention-check sets answered and passed (the deliberately broken stimulus ranked last)."""
    df = pd.DataFrame(list(rows))
    if df.empty:
        return []
    n_shown = df.groupby(["participant_id", "set_id"])["rank"].transform("size")
    broken = df[df["attention_check"].astype(bool) & df["is_attention_check"].astype(bool)]
    if broken.empty:
        return []
    passed = (broken["rank"] == n_shown[broken.index]).astype(int)
    table = (broken.assign(passed=passed)
             .groupby(["participant_id", "prolific_pid"], as_index=False)
             .agg(checks=("set_id", "size"), passed=("passed", "sum")))
    return [{k: (int(v) if k in ("checks", "passed") else v) for k, v in rec.items()}
            for rec in table.sort_values("participant_id").to_dict("records")]


def participant_matrix(df: pd.DataFrame, by: str, value: str = "rank") -> pd.DataFrame:
    """(n_participants, k) mean ``value`` per participant and ``by``; participants missing a column dropped."""
    table = df.pivot_table(index="participant_id", columns=by, values=value, aggfunc="mean")
    return table.dropna(axis=0, how="any").sort_index()


def kendall_w(ranks: np.ndarray) -> np.ndarray:
    """Kendall's coefficient of concordance of ``m`` raters ranking ``k`` objects, with the tie correction.

    Parameters
    ----------
    ranks : ndarray, shape (..., m, k)
        One row per rater (participant), one column per object (variant); any scores, ranked per row here.
        Leading axes are batches (bootstrap resamples).

    Returns
    -------
    ndarray, shape (...)
        W in [0, 1] (1: every rater gives the same order, 0: no agreement); NaN when ``m < 2``, ``k < 2`` or
        every rater ties every object. Equals the Friedman statistic / (m (k - 1)).
    """
    ranks = np.asarray(ranks, dtype=float)
    if ranks.ndim < 2:
        raise ValueError(f"ranks must have shape (..., m, k), got {ranks.shape}")
    m, k = ranks.shape[-2:]
    if m < 2 or k < 2:
        return np.full(ranks.shape[:-2], np.nan)
    r = stats.rankdata(ranks, axis=-1)
    s = ((r.sum(axis=-2) - m * (k + 1) / 2) ** 2).sum(axis=-1)
    # Tie correction: sum over raters of (t^3 - t) over each group of t tied objects, which is the sum over
    # objects of (c^2 - 1) where c is the size of the object's tie group (k <= 8, so the (k, k) compare is cheap).
    c = (r[..., :, None] == r[..., None, :]).sum(axis=-1)
    ties = (c ** 2 - 1).sum(axis=(-2, -1))
    denom = m ** 2 * (k ** 3 - k) - m * ties
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denom > 0, 12 * s / np.where(denom > 0, denom, 1), np.nan)


def friedman(matrix: np.ndarray) -> tuple[float, float, float]:
    """Friedman test and Kendall's coefficient of concordance.

    Parameters
    ----------
    matrix : ndarray, shape (n, k)
        One row per block (participant), one column per treatment (method or screen position).

    Returns
    -------
    chi2, p, w : float
        The Friedman statistic and its p-value (NaN when ``n < 2`` or ``k < 3``: scipy's test needs three
        treatments) and Kendall's W (NaN when ``n < 2`` or ``k < 2``).
    """
    n, k = matrix.shape
    w = float(kendall_w(matrix))
    if n < 2 or k < 3:
        return float("nan"), float("nan"), w
    chi2, p = stats.friedmanchisquare(*matrix.T)
    return float(chi2), float(p), w


def _signed_rank_plus(d: np.ndarray, axis: int = -1) -> np.ndarray:
    """Wilcoxon's T+ along ``axis``: the sum of the ranks of |d| over the positive d, zeros dropped."""
    absd = np.where(d == 0, np.nan, np.abs(d))
    r = stats.rankdata(absd, axis=axis, nan_policy="omit")
    return np.nansum(np.where(d > 0, r, 0.0), axis=axis)


def signed_rank_p(d: np.ndarray) -> np.ndarray:
    """Two-sided Wilcoxon signed-rank p-values of paired differences, one test per row.

    The same choice as ``scipy.stats.wilcoxon(method="auto")`` (zeros dropped, "wilcox"): for up to 13 pairs
    an exact test over all 2**n sign flips, else scipy's own exact or normal approximation. scipy runs the
    small-sample permutation with its statistic in a Python loop (seconds per pair); here
    ``scipy.stats.permutation_test`` gets a vectorised statistic, with the same result.

    Parameters
    ----------
    d : ndarray, shape (m, n)
        ``m`` tests of ``n`` paired differences each.

    Returns
    -------
    ndarray, shape (m,)
        p-values; 1 where every difference is zero (nothing distinguishes the pair; scipy gives NaN).
    """
    d = np.asarray(d, dtype=float)
    if d.ndim != 2:
        raise ValueError(f"d must have shape (m, n), got {d.shape}")
    out = np.ones(d.shape[0])
    live = np.any(d != 0, axis=1)
    if not live.any():
        return out
    dl = d[live]
    if d.shape[1] <= 13:
        res = stats.permutation_test((dl,), _signed_rank_plus, permutation_type="samples", vectorized=True,
                                     n_resamples=np.inf, alternative="two-sided", axis=-1)
        out[live] = res.pvalue
    else:
        out[live] = stats.wilcoxon(dl, axis=-1).pvalue
    return out


def wilcoxon_holm(matrix: np.ndarray, methods: Sequence[str]) -> pd.DataFrame:
    """Pairwise Wilcoxon signed-rank tests between the columns of an (n, k) matrix, Holm-corrected.

    The raw p-values come from ``signed_rank_p`` (scipy's test), the Holm step-down over the family of the
    k (k - 1) / 2 pairs from ``server.report.power.holm`` (equal to statsmodels' ``multipletests(method="holm")``,
    which scikit-posthocs' ``p_adjust="holm"`` calls, to 1e-12: tests/server/test_power.py; statsmodels' runs a
    full garbage collection on every call, a tenth of a second in a large process). Returns a (k, k) DataFrame of
    adjusted p-values (1 on the diagonal).
    """
    matrix = np.asarray(matrix, dtype=float)
    k = matrix.shape[1]
    if len(methods) != k:
        raise ValueError(f"methods must name the {k} columns, got {len(methods)} names")
    upper = np.triu_indices(k, 1)
    adjusted = np.ones((k, k))
    if upper[0].size:
        raw = signed_rank_p((matrix[:, upper[0]] - matrix[:, upper[1]]).T)
        adjusted[upper] = holm(raw)
    adjusted.T[upper] = adjusted[upper]
    return pd.DataFrame(adjusted, index=list(methods), columns=list(methods))


def bootstrap_mean_ci(matrix: np.ndarray, n_boot: int, seed: int, level: float = 0.95
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Column means with percentile bootstrap confidence intervals (``scipy.stats.bootstrap``), rows resampled.

    Parameters
    ----------
    matrix : ndarray, shape (n, k)
        Per-participant mean rank of each of ``k`` methods.
    n_boot : int
        Number of bootstrap resamples, at least 1.
    seed : int
        Seed of the generator; the same seed gives the same intervals.
    level : float
        Confidence level in (0, 1).

    Returns
    -------
    mean, low, high : ndarray, shape (k,)
        The column means and the interval bounds (NaN when ``n < 2``). The percentile method: the BCa default
        is undefined when every resample gives the same mean (a method always ranked first).
    """
    if n_boot < 1:
        raise ValueError(f"n_boot must be at least 1, got {n_boot}")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    matrix = np.asarray(matrix, dtype=float)
    mean = matrix.mean(axis=0)
    if matrix.shape[0] < 2:
        return mean, np.full_like(mean, np.nan), np.full_like(mean, np.nan)
    res = stats.bootstrap((matrix,), np.mean, axis=0, n_resamples=n_boot, confidence_level=level,
                          method="percentile", rng=np.random.default_rng(seed))
    return mean, np.asarray(res.confidence_interval.low), np.asarray(res.confidence_interval.high)


def panel(df: pd.DataFrame, spec: PanelSpec, n_boot: int, seed: int) -> PanelResult | None:
    """The statistics of one panel, or None when nobody answered a set of it."""
    if df.empty:
        return None
    sub = df[(df["criterion_id"] == spec.criterion_id) & (df["priority"].fillna("") == spec.priority)]
    sub = sub[sub["set_id"].isin(sub.groupby("set_id")["variant"].agg(
        lambda v: tuple(sorted(set(v))) == spec.variants).pipe(lambda ok: ok[ok].index))]
    if sub.empty:
        return None
    wide = participant_matrix(sub, "variant")
    methods = ordered_methods(list(spec.variants))
    wide = wide.reindex(columns=methods)
    matrix = wide.to_numpy(dtype=float)
    n, k = matrix.shape
    chi2, p, w = friedman(matrix)
    mean, low, high = bootstrap_mean_ci(matrix, n_boot, seed)
    nan = pd.DataFrame(np.nan, index=methods, columns=methods)
    posthoc, wilcoxon = nan, nan.copy()
    notes = []
    if n < 2:
        notes.append(f"{n} participant{'s' if n != 1 else ''}: no test across participants and no confidence "
                     "interval (they need at least two)")
    elif k == 2:
        notes.append("two variants: the Friedman test and Nemenyi's post-hoc need at least three; the Wilcoxon "
                     "signed-rank test compares the two")
        wilcoxon = wilcoxon_holm(matrix, methods)
    else:
        posthoc = sp.posthoc_nemenyi_friedman(wide.reset_index(drop=True)).loc[methods, methods]
        wilcoxon = wilcoxon_holm(matrix, methods)
    ranks = {m: sub.loc[sub["variant"] == m, "rank"].to_numpy(dtype=float) for m in methods}
    return PanelResult(spec, methods, n, int(sub["set_id"].nunique()), ranks, mean, low, high, chi2, p, w,
                       posthoc, wilcoxon, tuple(notes))


def n_shown(df: pd.DataFrame) -> pd.Series:
    """Per row: how many stimuli its set showed (the participant's k for that set)."""
    return df.groupby(["participant_id", "set_id"])["rank"].transform("size")


def position_bias(df: pd.DataFrame) -> list[dict]:
    """Per number of variants shown k: mean rank per screen position and a Friedman test across positions.

    Participants are the blocks. With randomised positions an unbiased study gives every position the same
    mean rank ((k + 1) / 2). Sets with different k are tested apart (a rank out of 4 is not one out of 6).
    """
    if df.empty:
        return []
    out = []
    ks = n_shown(df)
    for k in sorted(ks.unique()):
        wide = participant_matrix(df[ks == k], "position")
        chi2, p, w = friedman(wide.to_numpy(dtype=float))
        out.append({"k_variants": int(k), "positions": [int(c) for c in wide.columns],
                    "mean_rank": wide.mean(axis=0).to_list(), "n_participants": int(wide.shape[0]),
                    "chi2": chi2, "p": p, "kendall_w": w})
    return out


METRICS = (("mpjpe_mm", "MPJPE (mm)"), ("accel_mm_per_frame2", "acceleration error (mm/frame²)"))


def metric_correlation(df: pd.DataFrame, criteria: Sequence[str]) -> list[dict]:
    """Per criterion and metric: Spearman's rho between each stimulus's metric and its mean perceived rank.

    A positive rho means the metric predicts perception (a larger error is ranked worse, i.e. a larger rank).
    When a criterion's sets show different numbers of variants the rank is taken relative,
    (rank - 1) / (k - 1) in [0, 1], so that the stimuli are comparable. Stimuli without metrics (real noise
    without ground truth) are left out and counted in ``n_stimuli``.
    """
    out: list[dict] = []
    if df.empty:
        return out
    df = df.assign(k=n_shown(df))
    for criterion in criteria:
        sub = df[df["criterion_id"] == criterion]
        if sub.empty:
            continue
        relative = sub["k"].nunique() > 1
        score = (sub["rank"] - 1) / (sub["k"] - 1) if relative else sub["rank"]
        per_stim = (sub.assign(score=score).groupby("stimulus_id")
                    .agg(mean_rank=("score", "mean"), mpjpe_mm=("mpjpe_mm", "first"),
                         accel_mm_per_frame2=("accel_mm_per_frame2", "first"), variant=("variant", "first")))
        for metric, label in METRICS:
            ok = per_stim[[metric, "mean_rank"]].dropna()
            varies = len(ok) >= 3 and ok[metric].nunique() > 1 and ok["mean_rank"].nunique() > 1
            rho, p = stats.spearmanr(ok[metric], ok["mean_rank"]) if varies else (float("nan"), float("nan"))
            out.append({"criterion": criterion, "metric": metric, "metric_label": label, "n_stimuli": len(ok),
                        "relative_rank": relative, "spearman_rho": float(rho), "p": float(p),
                        "points": per_stim})
    return out
