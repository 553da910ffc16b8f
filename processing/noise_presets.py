"""Noise presets: a real pose estimator's published error, met on every clip of every skeleton.

A preset is a *target error*: the root-relative MPJPE (mm) and Accel (mm/frame²) of 3D keypoints that
SmoothNet's README reports for one dataset and estimator before smoothing (the packaged
``processing/models/noise_presets.json`` holds each figure with its source row). Applying it to a clip
(``noise.apply(m, "final", seed, preset="3dpw-spin")``) scales the final noise model so that the noise's
*expected* error on that clip, measured in joint positions, is the target: :func:`preset_params` solves for
the jitter level (``jitter_mean``, ``jitter_sd`` kept equal to it, the thesis's ratio) and the limb-distortion
spread ``distort_sd``; the run probabilities stay the thesis's.

Why per clip. The model acts on local joint rotations, so the same strengths move different skeletons' joints by
different amounts: with the strengths fitted on the embedded DeepMimic clips, a Bandai Namco clip gets about
155 mm instead of 87.58. Most of it is the distortion, which scales each joint's rotation away from the
skeleton's *rest pose*: Bandai Namco's rest pose lies along x, so its hips carry a 90-degree rotation in every
frame that DeepMimic's do not, and DeepMimic's own clips range from 27 mm (walk) to 129 mm (cartwheel) with one
set of strengths. The rest pose alone (every rotation zero: no distortion at all) or a synthetic motion cannot
predict this; the clip's own rotations do. The calibration uses nothing of the clip but its clean motion and the
noise's own draws: no estimate, no smoothing, no comparison with anything but the noise itself, so calibrating
on a held-out clip fits nothing to it (the noise is the condition every method is then compared under).

How. :func:`processing.noise_model.final_terms` draws the final model for calibration seeds of the clip's own
(:func:`calibration_seeds`: above ``2**63``, derived from the clip's content, so that they are never the seeds
results use and two clips' calibration errors are independent; about :data:`CALIBRATION_FRAMES` frames per
estimate, so a short clip is averaged over as many frames as a long one) as terms linear in the two strengths.
MPJPE, an average over frames, is estimated with every frame distorted on its own (the model's distribution per
frame, but independent frames: a clip's MPJPE under one seed of the model varies by about a third, its runs
last 25 frames; this way by a twentieth), Accel with the model's own runs; each seed's jitter spread is taken at
the quantiles of its normal (stratified). With those draws fixed the errors are smooth in the strengths, and
Powell's hybrid method (``scipy.optimize.root``) solves the two log-ratio equations, starting near the strengths
fitted on the embedded clips pooled (``start`` in the presets file, ``python -m research.fit_noise``). A clip
whose distortion alone already gives more Accel than the target at the target MPJPE (fast motion per frame:
DeepMimic's backflip at 16 fps, some Bandai Namco runs) cannot have both: it gets the target MPJPE and the least
jitter. The result is rounded to 6 significant digits and cached per clip content: the same clip always gets the
same bytes. A calibration costs about a second per clip and preset on this machine.

Precision. The expected MPJPE of a clip at its calibrated strengths is within a few per cent of the target; a
figure measured over a few seeds scatters far more (one seed: about a third, skewed: most seeds read low, a few
high), so figures pool many clips and seeds: ``processing/models/noise_presets.json`` (``checks``: DeepMimic,
SMPL, Bandai Namco) and ``tests/processing/test_noise_presets.py``.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections import OrderedDict
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from processing import metrics, resources
from processing.motion import Motion
from processing.noise_model import FinalTerms, NoiseParams, final_terms

__all__ = ["CALIBRATION_FRAMES", "CALIBRATION_SEED", "FORMAT", "MIN_SEEDS", "PRESETS_FILE", "TOLERANCE",
           "calibration_seeds", "check", "expected_error", "preset_names", "preset_params", "target"]

PRESETS_FILE = resources.packaged("noise_presets.json")
FORMAT = "jitterlab-noise-presets/2"
TOLERANCE = 0.05  # relative: a preset's error on a clip is within 5 % of its target
CALIBRATION_SEED = 2**63  # far above the seeds results use (0, 1, ...): the calibration never sees their draws
CALIBRATION_FRAMES = 2000  # per estimate: MPJPE's and Accel's
MIN_SEEDS = 8
_SOLVED_TO = 1e-3  # relative MPJPE error the solver must reach on the calibration draws
_LOW, _HIGH = np.log([1e-5, 1e-4]), np.log([1.0, 20.0])  # bounds of log(jitter_mean), log(distort_sd)
_CACHE: OrderedDict[str, dict[str, float]] = OrderedDict()
_CACHE_SIZE = 4096


@lru_cache(maxsize=4)
def _load(path: str) -> dict[str, Any]:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"{path}: noise presets cannot be read ({exc.strerror or exc}); "
                         "run `python -m research.fit_noise`") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or not isinstance(doc.get("presets"), dict):
        raise ValueError(f"{path}: not a noise-presets file (format {FORMAT!r})")
    return doc


def preset_names(path: str | Path | None = None) -> tuple[str, ...]:
    """The presets of the presets file (default :data:`PRESETS_FILE`), in its order."""
    return tuple(_load(str(path or PRESETS_FILE))["presets"])


def _entry(name: str, path: str | Path | None) -> dict[str, Any]:
    file = str(path or PRESETS_FILE)
    presets = _load(file)["presets"]
    if name not in presets:
        raise ValueError(f"unknown noise preset {name!r} (known: {', '.join(presets)})")
    entry = presets[name]
    try:
        float(entry["target"]["mpjpe_mm"]), float(entry["target"]["accel_mm_per_frame2"])
        float(entry["start"]["jitter_mean"]), float(entry["start"]["distort_sd"])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{file}: presets.{name} needs target.mpjpe_mm, target.accel_mm_per_frame2, "
                         "start.jitter_mean and start.distort_sd (numbers)") from None
    return entry


def check(name: str, model: str = "final", path: str | Path | None = None) -> None:
    """Raise ValueError unless ``name`` is a preset and ``model`` the final model (presets scale only it)."""
    _entry(name, path)
    if model != "final":
        raise ValueError(f"noise preset {name!r} is calibrated for the final model, not {model!r}")


def target(name: str, path: str | Path | None = None) -> tuple[float, float]:
    """The preset's target: root-relative MPJPE (mm) and Accel (mm/frame²)."""
    t = _entry(name, path)["target"]
    return float(t["mpjpe_mm"]), float(t["accel_mm_per_frame2"])


def calibration_seeds(motion: Motion) -> tuple[int, ...]:
    """The seeds ``motion`` is calibrated on: K of them (module docstring), each ``2**63`` plus 8 bytes of the
    SHA-256 of the clip's digest and k. Seeds of their own per clip: with shared seeds every clip of the same
    length and joint count would get the same draws, and their calibration errors would add up instead of
    averaging out over clips (measured: 7 % low on every 300-frame embedded clip at once)."""
    k = 2 * max(MIN_SEEDS, math.ceil(CALIBRATION_FRAMES / max(motion.n_frames, 1)))
    digest = _digest(motion)
    return tuple(CALIBRATION_SEED + int.from_bytes(hashlib.sha256(f"{digest}:{i}".encode()).digest()[:8], "big")
                 for i in range(k))


def _strengths(jitter_mean: float, distort_sd: float) -> dict[str, float]:
    # jitter_sd keeps the thesis's ratio to jitter_mean (1:1): the clip-to-clip spread of jitter scales with it.
    return {"jitter_mean": jitter_mean, "jitter_sd": jitter_mean, "distort_sd": distort_sd}


def expected_error(terms: FinalTerms, jitter_mean: float, distort_sd: float,
                   z: np.ndarray | None = None) -> tuple[float, float]:
    """Root-relative MPJPE (mm) and Accel (mm/frame²) of the noise drawn in ``terms``, pooled over its seeds.

    Each seed's jitter spread is ``|jitter_mean (1 + z_k)|`` (``jitter_sd = jitter_mean``); ``z`` defaults to
    the seeds' own draws ``terms.z``.
    """
    z = terms.z if z is None else z
    noisy = terms.positions(np.abs(jitter_mean * (1.0 + z)), distort_sd)
    err = (noisy - noisy[:, :, :1]) - terms.clean_relative[None]
    mpjpe, accel = metrics.batch_errors(err, np.zeros_like(err))
    return float(mpjpe.mean()), float(accel.mean())  # every seed has the clip's T frames: equal weights


def _digest(motion: Motion) -> str:
    """SHA-256 of what the noise's error depends on: the local rotations and the skeleton."""
    h = hashlib.sha256()
    s = motion.skeleton
    for a in (motion.rotations, s.offsets, s.parents, np.array(s.fixed)):
        h.update(np.ascontiguousarray(a).tobytes())
        h.update(str(a.shape).encode())
    return h.hexdigest()


def _key(motion: Motion, name: str, entry: dict[str, Any]) -> str:
    return _digest(motion) + json.dumps([name, entry["target"], entry["start"]], sort_keys=True)


def preset_params(name: str, model: str, motion: Motion, path: str | Path | None = None) -> dict[str, float]:
    """The final model's strengths that give ``motion`` preset ``name``'s error, for :func:`processing.noise.apply`.

    Parameters
    ----------
    name : str
        A preset of the presets file (``3dpw-spin``, ``h36m-fcn``, ``aistpp-spin``).
    model : str
        The noise model the preset is used with; presets calibrate the ``final`` model only.
    motion : Motion, T >= 3 frames
        The clip to be noised, on any skeleton.
    path : path, optional
        The presets file (default :data:`PRESETS_FILE`).

    Returns
    -------
    dict
        ``jitter_mean``, ``jitter_sd`` (equal) and ``distort_sd``, 6 significant digits.

    Raises
    ------
    ValueError
        For an unknown preset, another model, a malformed presets file, a clip under 3 frames, or a clip on
        which the final model cannot reach the target (one that barely moves from its rest pose).
    """
    check(name, model, path)
    if motion.n_frames < 3:
        raise ValueError(f"{motion.clip or motion.source}: noise preset {name!r} needs a clip of at least 3 frames "
                         f"(Accel), got {motion.n_frames}")
    entry = _entry(name, path)
    key = _key(motion, name, entry)
    if key not in _CACHE:
        _CACHE[key] = _calibrate(motion, name, entry)
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return dict(_CACHE[key])


def _calibrate(motion: Motion, name: str, entry: dict[str, Any]) -> dict[str, float]:
    from scipy.stats import norm

    seeds = calibration_seeds(motion)
    # MPJPE from frames distorted independently (the model's distribution per frame, far less spread over a
    # clip), Accel from the model's own runs; each with its own half of the seeds.
    frames_apart = final_terms(motion, seeds[::2], NoiseParams(), runs=False)
    in_runs = final_terms(motion, seeds[1::2], NoiseParams())
    z_apart, z_runs = (norm.ppf((np.arange(len(t.z)) + 0.5) / len(t.z)) for t in (frames_apart, in_runs))
    goal = np.log([float(entry["target"]["mpjpe_mm"]), float(entry["target"]["accel_mm_per_frame2"])])

    def residual(x: np.ndarray) -> np.ndarray:
        """log(measured / target) of MPJPE and Accel at log strengths ``x``, held to the bounds: the root finder is
        unbounded and may step far out (a strength of e^50 makes the positions overflow)."""
        x = np.clip(x, _LOW, _HIGH)
        jitter, distort = float(np.exp(x[0])), float(np.exp(x[1]))
        mpjpe = expected_error(frames_apart, jitter, distort, z_apart)[0]
        accel = expected_error(in_runs, jitter, distort, z_runs)[1]
        return np.log([mpjpe, accel]) - goal

    x = _solve(residual, np.log([float(entry["start"]["jitter_mean"]), float(entry["start"]["distort_sd"])]))
    params = {k: float(f"{v:.6g}") for k, v in _strengths(*np.exp(x)).items()}
    got = np.exp(residual(np.log([params["jitter_mean"], params["distort_sd"]])))
    if abs(got[0] - 1.0) > _SOLVED_TO:
        mpjpe, accel = np.exp(goal) * got
        raise ValueError(f"{motion.clip or motion.source}: the final noise model cannot give noise preset {name!r}'s "
                         f"MPJPE on this clip (best: {mpjpe:.1f} mm for {np.exp(goal[0]):.2f}); its joints barely "
                         "move when they turn")
    return params


def _first_guess(residual: Callable[[np.ndarray], np.ndarray], start: np.ndarray) -> tuple[np.ndarray, bool]:
    """Log strengths from two evaluations and a rough model of how the errors add up, and whether that model
    has both errors at all.

    At the start's strengths, measured with and without distortion: jitter Accel ``a_j``, total ``a``; jitter
    MPJPE ``m_j``, total ``m`` (relative to the targets). Taken as Accel adding linearly and MPJPE in quadrature,
    each part in proportion to its strength, the scales ``s`` (jitter) and ``t`` (distortion) that give both
    targets solve ``a_j s + a_d t = 1`` and ``m_j^2 s^2 + m_d^2 t^2 = 1`` (``a_d = a - a_j``,
    ``m_d^2 = m^2 - m_j^2``); there is no such ``s > 0`` when the distortion alone brings more Accel than the
    target at the target MPJPE (``a_d > m_d``: a fast clip), and jitter only adds Accel.
    """
    m, a = np.exp(residual(start))
    m_j, a_j = np.exp(residual(np.array([start[0], _LOW[1]])))
    a_d, m_d = max(a - a_j, 1e-9), float(np.sqrt(max(m * m - m_j * m_j, 1e-18)))
    if a_d >= m_d:
        return start - np.log(m), False
    # t from the Accel line, s = (1 - a_d t) / a_j, put into the MPJPE circle: a quadratic in t.
    k = m_j / a_j
    qa, qb, qc = (k * a_d) ** 2 + m_d**2, -2 * k * k * a_d, k * k - 1
    t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
    s_ = (1 - a_d * t) / a_j
    if t <= 0 or s_ <= 0:
        return start - np.log(m), True
    return start + np.log([s_, t]), True


def _solve(residual: Callable[[np.ndarray], np.ndarray], start: np.ndarray) -> np.ndarray:
    """Log strengths where both residuals vanish; where none does, the target MPJPE with the nearest Accel.

    Powell's hybrid method (MINPACK, Broyden updates) from :func:`_first_guess`. A clip whose distortion
    alone moves more than the target Accel at the target MPJPE (fast motion per frame: a backflip at 16 fps)
    cannot have both errors: it gets the least jitter (the lower bound) and the distortion that gives the MPJPE
    (Brent's method), the Accel nearest the target.
    """
    from scipy.optimize import brentq, root

    guess, both = _first_guess(residual, start)
    guess = np.clip(guess, _LOW, _HIGH)
    if both:
        sol = root(residual, guess, method="hybr", options={"xtol": 1e-5, "maxfev": 16, "eps": 1e-6})
        if sol.success and np.all(sol.x >= _LOW) and np.all(sol.x <= _HIGH) and np.max(np.abs(sol.fun)) < _SOLVED_TO:
            return np.asarray(sol.x)

    def mpjpe(v: float) -> float:
        return float(residual(np.array([_LOW[0], v]))[0])

    low, high = max(guess[1] - 1.0, _LOW[1]), min(guess[1] + 1.0, _HIGH[1])
    if mpjpe(low) * mpjpe(high) > 0:
        low, high = _LOW[1], _HIGH[1]
        if mpjpe(low) * mpjpe(high) > 0:
            return guess  # not even the MPJPE: the caller says so
    x = np.array([_LOW[0], brentq(mpjpe, low, high, xtol=1e-6)])
    if residual(x)[1] < 0 and not both:  # the rough model was wrong: there is room for jitter after all
        sol = root(residual, x, method="hybr", options={"xtol": 1e-5, "maxfev": 16, "eps": 1e-6})
        if sol.success and np.all(sol.x >= _LOW) and np.max(np.abs(sol.fun)) < _SOLVED_TO:
            return np.asarray(sol.x)
    return x
