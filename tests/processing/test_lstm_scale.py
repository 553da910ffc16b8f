"""The learned run removal (processing/smoothing/lstm/descale.py, scalenet.py, train_scale.py)."""

import numpy as np
import pytest
import torch

import processing
from processing import noise
from processing import rotations as rot
from processing.smoothing.lstm import runtime
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.descale import (
    INPUTS,
    LEVEL_GAIN,
    apply_logscale,
    bound_logscale,
    scale_input,
)
from processing.smoothing.lstm.destep import destep
from processing.training import checkpoint
from processing.training.config import TrainConfig
from processing.training.epochs import start_from
from processing.training.infer import denoise
from processing.training.model import build_model
from processing.training.presets import scale_model, scale_train
from processing.training.scale_targets import true_logscale
from processing.training.train import train

POST = {"method": "butterworth", "params": {"cutoff": 6.0}}


def _angle(a, b):
    return 2 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0, 1))


def test_dividing_out_the_true_factor_undoes_the_distortion():
    clean = processing.load("deepmimic/punch")
    scaled = noise.apply(clean, "final", seed=3, jitter_mean=0.0, jitter_sd=0.0)
    target, weight = true_logscale(clean, scaled)
    assert 0.2 < np.mean(np.abs(target[:, 1:]) > 1e-6) < 0.7  # runs cover about 43 % of frames (p 0.03 / 0.96)
    undone = apply_logscale(scaled, scale_input(scaled, {"outlier": 0.0}), target)
    scored = weight[:, 1:] > 0  # the root's frame is the noisy clip's heading here, not the clean one's
    angle = _angle(undone.rotations[:, 1:], clean.rotations[:, 1:])
    assert scored.mean() > 0.5 and angle[scored].max() < 1e-6
    assert _angle(scaled.rotations[:, 1:], clean.rotations[:, 1:])[scored].max() > 0.1


def test_target_weight_is_zero_on_held_and_corrupted_frames():
    clean = processing.load("deepmimic/walk")
    noisy, lost = noise.apply_with_mask(clean, "dropout", seed=1, dropout_p=0.1)
    scaled = noise.apply(clean, "dropout", seed=1, dropout_p=0.1, jitter_mean=0.0, jitter_sd=0.0)
    _, weight = true_logscale(clean, scaled, lost)
    assert lost.any() and not weight[lost].any()
    corrupted = noise.apply(clean, "initial", seed=2, jitter_mean=0.0, jitter_sd=0.0)
    target, weight = true_logscale(clean, corrupted)
    off = _angle(corrupted.rotations, clean.rotations) > 1e-3
    assert off.any() and not weight[off].any() and np.abs(target[weight > 0]).max() < 1e-9


def _tiny() -> ModelConfig:
    return ModelConfig.from_dict({**scale_model().to_dict(), "hidden_size": 8, "num_layers": 2, "seq_len": 32})


@pytest.mark.parametrize("levels", ["run model", "pairs"])
def test_untrained_scale_network_is_its_level_channel_divided_out_and_its_filter(levels):
    """Untrained, the network outputs its level channel: the default's run model (posterior mean log-factor),
    or with ``run_model`` None the hand-made run removal, which is ``destep`` itself."""
    model = _tiny() if levels == "run model" else ModelConfig.from_dict({**_tiny().to_dict(), "run_model": None})
    net = build_model(model, 15).eval()
    noisy = noise.apply(processing.load("deepmimic/kick"), "final", seed=4)
    by_net = denoise(net, model, noisy)
    if levels == "pairs":
        by_hand = destep(noisy, model.destep)
    else:
        inp = scale_input(noisy, model.destep, model.run_model)
        assert np.abs(inp.levels).max() > 0.1  # the run model found runs
        by_hand = apply_logscale(noisy, inp, inp.levels)
    for f in model.filters:  # the default's: the GCV spline (processing.training.presets.GCV_FILTERS)
        by_hand = processing.smooth(by_hand, f["method"], **f["params"])
    assert _angle(by_net, by_hand.rotations).max() < 1e-5
    assert net(torch.zeros(1, 32, 15 * INPUTS)).shape == (1, 32, 15)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    cfg = scale_train().replace(train_clips=["deepmimic/walk"], validation_clips=["deepmimic/kick"], epochs=1,
                                  noise_copies=2, validation_copies=1, stride=16, seed=1)
    result = train(_tiny(), cfg, post_filter=POST)
    with torch.no_grad():  # a network that changes the pose, whatever the one epoch learned
        for p in result.net.head.parameters():
            p.copy_(0.05 * torch.randn(p.shape, generator=torch.Generator().manual_seed(0)))
    return result, checkpoint.save(tmp_path_factory.mktemp("scale") / "tiny.pt", result, post_filter=POST)


def test_training_records_the_untrained_network_as_a_candidate(trained):
    result, _ = trained
    assert result.metrics["best_criterion"] <= result.metrics["initial_criterion"]
    assert np.isfinite(result.history[0]["train_loss"]) and result.history[0]["train_loss"] > 0


def test_training_starts_from_a_checkpoints_weights_and_refuses_another_network(trained):
    result, path = trained
    model, cfg = _tiny(), scale_train().replace(init=str(path))
    net = build_model(model, 15)
    start_from(net, model, cfg)
    for name, value in result.net.state_dict().items():
        assert torch.equal(net.state_dict()[name], value), name
    # Training from those weights at a negligible rate keeps them (epoch 0, the start, is a candidate too).
    again = train(model, cfg.replace(epochs=1, lr=1e-7, train_clips=["deepmimic/walk"],
                                     validation_clips=["deepmimic/kick"], noise_copies=1, validation_copies=1,
                                     stride=16, seed=1), post_filter=POST)
    for name, value in result.net.state_dict().items():
        torch.testing.assert_close(again.net.state_dict()[name], value, atol=1e-4, rtol=0)
    wider = ModelConfig.from_dict({**model.to_dict(), "hidden_size": 12})
    with pytest.raises(ValueError, match=r"init .*tiny\.pt: its weights do not fit"):
        start_from(build_model(wider, 15), wider, cfg)
    geometry = ModelConfig.from_dict({**model.to_dict(), "joints": "geometry"})
    with pytest.raises(ValueError, match="joints='embedding'"):
        start_from(build_model(geometry, 15), geometry, cfg)
    with pytest.raises(FileNotFoundError, match=r"init .*missing\.pt: no such checkpoint file"):
        start_from(build_model(model, 15), model, cfg.replace(init=str(path.with_name("missing.pt"))))
    with pytest.raises(ValueError, match="init must be a checkpoint path ending in .pt"):
        TrainConfig(init="model.onnx")


def test_scale_onnx_equals_torch_and_the_method_runs_it(trained):
    result, path = trained
    noisy = noise.apply(processing.load("deepmimic/spinkick"), "final", seed=2)
    by_torch = denoise(result.net, result.model, noisy)
    by_onnx = runtime.denoise(runtime.load(path.with_suffix(".onnx")), noisy)
    assert _angle(by_torch, rot.unroll(noisy.rotations, axis=0)).max() > 1e-2
    np.testing.assert_allclose(by_onnx, by_torch, atol=1e-5)
    out = processing.smooth(noisy, "lstm", checkpoint=str(path))
    expected = processing.smooth(noisy.replace(rotations=by_onnx), "butterworth", cutoff=6.0)
    np.testing.assert_allclose(out.rotations, expected.rotations, atol=1e-9)


def test_scale_network_drops_small_corrections_at_inference_only():
    from processing.training.scalenet import ScaleNet

    net = ScaleNet(4, 8, 2, min_correction=0.2)
    x = torch.randn(2, 16, 4 * INPUTS)
    level = x.reshape(2, 16, 4, INPUTS)[..., -1] / LEVEL_GAIN  # the hand-made log-factor channel
    for size, kept in ((0.1, False), (0.3, True)):
        with torch.no_grad():
            net.head.bias.fill_(float(np.arctanh(size)))
        net.eval()
        np.testing.assert_allclose(net(x).detach(), level + (size if kept else 0.0), atol=1e-6)
        net.train()
        np.testing.assert_allclose(net(x).detach(), level + size, atol=1e-6)


def test_bound_logscale_clips_the_correction_not_the_hand_made_estimate():
    levels = np.array([[0.0, 1.5, -2.0, 0.5]])
    wild = np.array([[9.0, 9.0, 9.0, -9.0]])
    low, high = -1.2040, 1.0035  # the exact targets' range, measured (descale.TARGET_RANGE)
    np.testing.assert_array_equal(bound_logscale(wild, levels), [[high, 1.5, high, low]])
    np.testing.assert_array_equal(bound_logscale(-wild, levels), [[low, low, -2.0, high]])
    inside = np.array([[0.3, 1.2, -1.9, -0.7]])
    np.testing.assert_array_equal(bound_logscale(inside, levels), inside)
    with pytest.raises(ValueError, match="bounds"):
        bound_logscale(inside, levels, (0.5, 1.0))
    with pytest.raises(ValueError, match="logscale and levels"):
        bound_logscale(inside[0], levels)


@pytest.mark.parametrize("wild", [50.0, -50.0])
def test_a_wild_network_output_cannot_push_the_factor_past_the_bound(wild):
    """Whatever the network says, each moving joint's rotation vector is divided by at most exp(1.0035) and
    multiplied by at most exp(1.2040) beyond what the hand-made estimate does."""
    from processing.smoothing.lstm.pipeline import denoise_with

    model = ModelConfig.from_dict({**_tiny().to_dict(), "filters": []})
    noisy = noise.apply(processing.load("deepmimic/walk").tile(5.0), "final", seed=2)
    out = denoise_with(lambda w: np.full(w.shape[:2] + (15,), wild, np.float32), model, noisy)
    inp = scale_input(noisy, model.destep, model.run_model)
    moving = np.flatnonzero(~np.asarray(noisy.skeleton.fixed))[1:]  # the root: test_lstm_root_fade.py
    r_in = np.linalg.norm(inp.rotvecs[:, moving], axis=-1)
    r_out = np.linalg.norm(rot.quat_to_rotvec(out[:, moving]), axis=-1)
    levels = inp.levels[:, moving]
    expected = np.maximum(1.0035, levels) if wild > 0 else np.minimum(-1.2040, levels)
    ok = (r_in > 1e-3) & (r_in * np.exp(-expected) < 3.0)  # away from 0 and from pi (where the length folds)
    assert ok.mean() > 0.5
    factor = np.log(r_in[ok] / r_out[ok])  # the log-factor divided out, measured on the result
    np.testing.assert_allclose(factor, expected[ok], atol=1e-6)
