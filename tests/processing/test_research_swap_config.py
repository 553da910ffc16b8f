"""research/swap_config.py: a checkpoint's weights under another model config."""

import json

import numpy as np
import torch

import processing
from processing import noise, resources
from processing.smoothing.lstm import runtime
from research.swap_config import main


def test_the_weights_stay_and_the_new_config_runs_in_both_files(tmp_path, capsys):
    src = resources.packaged("any_lstm.pt")
    out = tmp_path / "swapped.pt"
    changes = {"min_correction": 0.3, "filters": [{"method": "gaussian", "params": {"sigma": 1.0}}]}
    assert main([str(src), str(out), "--model", json.dumps(changes), "--post-filter", "null"]) == 0
    before, after = torch.load(src, weights_only=True), torch.load(out, weights_only=True)
    assert before["weights"].keys() == after["weights"].keys()
    assert all(torch.equal(before["weights"][k], after["weights"][k]) for k in before["weights"])
    assert after["model"]["min_correction"] == 0.3 and after["post_filter"] is None
    assert after["train"] == before["train"] and after["metrics"] == before["metrics"]
    onnx = runtime.load(out.with_suffix(".onnx"))
    assert onnx.model.filters == changes["filters"] and onnx.post_filter is None
    noisy = noise.apply(processing.load("deepmimic/kick"), "final", seed=1)
    by_onnx = processing.smooth(noisy, "lstm", checkpoint=str(out.with_suffix(".onnx")))
    by_torch = processing.smooth(noisy, "lstm", checkpoint=str(out))
    np.testing.assert_allclose(by_onnx.rotations, by_torch.rotations, atol=1e-5)


def test_bad_arguments_are_refused_with_the_reason(tmp_path, capsys):
    src = resources.packaged("any_lstm.pt")
    assert main([str(src), str(tmp_path / "a.pt"), "--model", "{not json"]) == 2
    assert "must be JSON" in capsys.readouterr().err
    assert main([str(src), str(tmp_path / "a.pt"), "--model", '{"run_model": {"p_on": 2}}']) == 2
    assert "run_model.p_on must be a probability" in capsys.readouterr().err
    assert main([str(src), str(src)]) == 2
    assert "OUT must be a new .pt path" in capsys.readouterr().err
    assert not (tmp_path / "a.pt").exists()
