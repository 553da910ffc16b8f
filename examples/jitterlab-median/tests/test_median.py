"""The example plugin's own tests: the filter against numpy's median, and the method through jitterlab."""

import numpy as np
import pytest
from jitterlab_median import MEDIAN, running_median

import processing
from processing.smoothing import get, resolve


def test_running_median_is_numpys_median_of_each_window():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 6))
    w = 7
    padded = np.pad(x, ((w // 2, w // 2), (0, 0)), mode="edge")  # mode="nearest": ends repeat the edge frame
    expected = np.median(np.lib.stride_tricks.sliding_window_view(padded, w, axis=0), axis=-1)
    np.testing.assert_allclose(running_median(x, 30.0, window_length=w), expected)


def test_a_spike_shorter_than_half_the_window_is_removed_exactly():
    x = np.zeros((30, 2))
    x[10:12] = 5.0  # two frames; a window of 5 holds at most two of them, never the majority
    np.testing.assert_array_equal(running_median(x, 30.0, window_length=5), np.zeros((30, 2)))


def test_the_entry_point_gives_this_method_with_seconds_and_limits():
    assert get("median").filter is running_median
    assert resolve("median", {"window_length": "0.2s"}, n_frames=100, fps=30.0) == {"window_length": 7}
    with pytest.raises(ValueError, match="must be odd"):
        resolve(MEDIAN, {"window_length": 4}, n_frames=100, fps=30.0)
    with pytest.raises(ValueError, match="longer than the clip"):
        resolve(MEDIAN, {"window_length": 9}, n_frames=5, fps=30.0)


def test_smoothing_a_clip_gives_unit_quaternions_closer_to_the_truth():
    clean = processing.load("deepmimic/walk")
    noisy = processing.noise.apply(clean, "initial", seed=0)
    out = processing.smooth(noisy, "median", window_length=5)
    assert np.allclose(np.linalg.norm(out.rotations, axis=-1), 1.0)
    assert processing.metrics.mpjpe(out, clean) < processing.metrics.mpjpe(noisy, clean)
