"""train-lstm on a dataset folder: its split's train and validation parts, training clips loaded in shards."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import processing
from jitterlab.cli import main as cli
from processing.smoothing.lstm.config import ModelConfig
from processing.splits import dataset_split
from processing.training import checkpoint
from processing.training.config import TrainConfig
from processing.training.data import load_clips, noisy_pairs
from processing.training.shards import TrainingClips
from processing.training.train import train

CLIPS = ["deepmimic/walk", "deepmimic/run", "deepmimic/jump", "deepmimic/punch", "deepmimic/kick"]
TINY = ("model: {representation: rot6d, hidden_size: 8, num_layers: 1, bidirectional: true, residual: true,\n"
        "        window: centred, seq_len: 8, per_joint: false}\n"
        "train: {epochs: 1, stride: 8, noise_copies: 1, tile_seconds: 0, speed: null}\n")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("lstm-dataset")
    for name in CLIPS:
        processing.load(name).save(root / f"{name.split('/')[1]}.npz")
    return root


def _config(**train: object) -> tuple[ModelConfig, TrainConfig]:
    model = ModelConfig.from_dict({"representation": "rot6d", "hidden_size": 8, "num_layers": 1,
                                   "bidirectional": True, "residual": True, "window": "centred", "seq_len": 8,
                                   "per_joint": False})
    return model, TrainConfig.from_dict({"epochs": 1, "stride": 8, "noise_copies": 1, "tile_seconds": 0,
                                         "speed": None, **train})


def test_train_lstm_takes_a_folder_and_trains_on_its_split(dataset, tmp_path, capsys) -> None:
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY)
    out = tmp_path / "m.pt"
    assert cli(["train-lstm", "--config", str(config), "--clips", str(dataset), "--split-seed", "2",
                "--out", str(out), "--quiet"]) == 0, capsys.readouterr().err
    split = dataset_split(str(dataset), seed=2)
    loaded = checkpoint.load(out)
    assert loaded.train.train_clips == list(split.train) and loaded.train.validation_clips == list(split.validation)
    assert len(split.train) == 3 and not set(split.train) & set(split.validation)


def test_train_lstm_dataset_options_are_one_line_errors(dataset, tmp_path, capsys) -> None:
    out = str(tmp_path / "m.pt")
    assert cli(["train-lstm", "--clips", str(dataset), "--train-clips", "deepmimic/walk", "--out", out]) == 2
    assert "not both" in capsys.readouterr().err
    assert cli(["train-lstm", "--split-file", "s.json", "--out", out]) == 2
    assert "--split-file needs --clips" in capsys.readouterr().err
    one = tmp_path / "one"
    one.mkdir()
    processing.load("deepmimic/walk").save(one / "walk.npz")
    assert cli(["train-lstm", "--clips", str(one), "--out", out]) == 2
    assert "at least 3 distinct clips" in capsys.readouterr().err
    split = tmp_path / "split.json"
    split.write_text('{"train": ["walk.npz", "run.npz"]}')
    assert cli(["train-lstm", "--clips", str(dataset), "--split-file", str(split), "--out", out]) == 2
    err = capsys.readouterr().err
    assert "the validation part of its split is empty" in err and "Traceback" not in err


def test_shards_hold_a_bounded_number_of_clips_and_keep_fixed_noise_fixed(dataset) -> None:
    files = sorted(str(p) for p in dataset.glob("*.npz"))
    _, cfg = _config(noise_copies=2)
    sharded = TrainingClips(files, cfg, shard_clips=2)
    assert [len(p) for p in sharded.parts] == [2, 2, 1]
    first = list(sharded.epoch(np.random.default_rng(0), seed=7))
    assert [len(pairs) for pairs in first] == [4, 4, 2]  # 2 noise copies of each clip of the shard
    again = list(sharded.epoch(np.random.default_rng(99), seed=7))  # fixed noise: from the seed, not the stream
    for a, b in zip(first, again, strict=True):
        assert all(np.array_equal(x[0].rotations, y[0].rotations) for x, y in zip(a, b, strict=True))
    # One shard: the pairs that training drew before shards existed (the whole set from the run's stream).
    whole = TrainingClips(files, cfg)
    assert len(whole.parts) == 1
    got = next(whole.epoch(np.random.default_rng(5), seed=7))
    expected = noisy_pairs(load_clips(files), cfg, np.random.default_rng(5), augmented=True)
    assert all(np.array_equal(x[0].rotations, y[0].rotations) for x, y in zip(got, expected, strict=True))


def test_training_in_shards_is_deterministic_and_sees_every_clip(dataset) -> None:
    files = sorted(str(p) for p in dataset.glob("*.npz"))
    model, cfg = _config(train_clips=files[:3], validation_clips=files[3:], seed=1)
    a = train(model, cfg, shard_clips=1)
    b = train(model, cfg, shard_clips=1)
    assert a.history == b.history and np.isfinite(a.history[0]["train_loss"])
    whole = train(model, cfg)
    assert whole.history != a.history  # three shards of fixed noise are other draws than one
    with pytest.raises(ValueError, match="shard_clips must be a positive int"):
        TrainingClips(files, cfg, shard_clips=0)
