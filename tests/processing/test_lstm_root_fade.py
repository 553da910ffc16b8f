"""The learned run removal's root correction and its fade near pi (processing/smoothing/lstm/descale.py
``fade_root``, the ``root_fade`` of ModelConfig)."""

import numpy as np
import pytest

import processing
from processing import noise
from processing import rotations as rot
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.descale import ROOT_FADE_FRAMES, fade_root, scale_input
from processing.smoothing.lstm.pipeline import denoise_with
from processing.training.presets import scale_model


def test_fade_is_the_network_below_low_the_hand_made_above_high_and_linear_between():
    angle = np.array([0.0, 1.0, 2.0, 2.25, 2.5, 3.0])
    net, hand = np.full(6, 0.8), np.full(6, -0.2)
    np.testing.assert_allclose(fade_root(net, hand, angle, (2.0, 2.5), frames=1), [0.8, 0.8, 0.8, 0.3, -0.2, -0.2])


def test_one_frame_near_pi_turns_the_correction_off_for_the_frames_around_it():
    angle = np.full(30, 0.5)
    angle[15] = 3.1
    out = fade_root(np.ones(30), np.zeros(30), angle, (2.0, 2.5))
    half = ROOT_FADE_FRAMES // 2
    off = np.zeros(30, dtype=bool)
    off[15 - half:15 + half + 1] = True
    np.testing.assert_array_equal(out[off], 0.0)
    np.testing.assert_array_equal(out[~off], 1.0)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"fade": (2.5, 2.0)}, "fade must be"),
    ({"fade": (2.0,)}, "fade must be"),
    ({"fade": (2.0, 2.5), "frames": 4}, "frames must be"),
])
def test_fade_validation(kwargs, message):
    with pytest.raises(ValueError, match=message):
        fade_root(np.zeros(3), np.zeros(3), np.zeros(3), **kwargs)


@pytest.mark.parametrize("bad", [{"root_fade": [2.5, 2.0]}, {"root_fade": [1.0]}, {"root_fade": [0.0, 4.0]},
                                 {"correct_root": False}])
def test_root_fade_config_is_checked(bad):
    with pytest.raises(ValueError, match="root_fade"):
        ModelConfig.from_dict({**scale_model().to_dict(), **bad})


def test_a_wild_root_correction_applies_away_from_pi_and_never_near_it():
    """On a spin (the root turns through pi relative to the mean heading), a network that asks for the largest
    factor everywhere gets it at the root's small angles and none of it where the angle is near pi."""
    model = ModelConfig.from_dict({**scale_model().to_dict(), "hidden_size": 8, "num_layers": 2, "seq_len": 32,
                                   "filters": []})
    noisy = noise.apply(processing.load("deepmimic/spinkick").tile(5.0), "final", seed=1)
    out = denoise_with(lambda w: np.full(w.shape[:2] + (15,), 50.0, np.float32), model, noisy)
    inp = scale_input(noisy, model.destep, model.run_model)
    angle = np.linalg.norm(inp.rotvecs[:, 0], axis=-1)
    local = rot.quat_multiply(rot.quat_conjugate(inp.heading), out[:, 0])
    r_out = np.linalg.norm(rot.quat_to_rotvec(local), axis=-1)
    half = ROOT_FADE_FRAMES // 2
    padded = np.pad(angle, half, mode="edge")
    window_max = np.lib.stride_tricks.sliding_window_view(padded, ROOT_FADE_FRAMES).max(axis=1)
    window_min = np.lib.stride_tricks.sliding_window_view(padded, ROOT_FADE_FRAMES).min(axis=1)
    near_pi, small = window_max >= 2.5, (window_max <= 2.0) & (window_min > 1e-3)
    assert near_pi.mean() > 0.05 and small.mean() > 0.2  # the clip has both
    levels = inp.levels[:, 0]
    np.testing.assert_allclose(np.log(angle[small] / r_out[small]), np.maximum(1.0035, levels[small]), atol=1e-6)
    # Near pi the hand-made factor alone (the length can fold past pi there, so compare the rotation itself).
    expected = rot.rotvec_to_quat(inp.rotvecs[near_pi, 0] * np.exp(-levels[near_pi])[:, None])
    np.testing.assert_allclose(np.abs(np.sum(expected * local[near_pi], axis=-1)), 1.0, atol=1e-9)
