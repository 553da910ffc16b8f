"""Smoothing speed: frames per second of every method, of the whole evaluate pipeline, and of the thesis-style
per-channel loops (B-spline, Savitzky-Golay, DES) side by side with the vectorised filters, as a ratio.

Run: .venv/bin/python bench/bench_smoothing.py [--repeat 3] [--json bench/bench_smoothing.json]

``spline`` (the B-spline's smoothing condition solved exactly by a vectorised smoothing spline) is timed
against the B-spline's per-channel loop too, as the fast alternative to FITPACK.

The clips are the embedded DeepMimic clips prepared as `jitterlab evaluate` prepares them (looping clips tiled
to 5 s) under the `final` noise model, seed 0. Each figure is the best of `--repeat` runs. The JSON it writes
feeds the speed sentence of docs/results.md (`make results`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

import numpy as np
import scipy
from timing import best_of  # bench/timing.py

import processing
from processing import rotations
from processing.evaluation import make_cases
from processing.evaluation.cases import score_motion
from processing.smoothing import names, resolve, smooth, smooth_channels
from processing.smoothing.reference import bspline_loop, des_loop, savgol_loop

# The thesis's parameters for its best MPJPE results (table 4.7).
THESIS = {"bspline": {"s": 0.0041}, "savgol": {"window_length": 21, "polyorder": 4},
          "des": {"alpha": 0.7, "beta": 0.05}}
LOOPS = {"bspline": bspline_loop, "savgol": savgol_loop, "des": des_loop}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per figure; the best is kept (3)")
    parser.add_argument("--json", default="bench/bench_smoothing.json", help="where to write the figures")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")

    cases = make_cases(processing.embedded_clips(), "final", [0])
    frames = sum(c.noisy.n_frames for c in cases)
    # The channels every filter sees: unrolled quaternions, (T, 4 J).
    channels = [(rotations.unroll(c.noisy.rotations, axis=0).reshape(c.noisy.n_frames, -1), c.noisy.fps)
                for c in cases]
    n_channels = channels[0][0].shape[1]
    methods = [m for m in names() if m != "lstm"]
    print(f"embedded clips: {len(cases)} clips, {frames} frames, {n_channels} quaternion channels, final noise")

    rows = []
    for m in methods:
        t_motion = best_of(lambda m=m: [smooth(c.noisy, m) for c in cases], args.repeat)
        rows.append((f"{m} (defaults, whole motion)", frames / t_motion))
    print(f"\n{'method':<40}{'frames/s':>14}")
    for label, fps in rows:
        print(f"{label:<40}{fps:>14,.0f}")

    print(f"\n{'thesis method (table 4.7 params)':<34}{'vectorised f/s':>16}{'loop f/s':>12}{'ratio':>9}"
          f"{'max diff':>11}")
    t_vec_total = t_loop_total = 0.0
    per_method = {}
    for m, params in THESIS.items():
        t_vec = best_of(lambda m=m, p=params: [smooth_channels(x, m, fps=f, **p) for x, f in channels], args.repeat)
        loop = LOOPS[m]
        used = [resolve(m, params, n_frames=x.shape[0], fps=f) for x, f in channels]
        t_loop = best_of(lambda loop=loop, used=used: [loop(x, **u) for (x, _), u in zip(channels, used, strict=True)],
                         1 if m == "des" else args.repeat)
        diff = max(float(np.abs(smooth_channels(x, m, fps=f, **params) - loop(x, **u)).max())
                   for (x, f), u in zip(channels, used, strict=True))
        t_vec_total += t_vec
        t_loop_total += t_loop
        per_method[m] = {"vectorised_fps": frames / t_vec, "loop_fps": frames / t_loop, "ratio": t_loop / t_vec}
        print(f"{m:<34}{frames / t_vec:>16,.0f}{frames / t_loop:>12,.0f}{t_loop / t_vec:>8.1f}x{diff:>11.1e}")
    ratio = t_loop_total / t_vec_total
    print(f"{'all three':<34}{frames / t_vec_total:>16,.0f}{frames / t_loop_total:>12,.0f}{ratio:>8.1f}x")
    # The exact alternative to FITPACK: the same smoothing condition solved by the vectorised smoothing spline,
    # against the B-spline's per-channel loop (a different estimator: "max diff" is how far apart they are).
    s = THESIS["bspline"]
    t_spline = best_of(lambda: [smooth_channels(x, "spline", fps=f, **s) for x, f in channels], args.repeat)
    t_bloop = frames / per_method["bspline"]["loop_fps"]
    diff = max(float(np.abs(smooth_channels(x, "spline", fps=f, **s) - bspline_loop(x, **s)).max())
               for x, f in channels)
    per_method["spline"] = {"vectorised_fps": frames / t_spline, "loop_fps": frames / t_bloop,
                            "ratio": t_bloop / t_spline}
    print(f"{'spline vs the B-spline loop':<34}{frames / t_spline:>16,.0f}{frames / t_bloop:>12,.0f}"
          f"{t_bloop / t_spline:>8.1f}x{diff:>11.1e}")

    def pipeline() -> None:
        # What `jitterlab evaluate` does per clip: noise, every method, forward kinematics, both metrics.
        for c in cases:
            noisy = processing.noise.apply(c.clean, "final", seed=0)
            for m in methods:
                score_motion(smooth(noisy, m), c)

    t_pipe = best_of(pipeline, 1)
    pipeline_fps = frames / t_pipe
    print(f"\nevaluate pipeline (noise + {len(methods)} methods + FK + metrics): {pipeline_fps:,.0f} frames/s "
          f"({frames / t_pipe * len(methods):,.0f} smoothed-and-scored frames/s)")
    print(f"vectorised B-spline + Savitzky-Golay + DES vs the per-channel loops: {ratio:.1f}x")

    machine = f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, " \
              f"numpy {np.__version__}, scipy {scipy.__version__}, load average {os.getloadavg()[0]:.1f} at the end"
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "command": "python bench/bench_smoothing.py", "machine": machine, "frames": frames,
        "ratio": round(ratio, 2), "vectorised_fps": round(frames / t_vec_total, 1),
        "loop_fps": round(frames / t_loop_total, 1), "pipeline_fps": round(pipeline_fps, 1),
        "per_method": {m: {k: round(v, 2) for k, v in d.items()} for m, d in per_method.items()},
        "methods_fps": {label: round(fps, 1) for label, fps in rows},
    }, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
