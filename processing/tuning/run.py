"""``jitterlab tune``: every search for every method and weight, scored on training and validation cases.

The result is one JSON document (format ``jitterlab-tune/1``)::

    {"format": "jitterlab-tune/1",
     "config": {"noise": {...}, "seeds": [...], "train": [...], "validation": [...], "weights": [...], ...},
     "noise": {"train": SUMMARY, "validation": SUMMARY},
     "thesis": {"grid": table 4.1, "params": tables 4.7/4.9, "reported": tables 4.2/4.3},
     "results": {METHOD: {"0.75": {"mean_error": ENTRY, "standard_grid": ENTRY, "adaptive_grid": ENTRY}}}}

``ENTRY`` holds ``params`` (pass them to ``processing.smooth``), ``train`` and ``validation`` (SUMMARY:
pooled ``mpjpe_mm``, ``aae_mm_per_frame2``, their ``%`` of the noise, and the normalised ``objective``) and
the search's trace. ``standard_grid`` and ``adaptive_grid`` exist for the thesis's methods only. Read it with
:func:`processing.tuning.results.tuned_params`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from processing.evaluation.cases import Case, Score, pooled
from processing.evaluation.engine import Engine, Progress
from processing.evaluation.stream import CaseSet
from processing.tuning.objective import Evaluator
from processing.tuning.results import FORMAT, WEIGHTS, weight_key
from processing.tuning.search import mean_error_search, space
from processing.tuning.thesis import (
    THESIS_GRID,
    THESIS_PARAMS,
    THESIS_REPORTED,
    adaptive_grid_search,
    standard_grid_search,
)

__all__ = ["summarise", "tune"]

OBJECTIVE = ("mean over training cases of w MPJPE/MPJPE_noise + (1 - w) AAE/AAE_noise, each error divided by "
             "the noisy input's own error on that case so that mm and mm/frame^2 are commensurable")
THESIS_OBJECTIVE = ("per case: w MPJPE + (1 - w) AAE in mm and mm/frame^2 as they are; the result is the mean "
                    "of the per-case best grid points (thesis 3.3.1)")


def summarise(ev: Evaluator, method: str, params: Mapping[str, Any], weight: float) -> dict[str, Any] | None:
    """Pooled errors of ``params`` on all of ``ev``'s cases, as % of the noise too; ``None`` if infeasible."""
    errors = ev.errors(method, dict(params))
    if errors is None:
        return None
    noise = ev.noise_scores()
    mpjpe, aae = pooled([Score(m, a, n.n_frames) for m, a, n in zip(errors.mpjpe, errors.aae, noise, strict=True)])
    noise_mpjpe, noise_aae = pooled(noise)
    return {
        "mpjpe_mm": round(mpjpe, 4), "mpjpe_pct": round(100 * mpjpe / noise_mpjpe, 2),
        "aae_mm_per_frame2": round(aae, 4), "aae_pct": round(100 * aae / noise_aae, 2),
        "objective": round(float(np.mean(errors.normalised(weight))), 5),
    }


def _noise_summary(ev: Evaluator) -> dict[str, float]:
    mpjpe, aae = pooled(ev.noise_scores())
    return {"mpjpe_mm": round(mpjpe, 4), "aae_mm_per_frame2": round(aae, 4), "cases": ev.n_cases}


def tune(
    train: Sequence[Case] | CaseSet,
    validation: Sequence[Case] | CaseSet,
    *,
    methods: Sequence[str],
    weights: Sequence[float] = WEIGHTS,
    config: Mapping[str, Any] | None = None,
    thesis_strategies: bool = True,
    on_stage: Callable[[str], Any] | None = None,
    on_evaluation: Callable[[], Any] | None = None,
    engine: Engine | None = None,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run every search and return the result document (see the module docstring).

    Parameters
    ----------
    train, validation : sequences of Case, or CaseSets
        Searches see ``train`` only; ``validation`` scores their results. A CaseSet is streamed: its cases
        are made where they are scored, by ``engine``.
    methods : sequence of str
        Methods with a search space (:func:`processing.tuning.search.space`).
    weights : sequence of float
        Weights ``w`` of MPJPE, each in [0, 1].
    config : mapping, optional
        Recorded as ``config`` (noise model, seeds, clips, ...), merged with the weights and methods.
    thesis_strategies : bool
        Also run the thesis's standard and adaptive grid searches for bspline, savgol and des.
    on_stage, on_evaluation : callables, optional
        Progress hooks: a stage name before each search; after each computed smoothing.
    engine, progress : optional
        Where a CaseSet's tasks run (default in-process) and the bar their results update.
    """
    for m in methods:
        space(m)  # no search space -> ValueError naming the method (plugins: their parameters' grids)
    if not methods:
        raise ValueError("methods is empty: give at least one method to tune")
    for w in weights:
        if not (isinstance(w, int | float) and 0.0 <= w <= 1.0):
            raise ValueError(f"weights must be numbers in [0, 1], got {w!r}")
    if len({weight_key(w) for w in weights}) != len(weights):
        raise ValueError(f"weights must be distinct, got {list(weights)}")
    ev_train = Evaluator(train, on_evaluation, engine=engine, progress=progress)
    ev_val = Evaluator(validation, on_evaluation, engine=engine, progress=progress)
    results: dict[str, Any] = {}
    for method in methods:
        results[method] = {}
        for w in weights:
            entry: dict[str, Any] = {}
            if on_stage:
                on_stage(f"{method} w={w:g} mean-error search")
            found = mean_error_search(ev_train, method, w)
            entry["mean_error"] = {
                "params": found["params"], "train": summarise(ev_train, method, found["params"], w),
                "validation": summarise(ev_val, method, found["params"], w),
                "optimiser": found["optimiser"], "grid_best": found["grid_best"], "trace": found["trace"],
            }
            if thesis_strategies and method in THESIS_GRID:
                for name, search in (("standard_grid", standard_grid_search), ("adaptive_grid", adaptive_grid_search)):
                    if on_stage:
                        on_stage(f"{method} w={w:g} {name.replace('_', ' ')} search")
                    got = search(ev_train, method, w)
                    entry[name] = {"params": got["params"], "train": summarise(ev_train, method, got["params"], w),
                                   "validation": summarise(ev_val, method, got["params"], w),
                                   **{k: v for k, v in got.items() if k != "params"}}
            results[method][weight_key(w)] = entry
    return {
        "format": FORMAT,
        "config": {**dict(config or {}), "weights": [float(w) for w in weights], "methods": list(methods),
                   "objective": OBJECTIVE, "thesis_objective": THESIS_OBJECTIVE},
        "noise": {"train": _noise_summary(ev_train), "validation": _noise_summary(ev_val)},
        "thesis": {"grid": THESIS_GRID, "params": THESIS_PARAMS, "reported": THESIS_REPORTED},
        "results": results,
    }
