"""Noise that makes motion capture look like a pose estimator's output: the public entry.

:func:`apply` checks its arguments and resolves a noise preset (:mod:`processing.noise_presets`: a published
estimator error, calibrated on the clip being noised), then draws the model (:mod:`processing.noise_model`, where
the models and their parameters are described). The names of :mod:`processing.noise_model` are re-exported here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from processing import noise_presets
from processing.motion import Motion
from processing.noise_model import MODELS, ROOT_FRAMES, NoiseParams, clip_heading, draw, markov_runs

__all__ = ["apply", "apply_with_mask", "markov_runs", "clip_heading", "MODELS", "ROOT_FRAMES", "NoiseParams"]


def apply_with_mask(motion: Motion, model: str, seed: int, **params: float | str) -> tuple[Motion, np.ndarray]:
    """Noisy copy of ``motion`` and the mask of lost frames (all False except for ``dropout``).

    Parameters
    ----------
    motion : Motion, T frames
    model : {'initial', 'final', 'dropout'}
    seed : int
        Seed of the generator; recorded by every caller that writes results.
    **params
        Overrides of :class:`NoiseParams` fields, e.g. ``distort_sd=0.5``; ``preset="3dpw-spin"`` starts from the
        final model's strengths calibrated on ``motion`` so that its expected root-relative MPJPE and Accel are
        the preset's published ones (:func:`processing.noise_presets.preset_params`); the others override it.

    Returns
    -------
    (Motion, ndarray of shape (T,) bool)
        ``dropout`` adds its base noise, then lost frames (runs: p = ``dropout_p``, ``dropout_p_after`` to
        continue) hold the last seen pose, as a tracker that lost its subject does.
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if "preset" in params:
        rest = {k: v for k, v in params.items() if k != "preset"}
        params = {**noise_presets.preset_params(str(params["preset"]), model, motion), **rest}
    unknown = sorted(set(params) - set(NoiseParams.__dataclass_fields__))
    if unknown:
        raise ValueError(f"unknown noise parameter(s) {unknown}; known: {sorted(NoiseParams.__dataclass_fields__)}")
    p = NoiseParams(**dict[str, Any](params))
    p.validate()
    return draw(motion, model, seed, p)


def apply(motion: Motion, model: str, seed: int, **params: float | str) -> Motion:
    """Noisy copy of ``motion``; see :func:`apply_with_mask` for the parameters."""
    return apply_with_mask(motion, model, seed, **params)[0]
