"""Statistics of the report, per panel (criterion x priority), on tidy rows.

A panel's unit of analysis is the participant: their ranks are averaged over their sets in the panel first
(a participant who saw four jitter/MPJPE sets is one block of the Friedman test, not four), which keeps the
blocks independent.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scikit_posthocs as sp
from scipy import stats

VARIANT_ORDER = ("ground_truth", "noisy", "bspline", "savgol", "des", "lstm")
PANELS = (("jitter", "mpjpe"), ("jitter", "aae"), ("naturalness", "mpjpe"), ("naturalness", "aae"))


def ordered_methods(names: Sequence[str]) -> list[str]:
    """The thesis's variants first in their usual order, any others after them alphabetically."""
    known = [v for v in VARIANT_ORDER if v in names]
    return known + sorted(set(names) - set(known))


@dataclass(frozen=True)
class PanelResult:
    criterion: str
    priority: str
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


def frame(rows: Sequence[dict]) -> pd.DataFrame:
    """Rows as a DataFrame, attention-check sets removed (they test the participant, not the methods)."""
    df = pd.DataFrame(list(rows))
    if df.empty:
        return df
    return df[~df["attention_check"].astype(bool)]


def participant_matrix(df: pd.DataFrame, by: str, value: str = "rank") -> pd.DataFrame:
    """(n_participants, k) mean ``value`` per participant and ``by``; participants missing a column dropped."""
    table = df.pivot_table(index="participant_id", columns=by, values=value, aggfunc="mean")
    return table.dropna(axis=0, how="any").sort_index()


def friedman(matrix: np.ndarray) -> tuple[float, float, float]:
    """Friedman test and Kendall's coefficient of concordance.

    Parameters
    ----------
    matrix : ndarray, shape (n, k)
        One row per block (participant), one column per treatment (method or screen position).

    Returns
    -------
    chi2, p, w : float
        The Friedman statistic, its p-value and Kendall's W; NaN when ``n < 2`` or ``k < 3``.
    """
    n, k = matrix.shape
    if n < 2 or k < 3:
        return float("nan"), float("nan"), float("nan")
    chi2, p = stats.friedmanchisquare(*matrix.T)
    # W = chi2 / (n (k - 1)) is Kendall's coefficient of concordance (without tie correction).
    return float(chi2), float(p), float(chi2 / (n * (k - 1)))


def holm(p: np.ndarray) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values of a family, shape (m,) -> (m,) (step-down, monotone, at most 1)."""
    p = np.asarray(p, dtype=float)
    if p.ndim != 1:
        raise ValueError(f"p must be one-dimensional, got shape {p.shape}")
    m = p.size
    order = np.argsort(p)
    stepped = np.maximum.accumulate((m - np.arange(m)) * p[order])
    out = np.empty(m)
    out[order] = np.minimum(stepped, 1.0)
    return out


def wilcoxon_holm(matrix: np.ndarray, methods: Sequence[str]) -> pd.DataFrame:
    """Pairwise Wilcoxon signed-rank tests between the columns of an (n, k) matrix, Holm-corrected.

    Returns a (k, k) DataFrame of adjusted p-values (1 on the diagonal). A pair whose differences are all
    zero has p = 1: nothing distinguishes the two methods.
    """
    k = matrix.shape[1]
    if len(methods) != k:
        raise ValueError(f"methods must name the {k} columns, got {len(methods)} names")
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    raw = np.ones(len(pairs))
    for n, (i, j) in enumerate(pairs):
        diff = matrix[:, i] - matrix[:, j]
        if np.any(diff != 0):
            raw[n] = stats.wilcoxon(matrix[:, i], matrix[:, j]).pvalue
    adjusted = holm(raw) if pairs else raw
    out = pd.DataFrame(np.ones((k, k)), index=list(methods), columns=list(methods))
    for (i, j), p in zip(pairs, adjusted, strict=True):
        out.iloc[i, j] = out.iloc[j, i] = p
    return out


def bootstrap_mean_ci(matrix: np.ndarray, n_boot: int, seed: int, level: float = 0.95
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Column means with percentile bootstrap confidence intervals, resampling rows (participants).

    Parameters
    ----------
    matrix : ndarray, shape (n, k)
        Per-participant mean rank of each of ``k`` methods.
    n_boot : int
        Number of bootstrap resamples, at least 1.
    seed : int
        Seed of ``numpy.random.default_rng``; the same seed gives the same intervals.
    level : float
        Confidence level in (0, 1).

    Returns
    -------
    mean, low, high : ndarray, shape (k,)
        The column means and the interval bounds (NaN when ``n < 2``). The resampling is one vectorised
        (n_boot, n) index draw.
    """
    if n_boot < 1:
        raise ValueError(f"n_boot must be at least 1, got {n_boot}")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    n = matrix.shape[0]
    mean = matrix.mean(axis=0)
    if n < 2:
        return mean, np.full_like(mean, np.nan), np.full_like(mean, np.nan)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(n_boot, n))
    boots = matrix[idx].mean(axis=1)                      # (n_boot, k)
    alpha = (1 - level) / 2
    low, high = np.quantile(boots, [alpha, 1 - alpha], axis=0)
    return mean, low, high


def panel(df: pd.DataFrame, criterion: str, priority: str, n_boot: int, seed: int) -> PanelResult | None:
    """The statistics of one panel, or None when nobody answered a set of it."""
    sub = df[(df["criterion"] == criterion) & (df["priority"] == priority)] if not df.empty else df
    if sub.empty:
        return None
    wide = participant_matrix(sub, "variant")
    methods = ordered_methods(list(wide.columns))
    wide = wide[methods]
    matrix = wide.to_numpy(dtype=float)
    chi2, p, w = friedman(matrix)
    mean, low, high = bootstrap_mean_ci(matrix, n_boot, seed)
    if matrix.shape[0] >= 2 and len(methods) >= 3:
        posthoc = sp.posthoc_nemenyi_friedman(wide.reset_index(drop=True))
        posthoc = posthoc.loc[methods, methods]
        wilcoxon = wilcoxon_holm(matrix, methods)
    else:
        posthoc = pd.DataFrame(np.nan, index=methods, columns=methods)
        wilcoxon = posthoc.copy()
    ranks = {m: sub.loc[sub["variant"] == m, "rank"].to_numpy(dtype=float) for m in methods}
    return PanelResult(criterion, priority, methods, matrix.shape[0], int(sub["set_id"].nunique()), ranks,
                       mean, low, high, chi2, p, w, posthoc, wilcoxon)


def position_bias(df: pd.DataFrame) -> dict:
    """Mean rank per screen position and a Friedman test across positions (participants as blocks).

    With randomised positions an unbiased study gives every position the same mean rank ((k + 1) / 2).
    """
    if df.empty:
        return {"positions": [], "mean_rank": [], "n_participants": 0, "chi2": float("nan"),
                "p": float("nan"), "kendall_w": float("nan")}
    wide = participant_matrix(df, "position")
    chi2, p, w = friedman(wide.to_numpy(dtype=float))
    return {"positions": [int(c) for c in wide.columns], "mean_rank": wide.mean(axis=0).to_list(),
            "n_participants": int(wide.shape[0]), "chi2": chi2, "p": p, "kendall_w": w}


METRICS = (("mpjpe_mm", "MPJPE (mm)"), ("accel_mm_per_frame2", "acceleration error (mm/frame²)"))


def metric_correlation(df: pd.DataFrame) -> list[dict]:
    """Per criterion and metric: Spearman's rho between each stimulus's metric and its mean perceived rank.

    A positive rho means the metric predicts perception (a larger error is ranked worse, i.e. a larger rank).
    """
    out = []
    if df.empty:
        return out
    for criterion in sorted(df["criterion"].unique()):
        per_stim = (df[df["criterion"] == criterion]
                    .groupby("stimulus_id")
                    .agg(mean_rank=("rank", "mean"), mpjpe_mm=("mpjpe_mm", "first"),
                         accel_mm_per_frame2=("accel_mm_per_frame2", "first"), variant=("variant", "first")))
        for metric, label in METRICS:
            ok = per_stim[[metric, "mean_rank"]].dropna()
            rho, p = (stats.spearmanr(ok[metric], ok["mean_rank"]) if len(ok) >= 3
                      else (float("nan"), float("nan")))
            out.append({"criterion": criterion, "metric": metric, "metric_label": label, "n_stimuli": len(ok),
                        "spearman_rho": float(rho), "p": float(p), "points": per_stim})
    return out
