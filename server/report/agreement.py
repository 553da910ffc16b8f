"""Agreement between participants per set, and each participant's consistency with the others.

A set that nobody could judge shows a Kendall's W near 0 (its interval reaching 0); a participant who answered
at random ranks the variants uncorrelated with everyone else (Spearman's rho near 0 on every set).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from server.report.stats import kendall_w


def _set_matrix(sub: pd.DataFrame) -> pd.DataFrame:
    """(m participants, k variants) ranks of one set (a participant answers a set once)."""
    return sub.pivot_table(index="participant_id", columns="variant", values="rank", aggfunc="mean").dropna()


def w_interval(matrix: np.ndarray, n_boot: int, seed: int, level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of Kendall's W, participants (rows of ``matrix``, shape (m, k)) resampled.

    ``scipy.stats.bootstrap`` with ``paired=True`` resamples the same participants in every column.
    """
    m, k = matrix.shape
    if m < 3:
        return float("nan"), float("nan")

    def w(*columns: np.ndarray, axis: int = -1) -> np.ndarray:
        return kendall_w(np.stack(columns, axis=-1))

    res = stats.bootstrap(tuple(matrix.T), w, paired=True, vectorized=True, n_resamples=n_boot,
                          confidence_level=level, method="percentile", rng=np.random.default_rng(seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def per_set(df: pd.DataFrame, panel_of: dict[str, str], n_boot: int, seed: int, alpha: float) -> list[dict]:
    """One row per set: participants, variants, Kendall's W with its interval and the Friedman p-value.

    Parameters
    ----------
    df : DataFrame
        Tidy rows in the statistics (attention-check sets and other exclusions already removed).
    panel_of : dict
        set_id -> panel label.
    """
    out: list[dict] = []
    if df.empty:
        return out
    for set_id, sub in df.groupby("set_id", sort=True):
        wide = _set_matrix(sub)
        m, k = wide.shape
        matrix = wide.to_numpy(dtype=float)
        w = float(kendall_w(matrix))
        low, high = w_interval(matrix, n_boot, seed)
        # Friedman's statistic m (k - 1) W is chi-square with k - 1 degrees of freedom under no agreement.
        p = float(stats.chi2.sf(m * (k - 1) * w, k - 1)) if w == w else float("nan")
        out.append({"set_id": set_id, "panel": panel_of.get(str(set_id), ""), "clip": sub["clip"].iloc[0],
                    "n_participants": m, "k_variants": k, "kendall_w": w, "ci95_low": low, "ci95_high": high,
                    "p": p, "beyond_chance": bool(p < alpha) if p == p else None})
    return out


def _loo_rho(matrix: np.ndarray) -> np.ndarray:
    """(m,) Spearman's rho of each row with the mean of the other rows (leave-one-out panel ranking)."""
    m = matrix.shape[0]
    loo = (matrix.sum(axis=0, keepdims=True) - matrix) / (m - 1)
    own, other = stats.rankdata(matrix, axis=1), stats.rankdata(loo, axis=1)
    ok = (np.ptp(own, axis=1) > 0) & (np.ptp(other, axis=1) > 0)   # a constant row has no correlation
    rho = np.full(m, np.nan)
    if ok.any():
        rho[ok] = stats.pearsonr(own[ok], other[ok], axis=1).statistic
    return rho


def participant_consistency(df: pd.DataFrame, alpha: float) -> list[dict]:
    """Per participant: agreement with the others' mean ranking, and with themselves on a repeated set.

    For each set with at least three participants, Spearman's rho between the participant's ranking and the
    leave-one-out mean ranking of the others. Under random answering a rho over k objects has mean 0 and
    variance 1 / (k - 1), so z = sum(rho) / sqrt(sum(1 / (k - 1))) is about standard normal; ``p_random`` is
    its one-sided p-value and ``like_random`` says that the answers are not distinguishable from chance.
    Two sets of a criterion that show the very same stimuli (identical variants and metrics) are a repeat;
    ``repeat_rho`` is the participant's Spearman rho between their two rankings of it.
    """
    out: list[dict] = []
    if df.empty:
        return out
    parts = []
    for set_id, sub in df.groupby("set_id", sort=True):
        wide = _set_matrix(sub)
        if wide.shape[0] < 3:
            continue
        parts.append(pd.DataFrame({"participant_id": wide.index, "set_id": set_id, "k": wide.shape[1],
                                   "rho": _loo_rho(wide.to_numpy(dtype=float))}))
    loo = pd.concat(parts, ignore_index=True).dropna() if parts else pd.DataFrame(
        columns=["participant_id", "set_id", "k", "rho"])
    repeats = _repeat_rho(df)
    for pid in sorted(df["participant_id"].unique()):
        mine = loo[loo["participant_id"] == pid]
        n = len(mine)
        mean_rho = float(mine["rho"].mean()) if n else float("nan")
        z = float(mine["rho"].sum() / np.sqrt((1.0 / (mine["k"] - 1)).sum())) if n else float("nan")
        p = float(stats.norm.sf(z)) if n else float("nan")
        rep = repeats.get(pid, [])
        out.append({"participant_id": pid, "n_sets": n, "mean_rho_with_panel": mean_rho, "p_random": p,
                    "like_random": bool(p >= alpha) if n else None, "n_repeats": len(rep),
                    "repeat_rho": float(np.mean(rep)) if rep else float("nan")})
    return out


def _repeat_rho(df: pd.DataFrame) -> dict[str, list[float]]:
    """participant_id -> Spearman's rho between their rankings of each pair of repeated sets."""
    content = (df.groupby("set_id")
               .apply(lambda s: (s["criterion_id"].iloc[0],) + tuple(sorted(
                   s[["variant", "mpjpe_mm", "accel_mm_per_frame2"]].drop_duplicates()
                   .astype(str).itertuples(index=False, name=None))), include_groups=False))
    groups = [list(ids) for _, ids in content.groupby(content).groups.items() if len(ids) > 1]
    out: dict[str, list[float]] = {}
    for ids in groups:
        sub = df[df["set_id"].isin(ids)]
        table = sub.pivot_table(index=["participant_id", "set_id"], columns="variant", values="rank")
        for pid, rows in table.groupby(level=0):
            if len(rows) >= 2:
                a, b = rows.to_numpy(dtype=float)[:2]
                out.setdefault(str(pid), []).append(float(stats.spearmanr(a, b).statistic))
    return out
