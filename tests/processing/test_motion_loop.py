"""Loop closure when a looping clip is tiled (Motion.closed_cycle, Motion.tile): no jump at the seams."""

from __future__ import annotations

import numpy as np
import pytest

import processing
from processing import rotations as rot
from processing.datasets.embedded import embedded_clips
from processing.motion import Motion
from processing.skeletons import DEEPMIMIC_HUMANOID

PERIOD = 40


def _analytic(drift: float) -> tuple[Motion, np.ndarray, np.ndarray, np.ndarray]:
    """A looping clip of PERIOD + 1 frames: every joint turns about its own fixed axis by
    ``0.4 sin(2 pi t / P) + phase`` plus ``drift * t`` radians (the root about x, so the heading never changes),
    the root walks 0.02 m a frame along x and bobs by 0.03 sin(2 pi t / P) plus ``drift / 10 * t`` m.

    Returns the clip, its joint axes (J, 3) and, for 130 tiled frames n, the angle (n, J) and the height (n,) of
    the drift-free motion (what the loop closure should give: rotations about a fixed axis add, so a linear drift
    is removed exactly).
    """
    skel = DEEPMIMIC_HUMANOID
    rng = np.random.default_rng(12)
    axes = rng.normal(size=(skel.n_joints, 3))
    axes[0] = [1.0, 0.0, 0.0]
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    phase = rng.uniform(-1.0, 1.0, skel.n_joints)

    def periodic(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        wave = np.sin(2 * np.pi * t / PERIOD)
        return 0.4 * wave[:, None] + phase[None], 0.9 + 0.03 * wave

    t = np.arange(PERIOD + 1, dtype=np.float64)
    angle, height = periodic(t)
    angle = angle + drift * t[:, None]
    translation = np.stack([0.02 * t, height + drift / 10 * t, np.zeros_like(t)], axis=1)
    clip = Motion(rot.rotvec_to_quat(angle[..., None] * axes[None]), translation, 30.0, skel, loop=True)
    ref_angle, ref_height = periodic(np.arange(130, dtype=np.float64))
    return clip, axes, ref_angle, ref_height


def _angles_about_axes(motion: Motion, axes: np.ndarray) -> np.ndarray:
    """(T, J) signed angle of each rotation about its joint's axis (J, 3); the rotation must be about that axis."""
    r = motion.rotvecs()
    along = np.sum(r * axes[None], axis=-1)
    np.testing.assert_allclose(np.linalg.norm(r - along[..., None] * axes[None], axis=-1), 0.0, atol=1e-9)
    return along


@pytest.mark.parametrize("drift", [0.004, -0.01])
def test_known_closure_error_gives_continuous_position_and_velocity(drift):
    clip, axes, ref_angle, ref_height = _analytic(drift)
    tiled = clip.tile(130 / 30)
    angle = _angles_about_axes(tiled, axes)
    # The drift-free motion, built here from its formula, not from the code under test.
    np.testing.assert_allclose(angle, ref_angle, atol=1e-9)
    np.testing.assert_allclose(tiled.translation[:, 1], ref_height, atol=1e-12)
    # Finite differences across the seams (frames 39 -> 40, 79 -> 80, 119 -> 120) equal the analytic velocity
    # and acceleration there; before the closure the seam step was off by the closure error, 40 * drift.
    step = np.diff(angle, axis=0)
    true_step = np.diff(ref_angle, axis=0)
    seams = np.arange(PERIOD, 130, PERIOD)
    np.testing.assert_allclose(step[seams - 1], true_step[seams - 1], atol=1e-9)
    np.testing.assert_allclose(np.diff(step, axis=0)[seams - 1], np.diff(true_step, axis=0)[seams - 1], atol=1e-9)
    assert np.abs(step[seams - 1] - true_step[seams - 1]).max() < 1e-6 < abs(PERIOD * drift)
    # The horizontal path is the clip's own, carried on by the stride.
    np.testing.assert_allclose(tiled.translation[:, 0], 0.02 * np.arange(130), atol=1e-12)


def test_periodic_clip_is_unchanged():
    clip, axes, ref_angle, _ = _analytic(0.0)
    rotations, translation = clip.closed_cycle()
    np.testing.assert_allclose(np.abs(np.sum(rotations * clip.rotations, axis=-1)), 1.0, atol=1e-12)
    np.testing.assert_array_equal(translation, clip.translation)
    np.testing.assert_allclose(_angles_about_axes(clip.tile(130 / 30), axes), ref_angle, atol=1e-12)


def test_exactly_closing_deepmimic_cycle_is_unchanged():
    walk = processing.load("deepmimic/walk")
    heading = rot.quat_multiply(rot.yaw_quaternion(walk.rotations[-1, 0]),
                                rot.quat_conjugate(rot.yaw_quaternion(walk.rotations[0, 0])))
    r = walk.rotations.copy()
    r[-1] = r[0]
    r[-1, 0] = rot.quat_multiply(heading, r[0, 0])  # the last frame made the first pose one stride on
    t = walk.translation.copy()
    t[-1, 1] = t[0, 1]
    closing = walk.replace(rotations=r, translation=t)
    rotations, translation = closing.closed_cycle()
    np.testing.assert_allclose(np.abs(np.sum(rotations * closing.rotations, axis=-1)), 1.0, atol=1e-12)
    np.testing.assert_array_equal(translation, closing.translation)


def _peak_acc(motion: Motion) -> np.ndarray:
    """(T - 2,) the largest joint acceleration, mm/frame^2, at frames 1 .. T-2."""
    p = motion.positions()
    return 1000 * np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1).max(axis=1)


@pytest.mark.parametrize("name", [n for n in embedded_clips() if processing.load(n).loop])
def test_embedded_loops_have_no_seam_spike(name):
    """The clean clip's acceleration at the seams is within the clip's own range (tiled to 5 s).

    Without the closure the seams reached 1.3 to 7 times the clip's largest acceleration on 7 of the 11 loops
    (spinkick 392 against 75 mm/frame^2). With it, 10 of 11 stay under their own 99th percentile; cartwheel
    (50.7 against a 99th percentile of 31.4 and a largest 47.8) keeps a velocity jump: its last step and its
    first step differ, which a position closure does not change.
    """
    clip = processing.load(name)
    tiled = clip.tile(5.0)
    period = clip.n_frames - 1
    seams = np.arange(period, tiled.n_frames, period)
    acc = _peak_acc(tiled)
    at_seams = np.concatenate([acc[seams - 2], acc[seams - 1]])  # the frames either side of each seam step
    assert at_seams.max() <= 1.1 * _peak_acc(clip).max()
    # Each joint's rotation is changed by at most the angle of its closure error.
    q = rot.unroll(clip.rotations, axis=0)
    rotations, _ = clip.closed_cycle()
    diff = rot.quat_multiply(rotations, rot.quat_conjugate(q))
    change = 2 * np.arctan2(np.linalg.norm(diff[..., :3], axis=-1), np.abs(diff[..., 3]))  # (T, J) radians
    assert np.all(change <= change[-1][None] + 1e-9)


def test_closed_cycle_needs_two_frames():
    walk = processing.load("deepmimic/walk")
    with pytest.raises(ValueError, match="at least 2 frames"):
        walk.slice(0, 1).closed_cycle()
