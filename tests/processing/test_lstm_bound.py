"""The AAE taken apart (research/bound.py): its jitter-only noise is the final noise without
the runs, and its rows measure what they say."""

import numpy as np

import processing
from processing import noise
from processing import rotations as rot
from research.bound import bound_rows, jitter_only


def test_jitter_only_is_the_final_noise_with_every_run_factor_one():
    clean = processing.load("deepmimic/walk")
    full = noise.apply(clean, "final", seed=5)
    jitter = noise.apply(clean, "final", seed=5, **jitter_only({}))
    moving = ~np.array(clean.skeleton.fixed)
    moving[0] = False  # the root is noised in its heading frame; the other joints' local rotations are compared
    r = rot.quat_to_rotvec(clean.rotations[:, moving])
    v_full, v_jit = rot.quat_to_rotvec(full.rotations[:, moving]), rot.quat_to_rotvec(jitter.rotations[:, moving])
    differs = np.linalg.norm(v_full - v_jit, axis=-1) > 1e-9
    # Outside the runs the two noisy clips are the same draws; the runs cover a share of frames, not all.
    assert 0.1 < differs.mean() < 0.8
    # Inside, (beta r + n) - (r + n) lies along the clean rotation vector r: the same jitter n in both.
    inside = differs & (np.linalg.norm(v_full, axis=-1) < 2.5) & (np.linalg.norm(r, axis=-1) > 0.05)
    d = v_full[inside] - v_jit[inside]
    cross = np.linalg.norm(np.cross(d, r[inside]), axis=-1) / (np.linalg.norm(d, axis=-1) * np.linalg.norm(r[inside],
                                                                                                         axis=-1))
    assert inside.sum() > 100 and np.max(cross) < 1e-6


def test_rows_without_jitter_are_the_clean_clip_through_the_filters():
    # No jitter and no runs: the "runs removed exactly" noisy copy is the clean clip, so its row must be the
    # clean clip's; and the per-case oracle, which may choose the shipped filters, is never worse than them.
    rows = bound_rows(["deepmimic/kick"], [0, 1], params={"jitter_mean": 0.0, "jitter_sd": 0.0})
    np.testing.assert_allclose(rows["runs removed exactly"][:, :2], rows["clean through its filters"][:, :2],
                               rtol=1e-6)
    assert np.all(rows["clean through its filters"][:, 1] > 0)  # the filters do take acceleration from a kick
    assert np.all(rows["best filter per case"][:, 1] <= rows["default"][:, 1] + 1e-12)
    np.testing.assert_array_equal(rows["default"][:, 2:], rows["best filter per case"][:, 2:])
