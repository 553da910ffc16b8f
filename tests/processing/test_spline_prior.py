"""``spline_prior`` (processing/smoothing/prior.py): its ONNX network computes what torch's convolutions do, an
untrained one is the GCV spline, fixed channels stay the spline's, and a wrong file is a clear error."""

import argparse

import numpy as np
import pytest
import torch

import processing
from processing import resources, smooth
from processing.evaluation.cases import make_cases
from processing.evaluation.conditions import conditions
from processing.smoothing import smooth_channels
from processing.smoothing.gcv import gcv_spline
from research.residual_prior import Residual, corrected, export


def _exported(net: Residual, tmp_path, name: str) -> str:
    pt, out = tmp_path / f"{name}.pt", tmp_path / f"{name}.onnx"
    torch.save({"width": net.out.in_channels, "state": net.state_dict(), "args": {}}, pt)
    export(argparse.Namespace(model=pt, out=out, licence="test"))
    return str(out)


def _channels(seed: int) -> np.ndarray:
    """(150, 8): two joints' channels, each with w > 0 on the first frame (the sign the filter keeps)."""
    rng = np.random.default_rng(seed)
    y = np.cumsum(rng.normal(size=(150, 8)), axis=0) * 0.02 + rng.normal(scale=0.01, size=(150, 8))
    y[:, [3, 7]] += 1.0 - y[0, [3, 7]]
    y[:, 2] = 0.25  # a fixed joint's channel
    return y


def test_onnx_network_is_torchs_and_moves_only_moving_channels(tmp_path):
    torch.manual_seed(0)
    net = Residual(8)
    torch.nn.init.normal_(net.out.weight, std=0.2)
    path = _exported(net, tmp_path, "random")
    y = _channels(1)
    got = smooth_channels(y, "spline_prior", fps=30, weights=path, gamma=2.0)
    # The reference: torch's Conv1d with replicated padding on the same features (research.residual_prior).
    spline = gcv_spline(y, 30, gamma=2.0)
    np.testing.assert_allclose(got, corrected(net, y, spline), atol=1e-6)
    assert np.abs(got - spline)[:, [0, 1, 3, 4, 5, 6, 7]].max(axis=0).min() > 0
    np.testing.assert_array_equal(got[:, 2], spline[:, 2])


def test_the_sign_of_a_quaternion_does_not_change_the_rotations():
    # q and -q are the same rotation: flipping one joint's sign flips that joint's output and nothing else.
    m = processing.load("deepmimic/kick")
    flipped = m.rotations.copy()
    flipped[:, 1:4] *= -1.0
    a = smooth(m, "spline_prior").rotations
    b = smooth(m.replace(rotations=flipped), "spline_prior").rotations
    np.testing.assert_allclose(np.abs(np.sum(a * b, axis=-1)), 1.0, atol=1e-12)
    assert np.abs(a - smooth(m, "spline_gcv", gamma=2.0).rotations).max() > 1e-4


def test_untrained_network_is_the_gcv_spline(tmp_path):
    path = _exported(Residual(8), tmp_path, "zero")  # its output layer starts at zero
    y = _channels(2)
    np.testing.assert_allclose(smooth_channels(y, "spline_prior", fps=30, weights=path, gamma=1.4),
                               smooth_channels(y, "spline_gcv", fps=30, gamma=1.4), atol=1e-12)


def test_default_is_the_mit_pipeline_then_the_prior(tmp_path):
    # smooth(m, "lstm") on the DeepMimic humanoid: deepmimic_lstm's pipeline (the MIT-data model) without its
    # GCV spline, then spline_prior with the packaged network, as the models README describes it.
    from processing.training import checkpoint
    from research.aae_budget import without_spline

    default = checkpoint.load(resources.packaged("deepmimic_prior_lstm.pt")).model
    plain = checkpoint.load(resources.packaged("deepmimic_lstm.pt")).model
    assert [f["method"] for f in default.filters] == ["spline_prior"]
    assert {**default.to_dict(), "filters": plain.filters} == plain.to_dict()
    filters = default.filters
    no_filter, gamma = without_spline(resources.packaged("deepmimic_lstm.pt"), tmp_path)
    model, params = conditions()["final"]
    case = make_cases(["deepmimic/punch"], model, [0], noise_params=params, tile_seconds=0.0)[0]
    seen = smooth(case.noisy, "lstm", checkpoint=no_filter)
    want = smooth(seen, "spline_prior", gamma=gamma, weights=filters[0]["params"]["weights"])
    got = smooth(case.noisy, "lstm")
    np.testing.assert_allclose(got.rotations, want.rotations, atol=1e-12)
    plain_out = smooth(case.noisy, "lstm", checkpoint="deepmimic_lstm.onnx").rotations
    np.testing.assert_allclose(plain_out, smooth(seen, "spline_gcv", gamma=gamma).rotations, atol=1e-12)
    assert np.abs(got.rotations - plain_out).max() > 1e-4


@pytest.mark.parametrize(("weights", "message"), [
    ("no_such_prior.onnx", "no such spline_prior network file"),
    ("deepmimic_lstm.onnx", "not a spline_prior network"),
])
def test_a_wrong_network_file_is_an_error_naming_it(weights, message):
    with pytest.raises((ValueError, FileNotFoundError), match=message):
        smooth_channels(_channels(3), "spline_prior", fps=30, weights=weights)
