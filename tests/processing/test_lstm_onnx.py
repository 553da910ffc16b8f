"""Torch-free inference: the exported ONNX network gives the torch network's output; processing runs without torch.

Also the parts of the default smoother that the ONNX path shares: hemisphere-aligned rotation vectors, the
heading frame, and the SMPL training motions retargeted from the embedded clips.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

import processing
from processing import rotations as rot
from processing.smoothing.lstm import runtime
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.features import encode
from processing.smoothing.lstm.pipeline import denoise_with
from processing.training import checkpoint
from processing.training.config import TrainConfig
from processing.training.data import turned_root
from processing.training.infer import denoise
from processing.training.presets import default_model
from processing.training.train import train

# float32 networks evaluated by two libraries in different operation orders: quaternions agree to this.
TOLERANCE = 1e-5


def _tiny(temporal: str) -> ModelConfig:
    return ModelConfig.from_dict({**default_model().to_dict(), "hidden_size": 8, "num_layers": 2, "seq_len": 32,
                                  "temporal": temporal})


@pytest.fixture(scope="module", params=["lstm", "conv"])
def trained(request, tmp_path_factory):
    model = _tiny(request.param)
    result = train(model, TrainConfig(train_clips=["deepmimic/walk"], validation_clips=["deepmimic/kick"],
                                      epochs=1, stride=16, position_weight=1.0, seed=1,
                                      noise_mix=[{"model": "final"}, {"model": "initial"}]))
    # A trained epoch may not beat the untrained network (which is its filter); scramble the head so that the
    # comparison runs through a network that changes the pose.
    with torch.no_grad():
        for p in result.net.head.parameters():
            p.copy_(0.05 * torch.randn(p.shape, generator=torch.Generator().manual_seed(0)))
    path = checkpoint.save(tmp_path_factory.mktemp("onnx") / "tiny.pt", result,
                           post_filter={"method": "butterworth", "params": {"cutoff": 5.0}})
    return result, path


def test_onnx_output_equals_torch_within_tolerance(trained):
    result, path = trained
    assert path.with_suffix(".onnx").is_file()
    noisy = processing.noise.apply(processing.load("deepmimic/spinkick"), "final", seed=2)
    by_torch = denoise(result.net, result.model, noisy)
    by_onnx = runtime.denoise(runtime.load(path.with_suffix(".onnx")), noisy)
    assert np.abs(by_torch - noisy.rotations).max() > 1e-3  # the network does change the pose
    np.testing.assert_allclose(by_onnx, by_torch, atol=TOLERANCE)


def test_an_onnx_file_of_a_fixed_window_length_runs_in_windows_of_that_length(trained, tmp_path):
    # Exports before round 12 fixed the time axis at the training window; such a file still runs, as it did.
    import onnx

    result, path = trained
    proto = onnx.load(str(path.with_suffix(".onnx")))
    for value in (proto.graph.input[0], proto.graph.output[0]):
        value.type.tensor_type.shape.dim[1].dim_value = result.model.seq_len
    fixed = tmp_path / "fixed.onnx"
    onnx.save(proto, str(fixed))
    old, new = runtime.load(fixed), runtime.load(path.with_suffix(".onnx"))
    assert not old.any_length and new.any_length
    noisy = processing.noise.apply(processing.load("deepmimic/spinkick"), "final", seed=2)
    windowed = denoise_with(lambda w: result.net(torch.from_numpy(w)).detach().numpy(), result.model, noisy,
                            any_length=False)
    np.testing.assert_allclose(runtime.denoise(old, noisy), windowed, atol=TOLERANCE)
    # The new file runs a convolutional network on long windows instead; this one's 32-frame windows already keep
    # 8 frames each side, more than its reach of 7, so both ways give the same poses.
    assert result.model.context in (None, 7) and result.model.seq_len // 4 == 8
    np.testing.assert_allclose(runtime.denoise(new, noisy), windowed, atol=TOLERANCE)
    # Exporting again from the checkpoint beside it gives the dynamic axis back, and the new file's bytes.
    shutil.copy(path, tmp_path / "fixed.pt")
    assert checkpoint.export_again(tmp_path / "fixed.pt") == fixed and runtime.load(fixed).any_length
    assert fixed.read_bytes() == path.with_suffix(".onnx").read_bytes()


def test_method_runs_the_onnx_beside_a_pt_with_its_post_filter(trained):
    result, path = trained
    noisy = processing.noise.apply(processing.load("deepmimic/walk"), "final", seed=0)
    out = processing.smooth(noisy, "lstm", checkpoint=str(path))
    expected = processing.smooth(noisy.replace(rotations=runtime.denoise(runtime.load(path.with_suffix(".onnx")),
                                                                         noisy)), "butterworth", cutoff=5.0)
    np.testing.assert_array_equal(out.rotations, expected.rotations)


def test_processing_smooths_with_torch_unavailable(trained):
    _, path = trained
    code = (
        "import importlib.abc, sys\n"
        "class NoTorch(importlib.abc.MetaPathFinder):\n"  # any `import torch` now raises ImportError
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] == 'torch':\n"
        "            raise ImportError('torch is blocked in this test')\n"
        "sys.meta_path.insert(0, NoTorch())\n"
        "import processing\n"
        "m = processing.noise.apply(processing.load('deepmimic/walk'), 'final', seed=0)\n"
        f"out = processing.smooth(m, 'lstm', checkpoint={str(path.with_suffix('.onnx'))!r})\n"
        "assert out.n_frames == m.n_frames and 'torch' not in sys.modules\n"
        "print('ok')\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]


def test_foreign_onnx_and_missing_files_are_clear_errors(tmp_path):
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not a model")
    with pytest.raises(ValueError, match="bad.onnx: not a readable ONNX model"):
        runtime.load(bad)
    with pytest.raises(FileNotFoundError, match="no such model file"):
        runtime.load(tmp_path / "none.onnx")
    from processing.smoothing.lstm.method import resolve_model

    # a skeleton without a default of its own gets the any-skeleton model, which ships
    assert resolve_model("auto", "other").name == "any_lstm.onnx" and resolve_model("auto", "other").is_file()


def test_heading_frame_makes_the_smoother_turn_with_the_clip(trained):
    result, _ = trained
    noisy = processing.noise.apply(processing.load("deepmimic/walk"), "final", seed=4)
    yaw = rot.rotvec_to_quat(np.array([0.0, 2.0, 0.0]))
    turned = denoise(result.net, result.model, turned_root(noisy, yaw))
    expected = denoise(result.net, result.model, noisy)
    expected[:, 0] = rot.quat_multiply(yaw, expected[:, 0])
    np.testing.assert_allclose(np.abs(np.sum(turned * expected, axis=-1)), 1.0, atol=1e-6)


def test_aligned_rotvec_recovers_after_a_flipped_frame_and_keeps_a_scale_past_pi():
    axis = np.array([0.0, 0.6, 0.8])
    # A joint turning about one axis, one corrupted frame almost orthogonal (as quaternions) to its neighbours:
    # time-unrolling flips the hemisphere after it, for every later frame.
    angles = np.array([0.50, 0.54, 0.58, 0.0, 0.62, 0.66, 0.70])
    q = np.concatenate([np.sin(angles / 2)[:, None] * axis, np.cos(angles / 2)[:, None]], axis=1)
    q[3] = np.concatenate([np.cos(0.30) * axis, [-np.sin(0.30)]])
    q = rot.unroll(q[:, None, :], axis=0)
    assert q[-1, 0, 3] < 0  # the unrolled chain stays on the other hemisphere
    r = angles[:, None] * axis
    unwrapped = encode(q, "rotvec").reshape(7, 3)
    aligned = encode(q, "rotvec_aligned").reshape(7, 3)
    assert np.linalg.norm(unwrapped[-1]) > np.pi  # the previous representation stays past pi
    np.testing.assert_allclose(aligned[[0, 1, 2, 4, 5, 6]], r[[0, 1, 2, 4, 5, 6]], atol=1e-6)
    # A joint at 2.7 rad scaled by 1.3 (a distortion run) is 3.51 rad: continuous, not flipped.
    r = np.stack([2.7 * axis, 2.7 * axis, 3.51 * axis, 3.51 * axis, 2.5 * axis])[:, None, :]
    np.testing.assert_allclose(encode(rot.rotvec_to_quat(r), "rotvec_aligned").reshape(5, 3), r[:, 0], atol=1e-5)


def test_two_onnxruntime_threads_give_the_same_bits_and_a_bad_count_is_named(monkeypatch):
    # The trained any-skeleton network on a 22-joint BVH clip: JITTERLAB_ONNX_THREADS=2 changes the speed only.
    # (Not any_lstm: its correction is zero, so its graph is not run; test_zero_correction.py.)
    from processing.resources import packaged

    walk = Path(__file__).resolve().parents[1] / "data" / "bvh" / "walk.bvh"
    # Looped to 20 s: 22 joint sequences of 600 frames and more in one call, work that onnxruntime splits.
    clip = processing.noise.apply(processing.load(str(walk)).replace(loop=True).tile(20.0), "final", seed=3)
    path = packaged("bandai_lstm.onnx")
    one, two = (runtime.denoise(runtime.load(path, threads=n), clip) for n in (1, 2))
    assert np.array_equal(one, two)
    monkeypatch.setenv(runtime.THREADS_ENV, "2")
    assert runtime.threads_from_env() == 2
    monkeypatch.setenv(runtime.THREADS_ENV, "two")
    with pytest.raises(ValueError, match="JITTERLAB_ONNX_THREADS must be a positive integer, got 'two'"):
        runtime.load(path)
    with pytest.raises(ValueError, match="threads must be a positive integer, got 0"):
        runtime.load(path, threads=0)
