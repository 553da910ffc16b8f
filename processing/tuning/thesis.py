"""The thesis's parameter analysis (section 3.3.1): standard and adaptive grid search over table 4.1.

Both pick the best grid point *per clip* by the weighted error ``e = w MPJPE + (1 - w) AAE`` (raw units, as
the thesis did) and report the average of those per-clip winners. Its discussion (5.2.2) explains why that
average need not be a good parameter set; :mod:`processing.tuning.search` minimises the mean error instead.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from processing.tuning.objective import Evaluator

__all__ = [
    "ADAPTIVE_HISTORY", "ADAPTIVE_SHRINK", "THESIS_GRID", "THESIS_PARAMS", "THESIS_REPORTED",
    "adaptive_grid_search", "average_params", "standard_grid_search",
]

# Table 4.1. The thesis's windows 10 and 30 are even, which scipy's savgol_filter used to accept as a
# half-sample-shifted filter and jitterlab rejects; the grid uses the odd neighbours 11 and 31 instead.
THESIS_GRID: dict[str, dict[str, tuple[float, ...]]] = {
    "bspline": {"s": (0.0019, 0.0030, 0.0050, 0.012, 0.019)},
    "savgol": {"window_length": (11, 17, 23, 31, 39), "polyorder": (1, 3, 5, 7, 9)},
    "des": {"alpha": (0.1, 0.3, 0.5, 0.7, 0.9), "beta": (0.04, 0.09, 0.14, 0.3, 0.4)},
}

# Tables 4.7 (best for MPJPE) and 4.9 (best for AAE): the parameters of the thesis's final results.
THESIS_PARAMS: dict[str, dict[str, dict[str, Any]]] = {
    "mpjpe": {
        "bspline": {"s": 0.0041},
        "savgol": {"window_length": 21, "polyorder": 4},
        "des": {"alpha": 0.70, "beta": 0.05},
    },
    "aae": {
        "bspline": {"s": 0.0068},
        "savgol": {"window_length": 21, "polyorder": 3},
        "des": {"alpha": 0.51, "beta": 0.09},
    },
}

# Tables 4.2 (standard) and 4.3 (adaptive) as printed, for comparison with our runs of the same procedures.
THESIS_REPORTED: dict[str, dict[str, dict[str, dict[str, float]]]] = {
    "standard": {
        "0.75": {"bspline": {"s": 0.0049}, "savgol": {"window_length": 20, "polyorder": 4},
                 "des": {"alpha": 0.70, "beta": 0.05}},
        "0.5": {"bspline": {"s": 0.0056}, "savgol": {"window_length": 20, "polyorder": 4},
                "des": {"alpha": 0.62, "beta": 0.06}},
        "0.25": {"bspline": {"s": 0.0068}, "savgol": {"window_length": 21, "polyorder": 4},
                 "des": {"alpha": 0.53, "beta": 0.07}},
    },
    "adaptive": {
        "0.75": {"bspline": {"s": 0.0041}, "savgol": {"window_length": 12, "polyorder": 2},
                 "des": {"alpha": 0.66, "beta": 0.07}},
        "0.5": {"bspline": {"s": 0.0044}, "savgol": {"window_length": 14, "polyorder": 2},
                "des": {"alpha": 0.59, "beta": 0.08}},
        "0.25": {"bspline": {"s": 0.0049}, "savgol": {"window_length": 21, "polyorder": 3},
                 "des": {"alpha": 0.51, "beta": 0.09}},
    },
}

# The adaptive search re-centres on the mean of the best parameters of the last five clips (thesis 3.3.1)
# and, to "test smaller intervals", keeps the grid's shape at half its spread: our reading of a procedure the
# thesis describes only in words.
ADAPTIVE_HISTORY = 5
ADAPTIVE_SHRINK = 0.5

_LOG_SCALED = {"s"}  # table 4.1 spaces s roughly geometrically, so it shrinks by ratios, not differences
_LIMITS = {"s": (0.0, math.inf), "alpha": (0.01, 1.0), "beta": (0.0, 1.0), "window_length": (3, math.inf),
           "polyorder": (0, math.inf)}


def _grid_points(grid: Mapping[str, Sequence[float]]) -> list[dict[str, Any]]:
    names = list(grid)
    points = [dict(zip(names, values, strict=True)) for values in itertools.product(*(grid[n] for n in names))]
    # A polynomial order must stay below the window (table 4.1 never breaks this; the adaptive grids might).
    return [p for p in points if not ("polyorder" in p and p["polyorder"] >= p["window_length"])]


def _per_case_best(ev: Evaluator, method: str, points: list[dict[str, Any]], case: int, weight: float):
    best, best_err = None, math.inf
    tried: list[dict[str, Any]] = []
    for p in points:
        errors = ev.errors(method, p, [case])
        if errors is None:
            tried.append({"params": p, "error": None})
            continue
        err = float(errors.raw(weight)[0])
        tried.append({"params": p, "error": err})
        if err < best_err:
            best, best_err = p, err
    if best is None:
        raise ValueError(f"{method}: no grid point is valid for {ev.label(case)}")
    return best, best_err, tried


def _round(name: str, value: float) -> float | int:
    if name == "window_length":
        return 2 * math.floor(value / 2) + 1  # the nearest odd window (jitterlab needs one)
    if name == "polyorder":
        return math.floor(value + 0.5)
    return float(f"{value:.4g}")


def average_params(bests: Sequence[Mapping[str, Any]]) -> tuple[dict[str, Any], dict[str, float]]:
    """The thesis's summary: the mean of each parameter over the per-clip winners.

    Returns the usable parameter set (windows to the nearest odd integer, orders to the nearest integer,
    reals to 4 significant digits) and the raw means, which is what tables 4.2 and 4.3 print.
    """
    names = list(bests[0])
    raw = {n: float(np.mean([b[n] for b in bests])) for n in names}
    used = {n: _round(n, v) for n, v in raw.items()}
    if "polyorder" in used and used["polyorder"] >= used["window_length"]:
        raise ValueError(f"averaged savgol parameters are invalid: {used}")
    return used, raw


def standard_grid_search(ev: Evaluator, method: str, weight: float, grid=None) -> dict[str, Any]:
    """Strategy 1: every case searches the whole grid; the result is the mean of the per-case winners."""
    grid = THESIS_GRID[method] if grid is None else grid
    points = _grid_points(grid)
    ev.prefetch(method, points)  # one pass over the cases for the whole grid
    per_case = []
    for i in range(ev.n_cases):
        best, err, _ = _per_case_best(ev, method, points, i, weight)
        per_case.append({"case": ev.label(i), "best": best, "error": err})
    used, raw = average_params([c["best"] for c in per_case])
    return {"params": used, "mean_of_winners": raw, "grid": {k: list(v) for k, v in grid.items()},
            "per_case": per_case}


def _recentred(grid: Mapping[str, Sequence[float]], centre: Mapping[str, float]) -> dict[str, tuple]:
    out = {}
    for name, values in grid.items():
        mid = float(np.median(values))
        low, high = _LIMITS.get(name, (-math.inf, math.inf))
        if name in _LOG_SCALED:
            new = [centre[name] * (v / mid) ** ADAPTIVE_SHRINK for v in values]
        else:
            new = [centre[name] + ADAPTIVE_SHRINK * (v - mid) for v in values]
        out[name] = tuple(sorted({_round(name, min(max(v, low), high)) for v in new}))
    return out


def adaptive_grid_search(ev: Evaluator, method: str, weight: float, grid=None) -> dict[str, Any]:
    """Strategy 2: after each case the grid is re-centred on the mean winner of the last five cases.

    The first case searches the initial grid; the result is the mean of all per-case winners, as for
    :func:`standard_grid_search`. The trace records each case's grid and winner.
    """
    initial = THESIS_GRID[method] if grid is None else grid
    current = {k: tuple(v) for k, v in initial.items()}
    per_case, bests = [], []
    for i in range(ev.n_cases):
        points = _grid_points(current)
        ev.prefetch(method, points, [i])
        best, err, _ = _per_case_best(ev, method, points, i, weight)
        per_case.append({"case": ev.label(i), "grid": {k: list(v) for k, v in current.items()},
                         "best": best, "error": err})
        bests.append(best)
        recent = bests[-ADAPTIVE_HISTORY:]
        centre = {n: float(np.mean([b[n] for b in recent])) for n in best}
        current = _recentred(initial, centre)
    used, raw = average_params(bests)
    return {"params": used, "mean_of_winners": raw, "grid": {k: list(v) for k, v in initial.items()},
            "per_case": per_case, "history": ADAPTIVE_HISTORY, "shrink": ADAPTIVE_SHRINK}
