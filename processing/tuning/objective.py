"""Errors of a smoothing method with given parameters on a list of cases, cached per case.

Every search (the thesis's per-clip grids, the mean-error grid, the optimiser) asks for the errors of some
parameter set on some cases; the same set is often asked for again (another weight, a grid point the optimiser
revisits), so each (case, method, parameters) is smoothed and scored once. The cache is one (N, 2) float64
array per parameter set tried (16 bytes per case and set; a dict entry per case would take ~20 times that),
plus the reasons of the cases that rejected a set. A grid is asked for all at once
(:meth:`Evaluator.prefetch`), so that a streamed dataset is passed over once for the whole grid, every task
scoring all grid points on its cases.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from processing.evaluation.cases import Case, Score
from processing.evaluation.engine import Engine, Progress
from processing.evaluation.stream import DEFAULT_CHUNK, CaseSet, score_cases, score_specs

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
    """Scores parameter sets on cases, caching every (case, method, parameters).

    Parameters
    ----------
    cases : sequence of Case, or CaseSet
        Cases in memory, or described by (clip, seed) and made where they are scored (streamed).
    on_evaluation : callable, optional
        Called with no arguments after every case scored with a new parameter set.
    engine : Engine, optional
        Where a CaseSet's tasks run (default: in-process). Cases in memory are scored in-process.
    progress : Progress, optional
        Bar updated with clips and frames as tasks finish.
    """

    def __init__(self, cases: Sequence[Case] | CaseSet, on_evaluation: Callable[[], Any] | None = None, *,
                 engine: Engine | None = None, progress: Progress | None = None) -> None:
        if isinstance(cases, CaseSet):
            self.case_set: CaseSet | None = cases
            self.cases: list[Case] = []
        else:
            if not cases:
                raise ValueError("cases is empty: tuning needs at least one case")
            self.case_set, self.cases = None, list(cases)
        self.n_cases = len(cases)
        self._scores: dict[tuple, np.ndarray] = {}  # key -> (N, 2) MPJPE, AAE; NaN: not scored (or rejected)
        self._rejected: dict[tuple, dict[int, str]] = {}  # key -> case -> why it rejected the set
        self._noise = np.full((self.n_cases, 3), np.nan)  # MPJPE, AAE, frames of the noisy input
        for i, c in enumerate(self.cases):
            self._noise[i] = (c.noise.mpjpe, c.noise.aae, c.noise.n_frames)
        self._on_evaluation = on_evaluation
        self._engine = engine or Engine()
        self._progress = progress
        self.computed = 0

    def label(self, i: int) -> str:
        return self.case_set.label(i) if self.case_set is not None else self.cases[i].label

    def noise_scores(self) -> list[Score]:
        """The noisy input's errors on every case (scores the noise where not known yet)."""
        missing = [int(i) for i in np.flatnonzero(np.isnan(self._noise[:, 0]))]
        if missing:
            for _ in self._run([], missing):
                pass
        return [Score(float(m), float(a), int(t)) for m, a, t in self._noise]

    def _known(self, i: int, key: tuple) -> bool:
        scores = self._scores.get(key)
        return scores is not None and (not np.isnan(scores[i, 0]) or i in self._rejected.get(key, {}))

    def _store(self, i: int, key: tuple, value: tuple[float, float] | str) -> None:
        if isinstance(value, str):
            self._rejected.setdefault(key, {})[i] = value
            self._scores.setdefault(key, np.full((self.n_cases, 2), np.nan))
        else:
            self._scores.setdefault(key, np.full((self.n_cases, 2), np.nan))[i] = value

    def prefetch(self, method: str, points: Sequence[dict[str, Any]], indices: Sequence[int] | None = None) -> None:
        """Score every parameter set of ``points`` on the cases at ``indices`` (default all) in one pass."""
        idx = list(range(self.n_cases)) if indices is None else list(indices)
        keys = [params_key(method, p) for p in points]
        todo = [k for k, key in enumerate(keys) if any(not self._known(i, key) for i in idx)]
        if not todo:
            return
        cases = [i for i in idx if any(not self._known(i, keys[k]) for k in todo)]
        variants = [(method, dict(points[k])) for k in todo]
        for i, got in zip(cases, self._run(variants, cases), strict=True):
            for k, value in zip(todo, got, strict=True):
                if not self._known(i, keys[k]):
                    self._store(i, keys[k], value)
                    self.computed += 1
                    if self._on_evaluation is not None:
                        self._on_evaluation()

    def _run(self, variants: list[tuple[str, dict[str, Any]]], indices: list[int]) -> Iterator[list]:
        """Per case of ``indices``, in order: per variant ``(mpjpe, aae)`` or the reason it was rejected.

        A generator over the tasks' results as they come (:meth:`Engine.imap`): a pass holds a bounded number
        of tasks' results, whatever the number of cases.
        """
        results: Iterable[Any]
        if self.case_set is None:
            tasks = [indices[k:k + DEFAULT_CHUNK] for k in range(0, len(indices), DEFAULT_CHUNK)]
            results = (score_cases([self.cases[i] for i in t], variants) for t in tasks)
        else:
            cs = self.case_set
            tasks = cs.tasks(indices)
            progress = self._progress
            if progress is not None:
                progress.reset(progress.bar.desc, len(indices))

            def done(r: Any) -> None:
                if progress is not None:
                    progress.update(len(r.frames), int(r.frames.sum()))

            results = self._engine.imap(score_specs, [([cs.spec(i) for i in t], cs.noise, variants) for t in tasks],
                                        done)
        for t, r in zip(tasks, results, strict=True):
            for row, i in enumerate(t):
                self._noise[i] = (float(r.noise[row, 0]), float(r.noise[row, 1]), int(r.frames[row]))
                yield [r.rejected[p] if np.isnan(r.errors[row, p, 0]) else
                       (float(r.errors[row, p, 0]), float(r.errors[row, p, 1])) for p in range(len(variants))]

    def errors(self, method: str, params: dict[str, Any], indices: Sequence[int] | None = None) -> Errors | None:
        """Errors of ``params`` on the cases at ``indices`` (default all); ``None`` if any case rejects them.

        A parameter set that is invalid for one case (a window longer than that clip) is infeasible as a whole:
        the searches compare sets on the same cases only.
        """
        idx = list(range(self.n_cases)) if indices is None else list(indices)
        self.prefetch(method, [params], idx)
        key = params_key(method, params)
        rejected = self._rejected.get(key, {})
        if any(i in rejected for i in idx):
            return None
        arr = self._scores[key][idx]
        noise = self._noise[idx, :2]
        return Errors(mpjpe=arr[:, 0], aae=arr[:, 1], noise_mpjpe=noise[:, 0], noise_aae=noise[:, 1])

    def rejection(self, method: str, params: dict[str, Any]) -> str | None:
        """Why ``params`` was infeasible on some case already tried, or ``None``."""
        why = self._rejected.get(params_key(method, params), {})
        return next(iter(why.values()), None)
