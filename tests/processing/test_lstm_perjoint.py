"""The per-joint network (processing/training/perjoint.py): shared weights, filter at start, checkpoints."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import processing
from processing import noise
from processing.smoothing.lstm.config import ModelConfig
from processing.training import checkpoint
from processing.training.data import network_input
from processing.training.epochs import TrainResult
from processing.training.model import build_model
from processing.training.perjoint import PerJointNet

GAUSS = [{"method": "gaussian", "params": {"sigma": 2.0}}]


def _config(**changes) -> ModelConfig:
    base = dict(representation="axis_angle", hidden_size=8, num_layers=1, bidirectional=True, window="centred",
                seq_len=16, per_joint=True, filters=GAUSS)
    return ModelConfig(**{**base, **changes})


def test_config_rejects_per_joint_without_its_requirements():
    with pytest.raises(ValueError, match="per_joint"):
        _config(representation="rot6d")
    with pytest.raises(ValueError, match="per_joint"):
        _config(filters=[])
    with pytest.raises(ValueError, match="per_joint"):
        _config(residual=True)


def test_untrained_net_is_its_filter_and_weights_do_not_grow_with_joints():
    small, large = build_model(_config(), 5), build_model(_config(), 22)
    assert isinstance(small, PerJointNet)
    # Only the joint embedding grows with the skeleton: the LSTM and head are shared by all joints.
    n_small = sum(p.numel() for p in small.parameters())
    n_large = sum(p.numel() for p in large.parameters())
    assert n_large - n_small == 17 * small.embedding.embedding_dim
    x = torch.randn(3, 16, 2 * 5 * 3)
    np.testing.assert_array_equal(small(x).detach().numpy(), x[..., 15:].numpy())


def test_each_joint_is_corrected_from_its_own_channels():
    torch.manual_seed(0)
    net = build_model(_config(), 4)
    torch.nn.init.normal_(net.head.weight)
    x = torch.randn(1, 16, 2 * 4 * 3)
    y = torch.randn(1, 16, 2 * 4 * 3)
    y[..., 0:3], y[..., 12:15] = x[..., 0:3], x[..., 12:15]  # joint 0 the same in both inputs
    with torch.no_grad():
        a, b = net(x), net(y)
    np.testing.assert_allclose(a[..., :3].numpy(), b[..., :3].numpy(), atol=1e-6)
    assert not np.allclose(a[..., 3:].numpy(), b[..., 3:].numpy())


def test_per_joint_checkpoint_round_trip_smooths_like_the_trained_net(tmp_path):
    walk = processing.load("deepmimic/walk")
    config = _config()
    torch.manual_seed(1)
    net = build_model(config, walk.n_joints)
    torch.nn.init.normal_(net.head.weight, std=0.01)
    net.eval()
    from processing.training.config import TrainConfig

    result = TrainResult(net, config, TrainConfig(), walk.skeleton, {"train": [], "validation": [], "test": []})
    path = checkpoint.save(tmp_path / "pj.pt", result)
    noisy = noise.apply(walk, "final", seed=0)
    smoothed = processing.smooth(noisy, "lstm", checkpoint=str(path))
    assert smoothed.rotations.shape == walk.rotations.shape
    assert network_input(noisy, config).shape == (walk.n_frames, 2 * walk.n_joints * 3)
    again = checkpoint.load(path).net
    x = torch.from_numpy(network_input(noisy, config)[None, :16])
    with torch.no_grad():
        np.testing.assert_array_equal(again(x).numpy(), net(x).numpy())


def test_unwrapped_rotvec_keeps_a_scaled_rotation_past_pi():
    from processing import rotations as rot
    from processing.smoothing.lstm.features import encode

    # A joint at 2.5 rad, then scaled by 1.4 (a distortion run): 3.5 rad, past pi.
    axis = np.array([0.0, 0.6, 0.8])
    r = np.stack([2.5 * axis, 2.5 * axis, 3.5 * axis, 3.5 * axis])[:, None, :]
    q = rot.unroll(rot.rotvec_to_quat(r), axis=0)
    np.testing.assert_allclose(encode(q, "rotvec").reshape(4, 3), r[:, 0], atol=1e-6)
    # The [0, pi] axis-angle flips to the opposite axis instead: the scale is lost.
    assert np.linalg.norm(encode(q, "axis_angle").reshape(4, 3)[2] - 3.5 * axis) > 5.0
