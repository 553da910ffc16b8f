"""Held poses (processing/smoothing/holds.py): found exactly where the dropout noise holds, filled by slerp."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

import processing
from processing import noise
from processing.smoothing.holds import fill_holds, held_frames


def _turning(n_frames: int = 40):
    """The embedded walk's skeleton, every joint turning at its own constant rate about its own axis, the root
    moving in a straight line: slerp and linear interpolation between any two frames are exact."""
    walk = processing.load("deepmimic/walk")
    rng = np.random.default_rng(0)
    n_joints = walk.n_joints
    axis = rng.normal(size=(n_joints, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rate = rng.uniform(0.02, 0.08, n_joints)
    t = np.arange(n_frames)[:, None, None]
    q = Rotation.from_rotvec((axis * rate[:, None] * t).reshape(-1, 3)).as_quat().reshape(n_frames, n_joints, 4)
    q[:, np.asarray(walk.skeleton.fixed)] = walk.rotations[0, np.asarray(walk.skeleton.fixed)]
    translation = np.array([0.01, 0.0, 0.02]) * np.arange(n_frames)[:, None] + np.array([0.0, 0.9, 0.0])
    return walk.replace(rotations=q, translation=translation, loop=False)


def _held(motion, frames):
    q, tr = motion.rotations.copy(), motion.translation.copy()
    for t in frames:
        q[t], tr[t] = q[t - 1], tr[t - 1]
    return motion.replace(rotations=q, translation=tr)


def test_the_dropout_noise_s_lost_frames_are_the_held_frames():
    clip = processing.load("deepmimic/crawl")
    for seed in range(5):
        noisy, lost = noise.apply_with_mask(clip, "dropout", seed=seed)
        assert lost.any()
        np.testing.assert_array_equal(held_frames(noisy), lost)
        assert not held_frames(noise.apply(clip, "final", seed=seed)).any()


def test_a_hold_is_filled_along_the_motion_it_hid():
    """A hold of 4 frames (11-14) and one of 1 (30) inside constant-rate turns: the filled frames are scipy's
    Slerp between the frames either side, which here is the motion itself."""
    clean = _turning()
    filled = fill_holds(_held(clean, [11, 12, 13, 14, 30]))
    np.testing.assert_allclose(np.abs(np.sum(filled.rotations * clean.rotations, axis=-1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(filled.translation, clean.translation, atol=1e-12)
    held = _held(clean, [11, 12, 13, 14])
    for j in range(clean.n_joints):
        key = Rotation.from_quat(held.rotations[[10, 15], j])
        expected = Slerp([10, 15], key)(np.arange(11, 15)).as_quat()
        np.testing.assert_allclose(np.abs(np.sum(fill_holds(held).rotations[11:15, j] * expected, axis=-1)), 1.0,
                                   atol=1e-12)


def test_frames_that_are_not_held_are_untouched_and_a_hold_at_the_end_stays():
    clean = _turning()
    held = _held(clean, [20, 36, 37, 38, 39])
    filled = fill_holds(held)
    others = np.setdiff1d(np.arange(40), [20, 36, 37, 38, 39])
    np.testing.assert_array_equal(filled.rotations[others], held.rotations[others])
    np.testing.assert_array_equal(filled.rotations[36:], held.rotations[36:])  # nothing after it to reach
    assert not np.array_equal(filled.rotations[20], held.rotations[20])
    assert fill_holds(clean) is clean


def test_a_still_pose_whose_root_moves_is_not_held():
    clean = _turning()
    q = clean.rotations.copy()
    q[5] = q[4]
    motion = clean.replace(rotations=q)
    assert not held_frames(motion).any()


def test_the_learned_smoother_fills_the_translation_of_held_frames_too():
    clip = processing.load("deepmimic/walk").tile(5.0)
    noisy, lost = noise.apply_with_mask(clip, "dropout", seed=1)
    inside = lost & (np.arange(len(lost)) < np.flatnonzero(~lost).max())  # holds with a frame after them
    assert inside.any()
    out = processing.smooth(noisy, "lstm")
    assert not held_frames(out).any()
    before = np.linalg.norm(noisy.translation - clip.translation, axis=1)[inside].mean()
    after = np.linalg.norm(out.translation - clip.translation, axis=1)[inside].mean()
    assert after < 0.5 * before


def test_any_method_fills_held_poses_when_asked_and_a_filter_then_errs_less():
    clip = processing.load("deepmimic/crawl")
    clean = clip.positions()
    noisy = noise.apply(clip, "dropout", seed=1)
    filled = processing.smooth(noisy, "butterworth", cutoff=6.0, fill_holds=True)
    np.testing.assert_array_equal(filled.rotations,
                                  processing.smooth(fill_holds(noisy), "butterworth", cutoff=6.0).rotations)
    np.testing.assert_array_equal(filled.translation, fill_holds(noisy).translation)
    error = [np.linalg.norm(m.positions() - clean, axis=-1).mean()
             for m in (filled, processing.smooth(noisy, "butterworth", cutoff=6.0))]
    assert error[0] < error[1]  # the hold and its jump were read as motion
    with pytest.raises(ValueError, match="fill_holds must be true or false, got 'yes'"):
        processing.smooth(noisy, "butterworth", fill_holds="yes")


def test_the_evaluation_scores_a_method_with_its_held_poses_filled_as_smooth_does():
    from processing.evaluation.stream import NoiseSpec, make_case, score_cases
    from processing.evaluation.variants import fitting_clips, parse_variant

    spec = parse_variant("gaussian:sigma=2,fill_holds=true")
    assert spec.params == {"sigma": 2, "fill_holds": True}
    # smooth()'s switches are not the method's parameters: no clip is left out for them
    both = [spec, parse_variant("gaussian:sigma=2,translation=true")]
    assert fitting_clips(["deepmimic/crawl"], both, 5.0) == (["deepmimic/crawl"], {})
    cases = [make_case(clip, seed, NoiseSpec.of("dropout"), cache=False)
             for clip in ("deepmimic/crawl", "deepmimic/walk") for seed in (0, 1)]
    scores = score_cases(cases, [("gaussian", {"sigma": 2}), ("gaussian", spec.params)])
    for k, case in enumerate(cases):  # the batched path against each case smoothed alone
        alone = processing.smooth(case.noisy, "gaussian", sigma=2, fill_holds=True).positions()
        np.testing.assert_allclose(scores.errors[k, 1, 0],
                                   np.linalg.norm(alone - case.clean_positions, axis=-1).mean() * 1000, rtol=1e-9)
    assert (scores.errors[:, 1, 0] < scores.errors[:, 0, 0]).all()
