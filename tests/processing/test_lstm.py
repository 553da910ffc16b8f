"""Training, checkpoints and the "lstm" method, on tiny models that train in seconds."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import processing
from jitterlab.cli import main as cli
from processing.smoothing.lstm.config import ModelConfig
from processing.training import checkpoint
from processing.training.config import TrainConfig
from processing.training.infer import denoise
from processing.training.train import train

TINY_CENTRED = ModelConfig(representation="rot6d", hidden_size=16, num_layers=1, bidirectional=True,
                           residual=True, window="centred", seq_len=16)
# The thesis's world-frame root noise: a larger error than the default's, which a 16-unit network learns to
# reduce within 3 epochs (on the default noise it needs more epochs than a quick test should take).
TINY_TRAIN = TrainConfig(train_clips=["deepmimic/walk", "deepmimic/run"], validation_clips=["deepmimic/kick"],
                         epochs=3, patience=3, batch_size=8, stride=4, lr=3e-3, position_weight=1.0,
                         fresh_noise=True, mirror=True, yaw=True, speed=[0.8, 1.25], seed=3,
                         noise={"model": "final", "params": {"root": "thesis"}})


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    result = train(TINY_CENTRED, TINY_TRAIN)
    path = checkpoint.save(tmp_path_factory.mktemp("ckpt") / "tiny.pt", result)
    return result, path


def test_tiny_training_lowers_the_validation_loss(tiny):
    result, _ = tiny
    assert result.metrics["validation_loss"] < result.metrics["initial_validation_loss"]
    assert len(result.history) == 3


def test_metric_selection_never_keeps_worse_than_the_untrained_network():
    result = train(TINY_CENTRED, TINY_TRAIN.replace(epochs=2, select="metrics"))
    history = [h["mpjpe_left_pct"] + h["aae_left_pct"] for h in result.history]
    assert result.metrics["best_criterion"] == min([result.metrics["initial_criterion"], *history])
    kept = result.history[result.best_epoch - 1] if result.best_epoch else None
    if kept is not None:
        assert kept["mpjpe_left_pct"] + kept["aae_left_pct"] == result.metrics["best_criterion"]
    # The recorded metrics are those of the weights kept.
    assert result.metrics["mpjpe_left_pct"] + result.metrics["aae_left_pct"] == pytest.approx(
        result.metrics["best_criterion"])


def test_thesis_model_training_lowers_the_validation_loss():
    model = ModelConfig(hidden_size=32, seq_len=5)  # the thesis's causal axis-angle LSTM, smaller
    result = train(model, TrainConfig(train_clips=["deepmimic/walk"], validation_clips=["deepmimic/run"],
                                      epochs=3, batch_size=8, lr=3e-3, acc_weight=0.25, seed=0))
    assert result.metrics["validation_loss"] < 0.9 * result.metrics["initial_validation_loss"]


def test_same_seed_gives_the_same_weights():
    short = TINY_TRAIN.replace(epochs=1)
    a, b = train(TINY_CENTRED, short), train(TINY_CENTRED, short)
    for (ka, va), (kb, vb) in zip(a.net.state_dict().items(), b.net.state_dict().items(), strict=True):
        assert ka == kb and torch.equal(va, vb)
    c = train(TINY_CENTRED, short.replace(seed=4))
    assert not torch.equal(a.net.head.weight, c.net.head.weight)


def test_checkpoint_round_trip_gives_identical_output(tiny):
    result, path = tiny
    noisy = processing.noise.apply(processing.load("deepmimic/kick"), "final", seed=1)
    direct = denoise(result.net, result.model, noisy)
    loaded = checkpoint.load(path)
    np.testing.assert_array_equal(denoise(loaded.net, loaded.model, noisy), direct)
    # The method runs the .onnx written beside the .pt: the same within float32 rounding (test_lstm_onnx.py).
    via_method = processing.smooth(noisy, "lstm", checkpoint=str(path))
    np.testing.assert_allclose(via_method.rotations, direct, atol=1e-5)
    assert not np.allclose(via_method.rotations, noisy.rotations)
    assert loaded.model == result.model and loaded.train == result.train
    assert loaded.skeleton["joint_names"] == list(noisy.skeleton.joint_names)
    assert loaded.split["train"] == ["deepmimic/walk", "deepmimic/run"]
    assert loaded.train.seed == 3 and loaded.train.noise["model"] == "final"
    assert set(loaded.metrics) >= {"mpjpe_left_pct", "aae_left_pct", "validation_loss"}


def test_checkpoint_bytes_are_reproducible(tiny, tmp_path):
    result, path = tiny
    again = checkpoint.save(tmp_path / "again.pt", result)
    assert again.read_bytes() == path.read_bytes()


def test_inference_on_a_clip_shorter_than_the_window(tiny):
    result, path = tiny
    clip = processing.noise.apply(processing.load("deepmimic/walk"), "final", seed=0).slice(0, 5)
    out = processing.smooth(clip, "lstm", checkpoint=str(path))
    assert out.rotations.shape == clip.rotations.shape
    # Defined padding: the 5 frames are the middle of one window padded with copies of the first and last frame.
    padded = np.concatenate([np.repeat(clip.rotations[:1], 4, 0), clip.rotations, np.repeat(clip.rotations[-1:], 7, 0)])
    long = clip.replace(rotations=padded, translation=np.zeros((16, 3)))
    full = denoise(result.net, result.model, long)
    np.testing.assert_allclose(np.abs(np.sum(out.rotations * full[4:9], -1)), 1.0, atol=1e-5)
    one = processing.smooth(clip.slice(0, 1), "lstm", checkpoint=str(path))
    assert one.n_frames == 1


def test_wrong_skeleton_is_a_clear_error(tiny):
    _, path = tiny
    smpl = processing.Motion(rotations=np.tile(rot_identity(22), (10, 1, 1)), translation=np.zeros((10, 3)),
                             fps=30.0, skeleton=processing.SMPL_BODY, clip="smpl-still")
    with pytest.raises(ValueError, match=r"trained for skeleton 'deepmimic_humanoid'.*'smpl22'"):
        processing.smooth(smpl, "lstm", checkpoint=str(path))


def rot_identity(n_joints: int) -> np.ndarray:
    return np.tile([0.0, 0.0, 0.0, 1.0], (n_joints, 1))


def test_corrupt_and_foreign_checkpoints_are_clear_errors(tiny, tmp_path):
    _, path = tiny
    walk = processing.load("deepmimic/walk")
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint" * 10)
    with pytest.raises(ValueError, match=r"garbage.pt: not a readable checkpoint"):
        processing.smooth(walk, "lstm", checkpoint=str(garbage))
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(path.read_bytes()[:5000])
    with pytest.raises(ValueError, match=r"truncated.pt: not a readable checkpoint"):
        checkpoint.load(truncated)
    foreign = tmp_path / "foreign.pt"
    torch.save({"state_dict": {}}, foreign)
    with pytest.raises(ValueError, match="not a jitterlab LSTM checkpoint"):
        checkpoint.load(foreign)
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        processing.smooth(walk, "lstm", checkpoint=str(tmp_path / "missing.pt"))


def test_train_lstm_command_writes_a_checkpoint(tmp_path, capsys):
    config = tmp_path / "tiny.yaml"
    config.write_text(
        "model: {representation: rot6d, hidden_size: 8, num_layers: 1, bidirectional: true, residual: true,\n"
        "        window: centred, seq_len: 8, per_joint: false}\n"
        "train: {epochs: 1, stride: 8, noise_copies: 1, tile_seconds: 0, speed: null}\n"
    )
    out = tmp_path / "m.pt"
    code = cli(["train-lstm", "--config", str(config), "--train-clips", "deepmimic/walk",
                "--validation-clips", "deepmimic/run", "--out", str(out), "--seed", "5"])
    assert code == 0, capsys.readouterr().err
    loaded = checkpoint.load(out)
    assert loaded.train.seed == 5 and loaded.model.hidden_size == 8
    assert "wrote" in capsys.readouterr().out


def test_train_lstm_command_reports_bad_input_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model: {hidden_size: -3}\n")
    assert cli(["train-lstm", "--config", str(bad), "--out", str(tmp_path / "x.pt")]) == 2
    err = capsys.readouterr().err
    assert "hidden_size" in err and "Traceback" not in err
    assert cli(["train-lstm", "--out", str(tmp_path / "x.txt")]) == 2
    assert ".pt" in capsys.readouterr().err


def test_smpl_model_trains_from_a_bedlam_file(bedlam_path, tmp_path):
    model = ModelConfig(representation="rot6d", hidden_size=8, num_layers=1, bidirectional=True, residual=True,
                        window="centred", seq_len=16)
    result = train(model, TrainConfig(train_clips=[str(bedlam_path)], validation_clips=[str(bedlam_path)],
                                      epochs=1, stride=16))
    path = checkpoint.save(tmp_path / "smpl.pt", result)
    motion = processing.load(bedlam_path)
    assert processing.smooth(motion, "lstm", checkpoint=str(path)).n_frames == motion.n_frames
    with pytest.raises(ValueError, match="trained for skeleton 'smpl22'"):
        processing.smooth(processing.load("deepmimic/walk"), "lstm", checkpoint=str(path))
