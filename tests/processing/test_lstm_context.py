"""Convolutional networks at inference: long windows with a margin of the receptive field.

A dilated stack's output at a frame depends on a bounded stretch of frames (``ModelConfig.context``), so cutting
a clip into windows that overlap by that margin must give, frame for frame, the network's output on the whole
clip in one sequence. The references are the network itself on the whole clip (torch), and the windows' own
identity and padding.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from processing.smoothing.lstm.config import KERNEL, ModelConfig
from processing.smoothing.lstm.windows import cut_context, edge_pad, stitch_context
from processing.training.model import build_model
from processing.training.presets import default_model, scale_model, thesis_model


@pytest.mark.parametrize("n_frames", [1, 2, 17, 100])
@pytest.mark.parametrize("margin,longest", [(0, 5), (3, 1), (3, 7), (63, 2048)])
def test_cut_context_then_stitch_is_the_identity(n_frames, margin, longest):
    x = np.arange(n_frames * 2, dtype=np.float32).reshape(n_frames, 2)
    w = cut_context(x, margin, longest)
    assert len(w) == -(-n_frames // longest)  # as few windows as the limit allows
    assert w.shape[1] - 2 * margin <= longest
    np.testing.assert_array_equal(stitch_context(w, n_frames, margin), x)


def test_cut_context_pads_with_the_edge_frames():
    x = np.array([[1.0], [2.0], [3.0]])
    np.testing.assert_array_equal(cut_context(x, 2)[0, :, 0], [1, 1, 1, 2, 3, 3, 3])
    two = cut_context(x, 1, longest=2)  # two windows predicting 2 frames each, 1 frame of context
    np.testing.assert_array_equal(two[:, :, 0], [[1, 1, 2, 3], [2, 3, 3, 3]])


def test_cut_context_names_a_bad_argument():
    with pytest.raises(ValueError, match="margin"):
        cut_context(np.zeros((4, 1)), -1)
    with pytest.raises(ValueError, match="longest"):
        cut_context(np.zeros((4, 1)), 2, longest=0)
    with pytest.raises(ValueError, match="x must"):
        cut_context(np.zeros(4), 2)


def test_the_context_of_a_dilated_stack_is_its_reach_and_an_lstm_has_none():
    # kernel 5, dilations 1, 2, 4, 8, 16: 2 + 4 + 8 + 16 + 32 = 62 frames each way, one more for the step feature
    assert KERNEL == 5 and scale_model().context == 63 and default_model().context == 63
    assert ModelConfig.from_dict({**scale_model().to_dict(), "num_layers": 2}).context == 2 * 3 + 1
    assert thesis_model().context is None


def _scrambled(config: ModelConfig, n_joints: int) -> torch.nn.Module:
    torch.manual_seed(0)
    net = build_model(config, n_joints)
    with torch.no_grad():  # the head starts at zero: give it weights so that every block's output counts
        for p in net.head.parameters():
            p.copy_(0.5 * torch.randn(p.shape))
    return net.eval()


# The margin is not generous: the scale network (features computed on the whole clip) needs its reach, the
# per-joint network one frame more for the step it computes inside the window.
@pytest.mark.parametrize("preset,shortfall", [("scale", 2), ("perjoint", 1)])
def test_context_windows_give_the_networks_output_on_the_whole_clip(preset, shortfall):
    base = scale_model() if preset == "scale" else default_model()
    config = ModelConfig.from_dict({**base.to_dict(), "hidden_size": 6, "num_layers": 3, "min_correction": 0.0})
    n_frames, n_joints = 150, 3
    net = _scrambled(config, n_joints)
    # Inputs of the size real features have (tenths): the scrambled per-joint network's scale and offset grow
    # exponentially with larger ones (to 1e15 at unit inputs), where float rounding alone breaks any tolerance.
    x = 0.1 * np.random.default_rng(1).normal(size=(n_frames, config.input_width(n_joints))).astype(np.float32)

    def run(windows: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return net(torch.from_numpy(np.ascontiguousarray(windows))).numpy()

    margin = config.context
    whole = run(edge_pad(x, margin, margin)[None])[0, margin:margin + n_frames]
    windowed = stitch_context(run(cut_context(x, margin, longest=20)), n_frames, margin)  # 8 windows
    np.testing.assert_allclose(windowed, whole, atol=1e-5)
    short = stitch_context(run(cut_context(x, margin - shortfall, longest=20)), n_frames, margin - shortfall)
    assert np.abs(short - whole).max() > 1e-3
