"""Forward kinematics and noise: frames per second of the vectorised core against a per-frame, per-joint loop.

Run: .venv/bin/python bench/bench_core.py
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation
from timing import best_of  # bench/timing.py

import processing


def loop_fk(motion: processing.Motion) -> np.ndarray:
    """The straightforward implementation: one scipy Rotation per frame and joint."""
    skel = motion.skeleton
    out = np.zeros((motion.n_frames, skel.n_joints, 3))
    for t in range(motion.n_frames):
        world = [None] * skel.n_joints
        for j in range(skel.n_joints):
            local = Rotation.from_quat(motion.rotations[t, j])
            parent = skel.parents[j]
            if parent < 0:
                world[j], out[t, j] = local, motion.translation[t]
            else:
                world[j] = world[parent] * local
                out[t, j] = out[t, parent] + world[parent].apply(skel.offsets[j].copy())
    return out


def main() -> None:
    clips = [processing.load(c) for c in processing.embedded_clips()]
    frames = sum(m.n_frames for m in clips)
    fast = best_of(lambda: [m.positions() for m in clips])
    slow = best_of(lambda: [loop_fk(m) for m in clips], repeat=1)
    check = max(np.abs(loop_fk(m) - m.positions()).max() for m in clips[:3])
    noise = best_of(lambda: [processing.noise.apply(m, "final", seed=0) for m in clips])
    print(f"embedded clips: {len(clips)} clips, {frames} frames, {clips[0].n_joints} joints")
    print(f"{'step':<34}{'frames/s':>14}")
    print(f"{'forward kinematics (vectorised)':<34}{frames / fast:>14,.0f}")
    print(f"{'forward kinematics (loop)':<34}{frames / slow:>14,.0f}")
    print(f"{'final noise model':<34}{frames / noise:>14,.0f}")
    print(f"FK speed-up over the loop: {slow / fast:.1f}x (max difference {check:.1e} m)")


if __name__ == "__main__":
    main()
