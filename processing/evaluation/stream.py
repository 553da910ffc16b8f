"""Cases described by (clip, seed) and made where they are scored, in batches, with a bounded cache.

A :class:`CaseSet` is the description of many cases (clip sources, noise seeds, the noise model) and nothing
else, so it costs a few bytes per case whatever the dataset's size. :func:`score_specs` runs on a worker (or
in-process): it makes the cases it is given (load, tile, noise, clean positions), smooths all cases of one
length and frame rate together for each parameter set (one filter call over all their channels, one forward
kinematics, one metrics call) and returns two numbers per case and parameter set.

Memory: a worker holds the cases of one task (at most ``chunk`` cases) plus, for searches that pass over the
cases again and again (``tune``), its case cache, which keeps the most recently used cases up to
:data:`CACHE_BYTES` bytes; the caller keeps 16 bytes per case and parameter set scored (and ``evaluate`` a
small dict per case and row for the per-case table). Measured: ``jitterlab evaluate --clips DIR`` with three
methods, in-process, peaks at 146 MB resident on a folder of 40 SMPL clips of 150 frames and at 149 MB on
1,000 of them.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from processing import metrics, noise, rotations
from processing.evaluation.cases import DEFAULT_TILE_SECONDS, Case, prepare_clip, score_positions
from processing.motion import forward_kinematics_batch
from processing.smoothing import get, resolve, smooth
from processing.smoothing.apply import switch
from processing.smoothing.batch import smooth_rotations_batch, smooth_translation_batch
from processing.smoothing.holds import fill_holds

__all__ = ["CACHE_BYTES", "DEFAULT_CHUNK", "CaseSet", "NoiseSpec", "Scores", "make_case", "score_cases",
           "score_specs"]

CACHE_BYTES = 256 * 2**20  # per process; a case of 150 frames of 22 joints takes about 0.3 MB
DEFAULT_CHUNK = 16  # cases per task: large enough to amortise the per-call cost, small enough to balance


@dataclass(frozen=True)
class NoiseSpec:
    """How a case's noisy copy is made: noise model, parameter overrides, tiling of short looping clips."""

    model: str
    params: tuple[tuple[str, Any], ...] = ()
    tile_seconds: float = DEFAULT_TILE_SECONDS

    @classmethod
    def of(cls, model: str, params: Mapping[str, Any] | None = None,
           tile_seconds: float = DEFAULT_TILE_SECONDS) -> NoiseSpec:
        return cls(model, tuple(sorted((params or {}).items())), float(tile_seconds))


@dataclass(frozen=True)
class CaseSet:
    """Cases clip-major (all seeds of the first clip first), described only.

    Parameters
    ----------
    clips : tuple of str
        Embedded clip names or file paths, distinct.
    seeds : tuple of int
        Noise seeds, distinct, each used on every clip.
    noise : NoiseSpec
    chunk : int
        Cases per task.
    """

    clips: tuple[str, ...]
    seeds: tuple[int, ...]
    noise: NoiseSpec
    chunk: int = DEFAULT_CHUNK

    def __post_init__(self) -> None:
        if not self.clips:
            raise ValueError("clips is empty: give at least one clip")
        if not self.seeds:
            raise ValueError("seeds is empty: give at least one noise seed")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct, got {list(self.seeds)}")
        if len(set(self.clips)) != len(self.clips):
            raise ValueError("clips must be distinct (a clip is listed twice)")
        if not (isinstance(self.chunk, int) and self.chunk >= 1):
            raise ValueError(f"chunk must be a positive int, got {self.chunk!r}")

    def __len__(self) -> int:
        return len(self.clips) * len(self.seeds)

    def spec(self, i: int) -> tuple[str, int]:
        """(clip, seed) of case ``i``."""
        return self.clips[i // len(self.seeds)], int(self.seeds[i % len(self.seeds)])

    def label(self, i: int) -> str:
        clip, seed = self.spec(i)
        return f"{clip} (seed {seed})"

    def tasks(self, indices: Sequence[int]) -> list[list[int]]:
        """``indices`` cut into consecutive groups of :attr:`chunk`: the same cut whatever runs them."""
        idx = list(indices)
        return [idx[k:k + self.chunk] for k in range(0, len(idx), self.chunk)]


@dataclass
class Scores:
    """What a task returns for its n cases and P parameter sets.

    ``errors`` (n, P, 2): MPJPE (mm) and AAE (mm/frame^2), NaN where a parameter set is invalid for the
    case; ``noise`` (n, 2): the noisy input's errors; ``frames`` (n,); ``fps`` (n,); ``rejected``:
    parameter-set index -> why (the first case that rejected it).
    """

    errors: np.ndarray
    noise: np.ndarray
    frames: np.ndarray
    fps: np.ndarray
    rejected: dict[int, str] = field(default_factory=dict)


class _Cache:
    """Least recently used cases up to a byte budget."""

    def __init__(self, budget: int) -> None:
        self.budget, self.used = budget, 0
        self.items: OrderedDict[tuple, tuple[Case, int]] = OrderedDict()  # key -> (case, bytes)

    def case(self, key: tuple) -> Case | None:
        got = self.items.get(key)
        if got is None:
            return None
        self.items.move_to_end(key)
        return got[0]

    def put(self, key: tuple, case: Case) -> None:
        size = case.clean.rotations.nbytes * 2 + case.clean_positions.nbytes + case.clean.translation.nbytes * 2
        if size > self.budget:
            return
        self.items[key] = (case, size)
        self.used += size
        while self.used > self.budget:
            _, (_, dropped) = self.items.popitem(last=False)
            self.used -= dropped


_CACHE = _Cache(CACHE_BYTES)


def make_case(clip: str, seed: int, spec: NoiseSpec, cache: bool = True) -> Case:
    """Load, tile and noise one case (with ``cache``, kept in the process's cache; see the module docstring)."""
    key = (clip, seed, spec)
    case = _CACHE.case(key) if cache else None
    if case is not None:
        return case
    clean = prepare_clip(clip, spec.tile_seconds)
    if clean.n_frames < 3:
        raise ValueError(f"{clip}: the acceleration error needs at least 3 frames, the clip has {clean.n_frames}")
    positions = clean.positions()
    noisy = noise.apply(clean, spec.model, seed=seed, **dict(spec.params))
    case = Case(clip=clip, seed=int(seed), clean=clean, noisy=noisy, clean_positions=positions,
                noise=score_positions(noisy.positions(), positions))
    if cache:
        _CACHE.put(key, case)
    return case


def _groups(cases: Sequence[Case]) -> dict[tuple, list[int]]:
    groups: dict[tuple, list[int]] = {}
    for k, c in enumerate(cases):
        groups.setdefault((c.noisy.n_frames, c.noisy.fps, c.noisy.skeleton.name), []).append(k)
    return groups


@dataclass
class _Group:
    """Cases of one length, frame rate and skeleton, stacked once for all parameter sets."""

    cases: list[Case]
    unrolled: np.ndarray  # (B, T, J, 4) noisy rotations, unrolled along frames
    translation: np.ndarray  # (B, T, 3)
    reference: np.ndarray  # (B, T, J, 3) clean positions
    _filled: _Group | None = field(default=None, repr=False)

    @classmethod
    def of(cls, cases: list[Case]) -> _Group:
        return cls(cases, rotations.unroll(np.stack([c.noisy.rotations for c in cases]), axis=1),
                   np.stack([c.noisy.translation for c in cases]), np.stack([c.clean_positions for c in cases]))

    def filled(self) -> _Group:
        """The same cases with their noisy inputs' held poses filled (``smooth(..., fill_holds=True)``), once."""
        if self._filled is None:
            self._filled = _Group.of([replace(c, noisy=fill_holds(c.noisy)) for c in self.cases])
        return self._filled


def _score_group(g: _Group, method: str, params: Mapping[str, Any]) -> np.ndarray:
    """(B, 2) errors of one parameter set on a group; ValueError if the parameters are invalid for it."""
    first = g.cases[0].noisy
    m = get(method)
    params = dict(params)
    translation = switch("translation", params.pop("translation", False))
    if switch("fill_holds", params.pop("fill_holds", False)):
        g = g.filled()
    if m.filter is None:  # a whole-motion method (the LSTM): clip by clip
        smoothed = [smooth(c.noisy, method, translation=translation, **params) for c in g.cases]
        rot = np.stack([s.rotations for s in smoothed])
        trans = np.stack([s.translation for s in smoothed])
    else:
        used = resolve(m, params, n_frames=first.n_frames, fps=first.fps)
        rot = smooth_rotations_batch(g.unrolled, first.fps, m, used, unrolled=True)
        trans = smooth_translation_batch(g.translation, first.fps, m, used) if translation else g.translation
    positions = forward_kinematics_batch(first.skeleton, rot, trans)
    mpjpe, aae = metrics.batch_errors(positions, g.reference)
    return np.column_stack([mpjpe, aae])


def score_cases(cases: Sequence[Case], variants: Sequence[tuple[str, Mapping[str, Any]]]) -> Scores:
    """Errors of every (method, params) in ``variants`` on every case, batched by clip length and frame rate."""
    errors = np.full((len(cases), len(variants), 2), np.nan)
    rejected: dict[int, str] = {}
    for idx in _groups(cases).values():
        group = _Group.of([cases[k] for k in idx])
        for p, (method, params) in enumerate(variants):
            try:
                errors[idx, p] = _score_group(group, method, params)
            except ValueError as exc:
                rejected.setdefault(p, f"{group.cases[0].label}: {exc}")
    noise_errors = np.array([[c.noise.mpjpe, c.noise.aae] for c in cases]).reshape(-1, 2)
    frames = np.array([c.noisy.n_frames for c in cases], dtype=np.int64)
    return Scores(errors, noise_errors, frames, np.array([c.noisy.fps for c in cases]), rejected)


def score_specs(specs: Sequence[tuple[str, int]], noise_spec: NoiseSpec,
                variants: Sequence[tuple[str, Mapping[str, Any]]], cache: bool = True) -> Scores:
    """:func:`score_cases` on cases made from (clip, seed) pairs: the task a worker runs.

    ``cache=False`` for a single pass (``evaluate``): the cases are dropped as soon as they are scored.
    """
    return score_cases([make_case(clip, seed, noise_spec, cache) for clip, seed in specs], variants)
