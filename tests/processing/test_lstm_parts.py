"""The LSTM smoother's building blocks: representations, FK, windows and padding, augmentation, configs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import processing
from processing import rotations as rot
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.features import encode
from processing.smoothing.lstm.windows import cut, stitch
from processing.training.augment import mirror, resample, turn
from processing.training.config import TrainConfig
from processing.training.kinematics import decode_matrices, forward_kinematics
from processing.training.presets import PRESETS, preset


@pytest.fixture(scope="module")
def walk() -> processing.Motion:
    return processing.load("deepmimic/walk")


@pytest.mark.parametrize("representation", ["axis_angle", "rotvec", "rot6d"])
def test_encode_decode_round_trip(walk, representation):
    feats = encode(walk.rotations, representation)
    assert feats.shape == (walk.n_frames, walk.n_joints * (6 if representation == "rot6d" else 3))
    m = decode_matrices(torch.from_numpy(feats).double(), representation).numpy()
    np.testing.assert_allclose(m, rot.quat_to_matrix(walk.rotations), atol=1e-5)


def test_torch_forward_kinematics_matches_motion_positions(walk):
    local = torch.from_numpy(rot.quat_to_matrix(walk.rotations))
    p = forward_kinematics(local, [int(x) for x in walk.skeleton.parents], torch.tensor(walk.skeleton.offsets))
    expected = walk.positions() - walk.translation[:, None, :]
    np.testing.assert_allclose(p.numpy(), expected, atol=1e-9)


@pytest.mark.parametrize("window,seq_len", [("causal", 5), ("centred", 8), ("centred", 48)])
@pytest.mark.parametrize("n_frames", [1, 2, 7, 8, 37])
def test_cut_then_stitch_is_the_identity(window, seq_len, n_frames):
    # An identity "network" must give every frame back, however short the clip is against the window.
    x = np.arange(n_frames * 2, dtype=np.float32).reshape(n_frames, 2)
    w = cut(x, seq_len, window, stride=1 if window == "causal" else 0)
    assert w.shape[1:] == (seq_len, 2)
    np.testing.assert_array_equal(stitch(w, n_frames, seq_len, window), x)


def test_padding_repeats_the_edge_frames():
    x = np.array([[1.0], [2.0], [3.0]])
    causal = cut(x, 4, "causal")
    np.testing.assert_array_equal(causal[0, :, 0], [1, 1, 1, 1])  # frame 0 sees only itself, repeated
    np.testing.assert_array_equal(causal[2, :, 0], [1, 1, 2, 3])
    centred = cut(x, 8, "centred", stride=0)  # margin 2, one window of 8 frames
    np.testing.assert_array_equal(centred[0, :, 0], [1, 1, 1, 2, 3, 3, 3, 3])


def test_mirror_twice_is_the_identity_and_swaps_sides(walk):
    twice = mirror(mirror(walk))
    np.testing.assert_allclose(twice.rotations, walk.rotations, atol=1e-12)
    sk = walk.skeleton
    left, right = sk.index("left_ankle"), sk.index("right_ankle")
    p, pm = walk.positions(), mirror(walk).positions()
    # The mirrored left ankle is the original right ankle reflected through the lateral axis.
    reflected = p[:, right].copy()
    reflected[:, sk.lateral] *= -1
    np.testing.assert_allclose(pm[:, left], reflected, atol=1e-9)


def test_turn_rotates_positions_about_vertical(walk):
    turned = turn(walk, np.pi / 2)
    p, pt = walk.positions(), turned.positions()
    np.testing.assert_allclose(pt[..., 1], p[..., 1], atol=1e-9)  # heights unchanged
    np.testing.assert_allclose(np.linalg.norm(pt[..., [0, 2]], axis=-1), np.linalg.norm(p[..., [0, 2]], axis=-1),
                               atol=1e-9)
    assert not np.allclose(pt, p)


def test_resample_speed_one_keeps_and_two_halves(walk):
    same = resample(walk, 1.0)
    np.testing.assert_allclose(same.rotations, rot.unroll(walk.rotations), atol=1e-12)
    fast = resample(walk, 2.0)
    assert fast.n_frames == (walk.n_frames - 1) // 2 + 1
    np.testing.assert_allclose(fast.positions(), walk.positions()[::2], atol=1e-9)
    with pytest.raises(ValueError, match="speed"):
        resample(walk, 0.0)


def test_configs_reject_bad_values_by_name():
    with pytest.raises(ValueError, match="bidirectional"):
        ModelConfig(bidirectional=True, window="causal")
    with pytest.raises(ValueError, match="representation"):
        ModelConfig(representation="euler")
    with pytest.raises(ValueError, match="unknown key"):
        ModelConfig.from_dict({"hiden_size": 3})
    with pytest.raises(ValueError, match="acc_weight"):
        TrainConfig(acc_weight=-1)
    with pytest.raises(ValueError, match="speed"):
        TrainConfig(speed=[1.2, 0.8])
    with pytest.raises(ValueError, match="preset"):
        preset("huge")


def test_configs_round_trip_through_plain_dicts():
    for name in PRESETS:
        model, train, _ = preset(name)
        assert ModelConfig.from_dict(model.to_dict()) == model
        assert TrainConfig.from_dict(train.to_dict()) == train


def test_train_lstm_offers_exactly_the_presets():
    # The command keeps its own copy of the names so that `jitterlab --help` does not import the smoothers.
    from jitterlab.commands import train_lstm

    assert train_lstm._PRESETS == PRESETS


def test_blend_output_is_a_convex_mix_of_its_input_blocks():
    from processing.training.model import build_model

    config = ModelConfig(representation="rot6d", hidden_size=8, num_layers=1, bidirectional=True,
                         window="centred", seq_len=8, blend=True,
                         filters=[{"method": "gaussian", "params": {"sigma": 1.0}}])
    torch.manual_seed(0)
    net = build_model(config, n_joints=15)
    torch.nn.init.normal_(net.head.weight)  # arbitrary weights, not the near-identity start
    block = torch.randn(3, 8, 90)
    same = net(torch.cat([block, block], dim=-1))
    torch.testing.assert_close(same, block)  # weights sum to one: identical candidates come back unchanged
    lo, hi = torch.zeros_like(block), torch.ones_like(block)
    mixed = net(torch.cat([lo, hi], dim=-1))
    assert bool(((mixed >= 0) & (mixed <= 1)).all())
    with pytest.raises(ValueError, match="blend"):
        ModelConfig(blend=True)


def test_loss_terms_measure_what_they_say(walk):
    from processing.training.loss import LossSpec, window_loss

    feats = torch.from_numpy(encode(walk.rotations[:16], "rot6d"))[None]
    spec = dict(causal=False, representation="rot6d", parents=[int(p) for p in walk.skeleton.parents],
                offsets=torch.tensor(walk.skeleton.offsets, dtype=torch.float32))
    assert float(window_loss(feats, feats, LossSpec(rotation_weight=1, position_weight=1, acc_weight=1, **spec))) == 0
    # A constant offset of every feature is an error of the values but not of their accelerations.
    shifted = feats + 0.1
    rot_only = LossSpec(rotation_weight=1, position_weight=0, acc_weight=5, **spec)
    assert float(window_loss(shifted, feats, rot_only)) == pytest.approx(0.01, rel=1e-4)
    # Euclidean position error of the root-relative joints: zero for the root, positive for the others.
    euclid = LossSpec(rotation_weight=0, position_weight=1, acc_weight=0, euclidean=True, **spec)
    squared = LossSpec(rotation_weight=0, position_weight=1, acc_weight=0, **spec)
    e, s = float(window_loss(shifted, feats, euclid)), float(window_loss(shifted, feats, squared))
    assert e > 0 and s > 0 and s < e  # errors well under a metre: squares are smaller than lengths
