"""`jitterlab fit-noise`: fit the noise presets to published estimator errors (models/noise_presets.json)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HELP = ("fit the final noise model's strength so that its noisy input has a real estimator's root-relative MPJPE "
        "and Accel (SmoothNet's input errors: 3dpw-spin, h36m-fcn, aistpp-spin); writes the presets file")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="models/noise_presets.json", metavar="FILE",
                        help="presets file to write (models/noise_presets.json, which the presets are read from)")
    parser.add_argument("--presets", nargs="+", default=None, metavar="NAME", help="only these presets")
    parser.add_argument("--seeds", nargs="+", type=int, default=None, metavar="SEED",
                        help="noise seeds pooled with every embedded clip (default 0..63)")


def run(args: argparse.Namespace) -> int:
    from processing import noise_presets as presets

    seeds = tuple(args.seeds) if args.seeds else presets.FIT_SEEDS
    if any(s < 0 for s in seeds):
        raise ValueError(f"--seeds must be non-negative, got {list(seeds)}")
    doc = presets.fit_all(tuple(args.presets) if args.presets else None, seeds=seeds)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(f"{'preset':<12} {'MPJPE mm (target)':>20} {'Accel mm/f² (target)':>22}  parameters")
    for name, p in doc["presets"].items():
        m, t = p["measured"], p["target"]
        params = ", ".join(f"{k}={v:g}" for k, v in p["params"].items())
        print(f"{name:<12} {m['mpjpe_mm']:>9.2f} ({t['mpjpe_mm']:>7.2f}) "
              f"{m['accel_mm_per_frame2']:>11.2f} ({t['accel_mm_per_frame2']:>7.2f})  {params}")
    print(f"wrote {out}")
    return 0
