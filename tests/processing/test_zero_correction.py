"""A network whose correction is zero is not run: its output, its first estimate, is computed instead.

Four of the shipped files (the DeepMimic default, the previous DeepMimic default, the any-skeleton model, the
SMPL default) kept the untrained network, whose head is zero (models/README.md). The export records that as
``zero_correction`` and inference computes the output from the windows. The reference is onnxruntime running
the file's own graph: the two must agree bit for bit, so that skipping the graph changes no output.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

import processing
from processing.resources import packaged
from processing.smoothing.lstm import runtime
from processing.smoothing.lstm.pipeline import denoise_with, held_filled
from processing.training import checkpoint
from processing.training.infer import denoise
from processing.training.model import build_model, correction_is_zero
from processing.training.presets import any_model, default_model, scale_model, thesis_model
from processing.training.smpl_data import load_smpl

BVH = Path(__file__).resolve().parents[1] / "data" / "bvh" / "walk.bvh"
SHIPPED = ("deepmimic_prior_lstm", "deepmimic_lstm", "smpl_lstm", "any_lstm", "bandai_lstm")


def _graph_run(model: runtime.OnnxModel):
    """The file's graph through onnxruntime, whatever its metadata says."""
    return lambda windows: model.session.run(None, {"x": np.ascontiguousarray(windows, dtype=np.float32)})[0]


@pytest.mark.parametrize("name", SHIPPED)
def test_the_recorded_flag_is_what_the_shipped_weights_are(name):
    model = runtime.load(packaged(f"{name}.onnx"))
    net = checkpoint.load(packaged(f"{name}.pt")).net
    assert model.zero_correction is correction_is_zero(net)
    # Which files these are is a fact of their training (models/README.md): only bandai_lstm learned a
    # correction.
    assert model.zero_correction is (name != "bandai_lstm")


@pytest.mark.parametrize(("name", "clip"), [("deepmimic_prior_lstm", "deepmimic/spinkick"),
                                            ("deepmimic_lstm", "deepmimic/kick"),
                                            ("any_lstm", "bvh"), ("smpl_lstm", "smpl:deepmimic/kick")])
def test_skipping_the_graph_gives_its_output_bit_for_bit(name, clip):
    # Scale networks (the first three) and a per-joint pose network (smpl_lstm).
    motion = (processing.load(str(BVH)) if clip == "bvh" else load_smpl(clip) if clip.startswith("smpl:")
              else processing.load(clip))
    noisy = processing.noise.apply(motion, "final", seed=4)
    model = runtime.load(packaged(f"{name}.onnx"))
    assert model.zero_correction
    seen: list[np.ndarray] = []

    def graph(windows: np.ndarray) -> np.ndarray:
        out = _graph_run(model)(windows)
        seen.append(np.array_equal(out, model.run(windows)))
        return out

    filled = held_filled(noisy, model.model)
    by_graph = denoise_with(graph, model.model, filled, any_length=model.any_length)
    assert seen and all(seen)  # every batch of windows, compared where the pipeline makes them
    assert np.array_equal(runtime.denoise(model, filled), by_graph)
    assert np.abs(by_graph - noisy.rotations).max() > 1e-3  # the pipeline around the network does smooth


def test_a_network_with_any_weight_in_its_head_is_run():
    torch.manual_seed(0)
    for config, joints in ((scale_model(), 15), (any_model(), 22), (default_model(), 15)):
        net = build_model(config, joints)
        assert correction_is_zero(net)
        with torch.no_grad():
            net.head.bias[0] = 1e-6
        assert not correction_is_zero(net)
    assert not correction_is_zero(torch.nn.Linear(2, 2))
    assert not correction_is_zero(build_model(thesis_model(), 15))  # the thesis's LSTM: no correction head


def test_a_trained_any_skeleton_network_runs_its_graph_and_the_torch_path_the_shortcut(monkeypatch):
    noisy = processing.noise.apply(processing.load(str(BVH)), "final", seed=5)
    trained = runtime.load(packaged("bandai_lstm.onnx"))
    assert not trained.zero_correction
    calls: list[int] = []
    real = trained.session.run
    monkeypatch.setattr(trained.session, "run", lambda *a, **k: calls.append(1) or real(*a, **k), raising=False)
    runtime.denoise(trained, held_filled(noisy, trained.model))
    assert calls
    # The torch network of a zero-correction checkpoint gives the exported file's output exactly (no float32
    # reordering between the libraries is left, as none of them runs the network).
    ckpt = checkpoint.load(packaged("any_lstm.pt"))
    onnx_model = runtime.load(packaged("any_lstm.onnx"))
    assert np.array_equal(denoise(ckpt.net, ckpt.model, held_filled(noisy, ckpt.model)),
                          runtime.denoise(onnx_model, held_filled(noisy, onnx_model.model)))
    # The flagged file never calls its graph; the same file without the flag (as exported before it) does, as
    # it did, and gives the same bits.
    old = dataclasses.replace(onnx_model, meta={k: v for k, v in onnx_model.meta.items() if k != "zero_correction"})
    assert not old.zero_correction
    graph_calls: list[int] = []
    real_graph = onnx_model.session.run  # one session, shared by both models
    monkeypatch.setattr(onnx_model.session, "run", lambda *a, **k: graph_calls.append(1) or real_graph(*a, **k),
                        raising=False)
    filled = held_filled(noisy, onnx_model.model)
    skipped = runtime.denoise(onnx_model, filled)
    assert not graph_calls
    assert np.array_equal(runtime.denoise(old, filled), skipped) and graph_calls
