"""Benchmark of `jitterlab build` on the demo survey: a fresh build, a cached rebuild, and the pieces.

Prints wall times, stimuli per second and the cache's speed-up; and, for the two vectorised hot spots of the
builder, the same work done frame by frame in Python, as a ratio. Run: .venv/bin/python bench/bench_build.py
(the LSTM variant is swapped for the Gaussian filter with --without-lstm or when processing/models/deepmimic_lstm.pt is
not trained yet).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from processing.stimuli import build_bundle, parse_config  # noqa: E402
from processing.stimuli.character import build_character  # noqa: E402
from processing.stimuli.gltf import motion_to_glb  # noqa: E402
from processing.stimuli.variants import lowest_point  # noqa: E402


def _demo_plan(without_lstm: bool):
    text = (REPO / "survey_configs" / "demo.yaml").read_text()
    lstm = (REPO / "processing" / "models" / "deepmimic_lstm.pt").is_file() and not without_lstm
    if not lstm:
        text = text.replace("  - name: lstm\n    params: {checkpoint: deepmimic_lstm.pt}\n", "  - gaussian\n")
    return parse_config(text.encode(), file="demo.yaml", base_dir=REPO / "survey_configs"), lstm


def _lowest_point_loop(motion, mesh) -> float:
    """The same as variants.lowest_point, one frame and one vertex at a time (what a direct port would do)."""
    from scipy.spatial.transform import Rotation

    from processing.stimuli.character import rest_positions

    sk = motion.skeleton
    rest = rest_positions(sk)
    positions = motion.positions()
    best = np.inf
    for t in range(motion.n_frames):
        world = [None] * sk.n_joints
        for j in range(sk.n_joints):
            local = Rotation.from_quat(motion.rotations[t, j])
            world[j] = local if sk.parents[j] < 0 else world[sk.parents[j]] * local
        for v in np.flatnonzero(mesh.feet):
            j = mesh.joints[v]
            y = world[j].apply(mesh.positions[v] - rest[j])[1] + positions[t, j, 1]
            best = min(best, y)
    return float(best)


def main() -> None:
    plan, lstm = _demo_plan("--without-lstm" in sys.argv[1:])
    n = sum(len(s.variants) for s in plan.all_sets())
    out = Path(tempfile.mkdtemp(prefix="bench_build_"))
    try:
        t0 = time.perf_counter()
        result = build_bundle(plan, out / "demo", cache=True)
        fresh = time.perf_counter() - t0
        t0 = time.perf_counter()
        again = build_bundle(plan, out / "demo", cache=True)
        cached = time.perf_counter() - t0
    finally:
        shutil.rmtree(out)
    print(f"demo survey ({'with' if lstm else 'without'} the LSTM): {n} stimuli in {len(plan.all_sets())} sets, "
          f"{result.bytes_total / 1e6:.1f} MB")
    # Times exclude loading the config (clips, parameter checks, torch for the LSTM): the build itself.
    print(f"  fresh build      {fresh:7.2f} s   {n / fresh:7.1f} stimuli/s  "
          f"({result.n_cached} reused within the build)")
    print(f"  cached rebuild   {cached:7.2f} s   {n / cached:7.1f} stimuli/s  ({again.n_cached} from cache)")
    print(f"  cache speed-up   {fresh / cached:7.1f} x")

    import processing

    motion = processing.load("deepmimic/cartwheel").tile(327 / 60)
    mesh = build_character(motion.skeleton)
    reps = 20
    t0 = time.perf_counter()
    for _ in range(reps):
        data = motion_to_glb(motion, mesh)
    write = (time.perf_counter() - t0) / reps
    print(f"glb writer: {motion.n_frames} frames x {motion.n_joints} joints, {len(data) / 1e3:.0f} KB in "
          f"{1e3 * write:.1f} ms")
    t0 = time.perf_counter()
    for _ in range(reps):
        fast = lowest_point(motion, mesh)
    vec = (time.perf_counter() - t0) / reps
    short = motion.slice(0, 30)
    t0 = time.perf_counter()
    slow = _lowest_point_loop(short, mesh)
    loop = (time.perf_counter() - t0) * motion.n_frames / short.n_frames
    agree = abs(lowest_point(short, mesh) - slow) < 1e-9
    print(f"grounding (lowest sole over {motion.n_frames} frames, {int(mesh.feet.sum())} foot vertices, "
          f"{fast:.3f} m): vectorised {1e3 * vec:.1f} ms, frame-by-frame loop {1e3 * loop:.0f} ms (extrapolated "
          f"from 30 frames), ratio {loop / vec:.0f} x; loop and vectorised agree on 30 frames: {agree}")


if __name__ == "__main__":
    main()
