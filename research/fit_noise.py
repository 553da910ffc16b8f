"""The noise presets' file: published targets, starting strengths, and the error they give on three skeletons.

A preset is a target error (SmoothNet's input MPJPE and Accel for one dataset and estimator); at run time
:mod:`processing.noise_presets` calibrates the final model on each clip to it. This script writes
``processing/models/noise_presets.json``:

- each preset's target and its source row (:data:`PRESETS`, typed from SmoothNet's README);
- ``start``: the strengths fitted on the embedded clips pooled (looping ones tiled to 5 s, noise seeds 0-63),
  where the per-clip calibration starts from (``--refit``; otherwise the file's are kept);
- ``checks``: the calibrated presets' root-relative MPJPE and Accel, pooled frame by frame over noise seeds
  0-31 (seeds results use; the calibration's seeds lie above 2**63), on the embedded DeepMimic clips, on
  SMPL (the embedded clips retargeted, and the BEDLAM fixture when ``../shared/fixtures`` has it) and on Bandai
  Namco dataset-2 (``--bandai DIR`` or ``JITTERLAB_BANDAI``: the dataset folder; dataset-1, the held-out test
  set, is never read here).

    python -m research.fit_noise                  # checks on DeepMimic and SMPL, start kept
    python -m research.fit_noise --bandai /work/data/bandai/dataset --refit
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from processing import metrics, noise
from processing.motion import Motion
from processing.noise_presets import FORMAT, PRESETS_FILE, TOLERANCE

REPO = Path(__file__).resolve().parents[1]
BEDLAM = REPO.parent / "shared" / "fixtures" / "bedlam_smplx_animation.npz"
SOURCE = ("SmoothNet (Zeng et al., ECCV 2022), README of https://github.com/cure-lab/SmoothNet (commit 065387e), "
          "table '3D Keypoint Results', column 'MPJPE (Input/Output)' and 'Accel (Input/Output)', input values")
FIT_SEEDS = tuple(range(64))
CHECK_SEEDS = tuple(range(32))
TILE_SECONDS = 5.0
BANDAI_TRAIN = "Bandai-Namco-Research-Motiondataset-2"
BANDAI_CLIPS = 60  # every k-th file of dataset-2, sorted by name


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


def deepmimic_clips() -> list[Motion]:
    from processing.datasets import embedded_clips
    from processing.evaluation.cases import prepare_clip

    return [prepare_clip(c, TILE_SECONDS) for c in embedded_clips()]


def smpl_clips() -> list[Motion]:
    """The embedded clips retargeted to SMPL, and the BEDLAM fixture (a real SMPL-X animation) when present."""
    import processing
    from processing.training.smpl_data import retarget

    clips = [retarget(m) for m in deepmimic_clips()]
    return clips + ([processing.load(str(BEDLAM))] if BEDLAM.is_file() else [])


def bandai_clips(root: Path, n: int = BANDAI_CLIPS) -> list[Motion]:
    """Every k-th BVH file of Bandai Namco dataset-2 under ``root`` (the training set; never dataset-1)."""
    import processing

    files = sorted(p for p in root.rglob("*.bvh") if BANDAI_TRAIN in p.parts)
    if not files:
        raise ValueError(f"{root}: no BVH files under a folder {BANDAI_TRAIN}")
    step = max(1, len(files) // n)
    return [processing.load(str(f)) for f in files[::step][:n]]


def measure(clips: list[Motion], seeds: tuple[int, ...], **params: Any) -> tuple[float, float]:
    """Root-relative MPJPE (mm) and Accel (mm/frame²) of the final noise with ``params``, pooled frame by frame
    over ``clips`` and ``seeds`` (each clip weighted by its frames: T for MPJPE, T - 2 for Accel)."""
    err, frames = np.zeros(2), np.zeros(2)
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


def fit_start(target: Target, clips: list[Motion], seeds: tuple[int, ...] = FIT_SEEDS) -> dict[str, float]:
    """One set of strengths for all ``clips`` pooled (``jitter_sd = jitter_mean``): least squares on the log
    ratio of measured to target errors, over the logs of ``jitter_mean`` and ``distort_sd``."""
    from scipy.optimize import least_squares

    goal = np.log([target.mpjpe_mm, target.accel_mm_per_frame2])

    def residual(x: np.ndarray) -> np.ndarray:
        j, d = np.exp(x)
        return np.log(measure(clips, seeds, jitter_mean=j, jitter_sd=j, distort_sd=d)) - goal

    result = least_squares(residual, np.log([0.01, 1.0]), method="trf", diff_step=1e-3, xtol=1e-8, ftol=1e-8,
                           bounds=(np.log([1e-4, 1e-3]), np.log([1.0, 10.0])), max_nfev=60)
    j, d = np.exp(result.x)
    return {"jitter_mean": float(f"{j:.6g}"), "distort_sd": float(f"{d:.6g}")}


def checks(names: list[str], bandai: Path | None) -> dict[str, Any]:
    """Each preset's pooled error on each skeleton's clips, calibrated per clip, seeds :data:`CHECK_SEEDS`."""
    sets = {"deepmimic": ("the 15 embedded DeepMimic clips, looping ones tiled to 5 s", deepmimic_clips()),
            "smpl": ("the embedded clips retargeted to SMPL_BODY" + (", and the BEDLAM fixture" if BEDLAM.is_file()
                                                                     else ""), smpl_clips())}
    if bandai is not None:
        sets["bandai_namco"] = (f"every k-th of dataset-2's files ({BANDAI_CLIPS}), raw", bandai_clips(bandai))
    out: dict[str, Any] = {}
    for skeleton, (what, clips) in sets.items():
        entry: dict[str, Any] = {"clips": what, "n_clips": len(clips), "frames": sum(c.n_frames for c in clips),
                                 "seeds": list(CHECK_SEEDS), "presets": {}}
        for name in names:
            mpjpe, accel = measure(clips, CHECK_SEEDS, preset=name)
            t = PRESETS[name]
            entry["presets"][name] = {"mpjpe_mm": round(mpjpe, 2), "accel_mm_per_frame2": round(accel, 2),
                                      "mpjpe_relative_error": round(mpjpe / t.mpjpe_mm - 1, 4),
                                      "accel_relative_error": round(accel / t.accel_mm_per_frame2 - 1, 4)}
            print(f"{skeleton:<13} {name:<12} MPJPE {mpjpe:7.2f} mm ({t.mpjpe_mm:.2f})  "
                  f"Accel {accel:6.2f} mm/f² ({t.accel_mm_per_frame2:.2f})", flush=True)
        out[skeleton] = entry
    return out


def document(names: list[str], refit: bool, bandai: Path | None, old: dict[str, Any]) -> dict[str, Any]:
    presets = {}
    clips = deepmimic_clips() if refit else []
    for name in names:
        t = PRESETS[name]
        start = fit_start(t, clips) if refit else old["presets"][name]["start"]
        presets[name] = {"dataset": t.dataset, "estimator": t.estimator, "start": start,
                         "target": {"mpjpe_mm": t.mpjpe_mm, "accel_mm_per_frame2": t.accel_mm_per_frame2},
                         "source": {"reference": SOURCE, "row": t.row}}
    doc = {"format": FORMAT, "model": "final", "metric": "root-relative MPJPE and Accel of the noisy input",
           "tolerance": TOLERANCE, "start_fit": {"clips": "the embedded clips, looping ones tiled to 5 s",
                                                 "seeds": [FIT_SEEDS[0], FIT_SEEDS[-1]]}, "presets": presets}
    # Write the targets first: the checks calibrate from this very file.
    PRESETS_FILE.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    from processing import noise_presets

    noise_presets._load.cache_clear()
    doc["checks"] = checks(names, bandai)
    return doc


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m research.fit_noise", description=__doc__.split("\n")[0])
    parser.add_argument("--presets", nargs="+", default=list(PRESETS), choices=list(PRESETS), metavar="NAME")
    parser.add_argument("--refit", action="store_true", help="fit the starting strengths again (minutes)")
    parser.add_argument("--bandai", default=os.environ.get("JITTERLAB_BANDAI"), metavar="DIR",
                        help="the Bandai Namco dataset folder (default: $JITTERLAB_BANDAI); dataset-2 is measured")
    args = parser.parse_args(argv)
    old = json.loads(PRESETS_FILE.read_text(encoding="utf-8")) if PRESETS_FILE.is_file() else {"presets": {}}
    if not args.refit and any(n not in old["presets"] for n in args.presets):
        print("python -m research.fit_noise: error: the presets file lacks a preset's start; use --refit",
              file=sys.stderr)
        return 2
    doc = document(args.presets, args.refit, Path(args.bandai) if args.bandai else None, old)
    PRESETS_FILE.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {PRESETS_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
