"""The any-skeleton learned smoother (processing/smoothing/lstm/geometry.py, training/train_any.py): one network
that runs on every skeleton, checked on a BVH skeleton, the DeepMimic humanoid and SMPL."""

from pathlib import Path

import numpy as np
import pytest
import torch

import processing
from processing import metrics, noise, resources
from processing.smoothing.lstm import runtime
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.geometry import GEOMETRY, joint_geometry
from processing.training import checkpoint
from processing.training.export import export_onnx
from processing.training.infer import denoise
from processing.training.model import build_model
from processing.training.presets import any_model, any_train
from processing.training.smpl_data import load_smpl
from processing.training.train import train

BVH = Path(__file__).resolve().parents[1] / "data" / "bvh" / "walk.bvh"
POST = {"method": "butterworth", "params": {"cutoff": 6.0}}


def _tiny(**changes) -> ModelConfig:
    return ModelConfig.from_dict({**any_model().to_dict(), "hidden_size": 8, "num_layers": 2, "seq_len": 32,
                                  **changes})


@pytest.fixture(scope="session")
def any_ckpt(tmp_path_factory) -> Path:
    """A tiny any-skeleton model trained one epoch on DeepMimic and SMPL clips only (no BVH skeleton)."""
    cfg = any_train().replace(train_clips=["deepmimic/walk", "smpl:deepmimic/walk"],
                              validation_clips=["deepmimic/run", "smpl:deepmimic/run"], epochs=1, noise_copies=1,
                              validation_copies=1)
    result = train(_tiny(), cfg, post_filter=POST)
    return checkpoint.save(tmp_path_factory.mktemp("any") / "any.pt", result, post_filter=POST)


def _clips():
    """A BVH clip and two looping clips tiled to 5 s (as `jitterlab evaluate` tiles them)."""
    return {"bvh": processing.load(str(BVH)), "deepmimic": processing.load("deepmimic/walk").tile(5.0),
            "smpl": load_smpl("smpl:deepmimic/walk").tile(5.0)}


def test_a_skeleton_never_trained_on_is_smoothed_not_refused(any_ckpt):
    for name, clean in _clips().items():
        errors = np.zeros((2, 2))  # (noise, smoothed) x (MPJPE, AAE), summed over seeds
        for seed in range(3):
            noisy = noise.apply(clean, "final", seed=seed)
            out = processing.smooth(noisy, "lstm", checkpoint=str(any_ckpt.with_suffix(".onnx")))
            assert out.rotations.shape == noisy.rotations.shape, name
            errors += [[metrics.mpjpe(m, clean), metrics.acceleration_error(m, clean)] for m in (noisy, out)]
        # the BVH skeleton (22 joints, none fixed) was in no training batch; its error still falls
        assert errors[1, 0] < errors[0, 0] and errors[1, 1] < 0.5 * errors[0, 1], (name, errors)


def test_onnx_equals_torch_on_every_skeleton(tmp_path):
    torch.manual_seed(0)
    cfg = _tiny(min_correction=0.0)
    net = build_model(cfg, 1)
    with torch.no_grad():  # a trained-looking head: the untrained one is zero, which would compare nothing
        for p in net.parameters():
            p.add_(0.3 * torch.randn_like(p))
    path = export_onnx(net, cfg.input_width(1), cfg.seq_len, tmp_path / "n.onnx",
                       {"model": cfg.to_dict(), "skeleton": {"name": "any"}, "post_filter": None})
    model = runtime.load(path)
    net.eval()
    for name, clean in _clips().items():
        noisy = noise.apply(clean, "final", seed=1)
        a, b = denoise(net, cfg, noisy), runtime.denoise(model, noisy)
        assert np.abs(a - b).max() < 1e-5, name
        assert np.abs(a - noisy.rotations).max() > 1e-3, name  # the network did something


def test_per_skeleton_models_still_refuse_other_skeletons(any_ckpt):
    noisy = noise.apply(processing.load(str(BVH)), "final", seed=0)
    with pytest.raises(ValueError, match="trained for skeleton"):
        processing.smooth(noisy, "lstm", checkpoint="deepmimic_lstm.onnx")


def test_geometry_does_not_depend_on_units_or_joint_names():
    sk = processing.load(str(BVH)).skeleton
    g = joint_geometry(sk)
    assert g.shape == (sk.n_joints, GEOMETRY)
    scaled = type(sk)(name="other", joint_names=tuple(f"j{i}" for i in range(sk.n_joints)), parents=sk.parents,
                      offsets=np.asarray(sk.offsets) * 2.54, fixed=sk.fixed, forward=sk.forward,
                      lateral=sk.lateral, ground_clearance=sk.ground_clearance)
    np.testing.assert_allclose(joint_geometry(scaled), g, atol=1e-6)


def test_geometry_of_a_chain_by_hand():
    """Root -> a (bone 1) -> b (bone 2), and root -> c (bone 3): size = 3 + 3 (the two chains from the root)."""
    from processing.skeletons import Skeleton

    sk = Skeleton(name="chain", joint_names=("r", "a", "b", "c"), parents=np.array([-1, 0, 1, 0]),
                  offsets=np.array([[0, 0, 0], [0, 1, 0], [0, 2, 0], [0, -3, 0]], float), fixed=(False,) * 4,
                  forward=2, lateral=0, ground_clearance=0.0)
    g = joint_geometry(sk)
    np.testing.assert_allclose(g[:, 0], 3.0 * np.array([3, 2, 0, 0]) / 6)  # reach / size, gain 3
    np.testing.assert_allclose(g[:, 1], 3.0 * np.array([0, 1, 3, 3]) / 6)  # path from the root / size
    np.testing.assert_allclose(g[:, 3], np.array([2, 1, 0, 0]) / 3)  # children, capped at 3
    np.testing.assert_allclose(g[:, 4], 2.0 * np.array([3, 1, 0, 0]) / 4)  # moving joints under it / J
    np.testing.assert_allclose(g[:, 5], [1, 0, 0, 0])


def test_targets_take_a_bvh_folder_raw_and_more_models(any_ckpt, capsys):
    from research.targets import main

    onnx = str(any_ckpt.with_suffix(".onnx"))
    code = main(["--seeds", "2", "--sets", "--clips", str(BVH.parent), "--tile", "raw", "--conditions", "final",
                 "--checkpoint", onnx, "--also", f"again={onnx}"])
    assert code == 0
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines() if line.startswith("| clips bvh")]
    assert [r[1:4] for r in rows] == [["raw", "final", "learned"], ["raw", "final", "again"]]
    assert rows[0][4:] == rows[1][4:]  # the same model on the same cases: the same figures and intervals


def test_auto_picks_the_model_trained_on_a_files_joints_and_the_any_skeleton_model_elsewhere(tmp_path):
    from processing.smoothing.lstm.method import resolve_model
    from tests.processing.bandai_layout import write_bvh

    # a file in the Bandai Namco dataset's layout (joint names and hierarchy of its files): the model trained on
    # dataset-2; the test's own BVH skeleton (other joints): the any-skeleton model
    bandai = processing.load(str(write_bvh(tmp_path / "b.bvh", processing.load("deepmimic/walk").tile(5.0))))
    other = processing.load(str(BVH))
    assert resolve_model("auto", bandai.skeleton).name == "bandai_lstm.onnx"
    assert resolve_model("auto", other.skeleton).name == "any_lstm.onnx"
    noisy = noise.apply(bandai, "final", seed=0)
    auto = processing.smooth(noisy, "lstm")
    np.testing.assert_array_equal(auto.rotations, processing.smooth(noisy, "lstm", checkpoint="bandai_lstm.onnx")
                                  .rotations)
    # the file auto picks there is the one trained on dataset-2's files, which the any-skeleton file is not
    trained = runtime.load_cached(resources.packaged("bandai_lstm.onnx")).meta["split"]["train"]
    assert sum("dataset-2_" in name for name in trained) > 2000
