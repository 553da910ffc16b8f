"""Evaluation cases: a clean clip, its noisy copy under a seeded noise model, and the errors of a smoothing.

A *case* is one (clip, noise seed) pair. The clean joint positions and the noisy input's errors are computed
once per case, so that scoring a smoothing costs one smoothing, one forward kinematics and two metrics.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from processing import metrics, noise
from processing.motion import Motion

__all__ = ["DEFAULT_TILE_SECONDS", "Case", "Score", "make_cases", "pooled", "prepare_clip", "score_motion",
           "score_positions"]

# Looping clips shorter than this are tiled to it: several DeepMimic cycles last under a second (run: 25
# frames), shorter than the windows being compared; the survey's stimuli are 5 s long too.
DEFAULT_TILE_SECONDS = 5.0


@dataclass(frozen=True)
class Score:
    """Errors of one motion against its case's clean clip.

    ``mpjpe`` in mm averaged over the case's frames and joints, ``aae`` in mm/frame^2 averaged over its frames
    1 .. T-2 and joints; ``n_frames`` is T, used to pool cases frame by frame.
    """

    mpjpe: float
    aae: float
    n_frames: int


@dataclass(frozen=True, eq=False)
class Case:
    """One clean clip with one seeded noisy copy."""

    clip: str
    seed: int
    clean: Motion
    noisy: Motion
    clean_positions: np.ndarray
    noise: Score

    @property
    def label(self) -> str:
        return f"{self.clip} (seed {self.seed})"


def prepare_clip(source: str, tile_seconds: float = DEFAULT_TILE_SECONDS) -> Motion:
    """Load ``source`` (embedded name or path); a looping clip shorter than ``tile_seconds`` is tiled to it
    (:meth:`Motion.tile`: its cycle closed first, so that the clean clip has no jump at the seams).

    ``tile_seconds=0`` leaves every clip as it is. Non-looping clips are never changed.
    """
    from processing.datasets import load

    if not (isinstance(tile_seconds, int | float) and np.isfinite(tile_seconds) and tile_seconds >= 0):
        raise ValueError(f"tile_seconds must be a number >= 0, got {tile_seconds!r}")
    motion = load(source)
    if tile_seconds > 0 and motion.loop and motion.duration < tile_seconds:
        motion = motion.tile(tile_seconds)
    return motion


def score_positions(positions: np.ndarray, reference: np.ndarray) -> Score:
    """Errors of joint positions (T, J, 3) against reference positions (T, J, 3), metres."""
    return Score(
        mpjpe=metrics.mpjpe(positions, reference),
        aae=metrics.acceleration_error(positions, reference),
        n_frames=int(positions.shape[0]),
    )


def score_motion(motion: Motion, case: Case) -> Score:
    """Score ``motion`` (the same length as the case) against the case's clean positions."""
    return score_positions(motion.positions(), case.clean_positions)


def make_cases(
    clips: Sequence[str],
    model: str,
    seeds: Sequence[int],
    *,
    noise_params: dict[str, Any] | None = None,
    tile_seconds: float = DEFAULT_TILE_SECONDS,
) -> list[Case]:
    """One case per clip and seed, in the order clip-major (all seeds of the first clip first).

    Parameters
    ----------
    clips : sequence of str
        Embedded clip names or paths (not split names; resolve those with ``processing.splits.resolve_clips``).
    model : str
        Noise model name, see ``processing.noise.apply``.
    seeds : sequence of int
        Noise seeds, non-negative; every seed is used on every clip.
    noise_params : dict, optional
        Overrides of the noise model's parameters.
    tile_seconds : float
        See :func:`prepare_clip`.
    """
    if not clips:
        raise ValueError("clips is empty: give at least one clip")
    if not seeds:
        raise ValueError("seeds is empty: give at least one noise seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct, got {list(seeds)}")
    if len(set(clips)) != len(clips):
        raise ValueError(f"clips must be distinct, got {list(clips)}")
    params = dict(noise_params or {})
    cases = []
    for clip in clips:
        clean = prepare_clip(clip, tile_seconds)
        if clean.n_frames < 3:
            raise ValueError(f"{clip}: the acceleration error needs at least 3 frames, the clip has {clean.n_frames}")
        positions = clean.positions()
        for seed in seeds:
            noisy = noise.apply(clean, model, seed=seed, **params)
            cases.append(Case(clip=clip, seed=int(seed), clean=clean, noisy=noisy, clean_positions=positions,
                              noise=score_positions(noisy.positions(), positions)))
    return cases


def pooled(scores: Sequence[Score]) -> tuple[float, float]:
    """MPJPE and AAE per frame over all cases: each case weighted by its frames (T for MPJPE, T - 2 for AAE)."""
    t = np.array([s.n_frames for s in scores], dtype=np.float64)
    mpjpe = np.array([s.mpjpe for s in scores])
    aae = np.array([s.aae for s in scores])
    return float(np.sum(mpjpe * t) / np.sum(t)), float(np.sum(aae * (t - 2)) / np.sum(t - 2))
