"""Noise presets: the final noise model with its strength fitted to a real pose estimator's published error.

Each preset's target is the *input* error (before any smoothing) that SmoothNet's README reports for one
dataset and estimator, 3D keypoints, root-relative: MPJPE in mm and Accel in mm/frame². :func:`fit` finds the
jitter level (``jitter_mean``, with ``jitter_sd`` kept at the thesis's ratio to it) and the limb-distortion
spread ``distort_sd`` for which the final model's noisy input has those two errors, pooled frame by frame over
the embedded clips (looping ones tiled to 5 s, as ``jitterlab evaluate`` does) and the fitting seeds; the
corruption-run probabilities stay the thesis's. The result is ``models/noise_presets.json`` (``jitterlab
fit-noise``), which :func:`preset_params` reads.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from processing import resources

__all__ = ["PRESETS", "PRESETS_FILE", "Target", "fit", "fit_all", "measure", "preset_names", "preset_params"]

PRESETS_FILE = resources.packaged("noise_presets.json")
FORMAT = "jitterlab-noise-presets/1"
SOURCE = ("SmoothNet (Zeng et al., ECCV 2022), README of https://github.com/cure-lab/SmoothNet (commit 065387e), "
          "table '3D Keypoint Results', column 'MPJPE (Input/Output)' and 'Accel (Input/Output)', input values")
FIT_SEEDS = tuple(range(64))
FIT_TILE_SECONDS = 5.0
TOLERANCE = 0.05  # relative: the fitted noise matches each figure within 5 %


@dataclass(frozen=True)
class Target:
    """A published input error: root-relative MPJPE (mm) and Accel (mm/frame²) of 3D keypoints."""

    dataset: str
    estimator: str
    mpjpe_mm: float
    accel_mm_per_frame2: float
    row: str  # the README's row, as it reads there


PRESETS: dict[str, Target] = {
    "3dpw-spin": Target("3DPW", "SPIN", 87.58, 30.84, "3DPW | SPIN | 87.58/86.67 | 30.84/5.53"),
    "h36m-fcn": Target("Human3.6M", "FCN", 54.55, 19.17, "Human3.6M | FCN | 54.55/52.72 | 19.17/1.03"),
    "aistpp-spin": Target("AIST++", "SPIN", 107.17, 33.19, "AIST++ | SPIN | 107.17/95.21 | 33.19/4.17"),
}


def preset_names() -> tuple[str, ...]:
    return tuple(PRESETS)


@lru_cache(maxsize=4)
def _load(path: str) -> dict[str, Any]:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"{path}: noise presets cannot be read ({exc.strerror or exc}); run `jitterlab fit-noise`"
                         ) from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or not isinstance(doc.get("presets"), dict):
        raise ValueError(f"{path}: not a noise-presets file (format {FORMAT!r})")
    return doc


def preset_params(name: str, model: str = "final", path: str | Path | None = None) -> dict[str, float]:
    """The fitted noise parameters of preset ``name``, to pass to :func:`processing.noise.apply`.

    Parameters
    ----------
    name : str
        One of :data:`PRESETS` (``3dpw-spin``, ``h36m-fcn``, ``aistpp-spin``).
    model : str
        The noise model the preset is used with; presets are fitted for ``final`` only.
    path : path, optional
        The presets file (default :data:`PRESETS_FILE`).

    Raises
    ------
    ValueError
        For an unknown preset, another model, or a missing or malformed presets file.
    """
    if name not in PRESETS:
        raise ValueError(f"unknown noise preset {name!r} (known: {', '.join(PRESETS)})")
    if model != "final":
        raise ValueError(f"noise preset {name!r} is fitted for the final model, not {model!r}")
    doc = _load(str(path or PRESETS_FILE))
    entry = doc["presets"].get(name)
    if not isinstance(entry, dict) or not isinstance(entry.get("params"), dict):
        raise ValueError(f"{path or PRESETS_FILE}: preset {name!r} is missing; run `jitterlab fit-noise`")
    return {k: float(v) for k, v in entry["params"].items()}


# -- fitting ---------------------------------------------------------------------------------------------------
def _clips(tile_seconds: float) -> list:
    from processing.datasets import embedded_clips
    from processing.evaluation.cases import prepare_clip

    return [prepare_clip(c, tile_seconds) for c in embedded_clips()]


def measure(params: dict[str, float], seeds: tuple[int, ...] = FIT_SEEDS, clips: list | None = None,
            tile_seconds: float = FIT_TILE_SECONDS) -> tuple[float, float]:
    """Root-relative MPJPE (mm) and Accel (mm/frame²) of the final model's noisy input with ``params``.

    Pooled frame by frame (each clip weighted by its frames) over ``clips`` (default: every embedded clip,
    looping ones tiled to ``tile_seconds``) and ``seeds``, so that a long clip counts as much as it is seen.
    """
    from processing import metrics, noise

    clips = _clips(tile_seconds) if clips is None else clips
    err = np.zeros(2)
    frames = np.zeros(2)
    for clip in clips:
        clean = clip.positions()
        for seed in seeds:
            noisy = noise.apply(clip, "final", seed, **params).positions()
            t = clip.n_frames
            err += [metrics.mpjpe(noisy, clean, root_relative=True) * t,
                    metrics.acceleration_error(noisy, clean, root_relative=True) * (t - 2)]
            frames += [t, t - 2]
    mpjpe, accel = err / frames
    return float(mpjpe), float(accel)


def _params(x: np.ndarray) -> dict[str, float]:
    from processing.noise import NoiseParams

    base = NoiseParams()
    jitter = float(np.exp(x[0]))
    # jitter_sd keeps the thesis's ratio to jitter_mean: the clip-to-clip spread of jitter scales with it.
    return {"jitter_mean": jitter, "jitter_sd": jitter * base.jitter_sd / base.jitter_mean,
            "distort_sd": float(np.exp(x[1]))}


def fit(target: Target, seeds: tuple[int, ...] = FIT_SEEDS, clips: list | None = None,
        tile_seconds: float = FIT_TILE_SECONDS) -> dict[str, Any]:
    """Fit ``jitter_mean`` (and ``jitter_sd``) and ``distort_sd`` so that :func:`measure` hits ``target``.

    Least squares on the log ratio of measured to target errors, over the logs of the two parameters; with
    the seeds fixed the errors are a smooth function of the parameters (the jitter and the distortions are
    scaled draws of the same random numbers).

    Returns
    -------
    dict
        ``params`` (fitted, rounded to 6 significant digits), ``measured`` (``mpjpe_mm``,
        ``accel_mm_per_frame2`` of the rounded params), ``relative_error`` of each and ``n_evaluations``.
    """
    from scipy.optimize import least_squares

    clips = _clips(tile_seconds) if clips is None else clips
    goal = np.log([target.mpjpe_mm, target.accel_mm_per_frame2])

    def residual(x: np.ndarray) -> np.ndarray:
        return np.log(measure(_params(x), seeds, clips)) - goal

    # Start: the thesis's jitter, a distortion spread of 1 (the error of 87 mm needs far more than its 0.3).
    start = np.log([0.01, 1.0])
    result = least_squares(residual, start, method="trf", x_scale=1.0, diff_step=1e-3, xtol=1e-8, ftol=1e-8,
                           bounds=(np.log([1e-4, 1e-3]), np.log([1.0, 10.0])), max_nfev=60)
    params = {k: float(f"{v:.6g}") for k, v in _params(result.x).items()}
    mpjpe, accel = measure(params, seeds, clips)
    return {"params": params, "measured": {"mpjpe_mm": round(mpjpe, 3), "accel_mm_per_frame2": round(accel, 3)},
            "relative_error": {"mpjpe_mm": round(mpjpe / target.mpjpe_mm - 1, 5),
                               "accel_mm_per_frame2": round(accel / target.accel_mm_per_frame2 - 1, 5)},
            "n_evaluations": int(result.nfev)}


def fit_all(names: tuple[str, ...] | None = None, seeds: tuple[int, ...] = FIT_SEEDS,
            tile_seconds: float = FIT_TILE_SECONDS) -> dict[str, Any]:
    """Fit every preset (or ``names``); the document that ``models/noise_presets.json`` holds."""
    from processing.datasets import embedded_clips

    names = names or preset_names()
    unknown = [n for n in names if n not in PRESETS]
    if unknown:
        raise ValueError(f"unknown noise preset(s) {', '.join(unknown)} (known: {', '.join(PRESETS)})")
    clips = _clips(tile_seconds)
    presets = {}
    for name in names:
        t = PRESETS[name]
        presets[name] = {"dataset": t.dataset, "estimator": t.estimator,
                         "target": {"mpjpe_mm": t.mpjpe_mm, "accel_mm_per_frame2": t.accel_mm_per_frame2},
                         "source": {"reference": SOURCE, "row": t.row}, **fit(t, seeds, clips, tile_seconds)}
    return {"format": FORMAT, "model": "final", "metric": "root-relative MPJPE and Accel of the noisy input",
            "clips": list(embedded_clips()), "tile_seconds": tile_seconds, "seeds": list(seeds),
            "tolerance": TOLERANCE, "presets": presets}
