"""Errors of a smoothing method with given parameters on a list of cases, cached per case.

Every search (the thesis's per-clip grids, the mean-error grid, the optimiser) asks for the errors of some
parameter set on some cases; the same set is often asked for again (another weight, a grid point the optimiser
revisits), so each (case, method, parameters) is smoothed and scored once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from processing.evaluation.cases import Case, score_motion
from processing.smoothing import smooth

__all__ = ["Errors", "Evaluator", "params_key"]


def params_key(method: str, params: dict[str, Any]) -> tuple:
    """A hashable key for a parameter set (order-independent)."""
    return (method, tuple(sorted(params.items())))


@dataclass(frozen=True)
class Errors:
    """Per-case errors of one parameter set: arrays of shape (N,) for the N cases asked for.

    ``mpjpe`` (mm), ``aae`` (mm/frame^2); ``noise_mpjpe``, ``noise_aae`` are the noisy input's errors on the
    same cases.
    """

    mpjpe: np.ndarray
    aae: np.ndarray
    noise_mpjpe: np.ndarray
    noise_aae: np.ndarray

    def raw(self, weight: float) -> np.ndarray:
        """The thesis's weighted error per case, ``w MPJPE + (1 - w) AAE`` in mm and mm/frame^2 as they are."""
        return weight * self.mpjpe + (1.0 - weight) * self.aae

    def normalised(self, weight: float) -> np.ndarray:
        """Weighted error per case with each error divided by the noisy input's: 1 means "as bad as the noise".

        MPJPE (mm) and AAE (mm/frame^2) have different units and scales; dividing by the noise's own errors
        makes them commensurable, so ``w`` really is the share of attention given to MPJPE.
        """
        return weight * self.mpjpe / self.noise_mpjpe + (1.0 - weight) * self.aae / self.noise_aae


class Evaluator:
    """Scores parameter sets on ``cases``, caching every (case, method, parameters).

    Parameters
    ----------
    cases : sequence of Case
    on_evaluation : callable, optional
        Called with no arguments after every smoothing actually computed (a progress bar's ``update``).
    """

    def __init__(self, cases: Sequence[Case], on_evaluation: Callable[[], Any] | None = None) -> None:
        if not cases:
            raise ValueError("cases is empty: tuning needs at least one case")
        self.cases = list(cases)
        self._cache: dict[tuple, tuple[float, float] | str] = {}
        self._on_evaluation = on_evaluation
        self.computed = 0

    def errors(self, method: str, params: dict[str, Any], indices: Sequence[int] | None = None) -> Errors | None:
        """Errors of ``params`` on the cases at ``indices`` (default all); ``None`` if any case rejects them.

        A parameter set that is invalid for one case (a window longer than that clip) is infeasible as a whole:
        the searches compare sets on the same cases only.
        """
        idx = range(len(self.cases)) if indices is None else indices
        key = params_key(method, params)
        values = []
        for i in idx:
            got = self._cache.get((i, key))
            if got is None:
                got = self._compute(i, method, params)
                self._cache[(i, key)] = got
            if isinstance(got, str):
                return None
            values.append(got)
        arr = np.array(values, dtype=np.float64).reshape(-1, 2)
        noise = np.array([[self.cases[i].noise.mpjpe, self.cases[i].noise.aae] for i in idx]).reshape(-1, 2)
        return Errors(mpjpe=arr[:, 0], aae=arr[:, 1], noise_mpjpe=noise[:, 0], noise_aae=noise[:, 1])

    def rejection(self, method: str, params: dict[str, Any]) -> str | None:
        """Why ``params`` was infeasible on some case already tried, or ``None``."""
        key = params_key(method, params)
        for (_, k), v in self._cache.items():
            if k == key and isinstance(v, str):
                return v
        return None

    def _compute(self, i: int, method: str, params: dict[str, Any]) -> tuple[float, float] | str:
        case = self.cases[i]
        try:
            smoothed = smooth(case.noisy, method, **params)
        except ValueError as exc:
            return f"{case.label}: {exc}"
        score = score_motion(smoothed, case)
        self.computed += 1
        if self._on_evaluation is not None:
            self._on_evaluation()
        return score.mpjpe, score.aae
