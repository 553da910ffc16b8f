"""Noise presets: the committed fit still gives SmoothNet's published input errors within 5 %, every way in."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from processing import noise, noise_presets
from processing.datasets import load
from processing.stimuli import parse_config
from processing.stimuli.config import ConfigError

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "stimuli" / "small.yaml"
# SmoothNet README, '3D Keypoint Results', input MPJPE / Accel: typed here from the README, not from the code.
PUBLISHED = {"3dpw-spin": (87.58, 30.84), "h36m-fcn": (54.55, 19.17), "aistpp-spin": (107.17, 33.19)}


@pytest.fixture(scope="module")
def doc():
    return json.loads(noise_presets.PRESETS_FILE.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def clips(doc):
    return noise_presets._clips(doc["tile_seconds"])


def test_presets_file_names_its_sources(doc):
    assert set(doc["presets"]) == set(PUBLISHED)
    for name, (mpjpe, accel) in PUBLISHED.items():
        entry = doc["presets"][name]
        assert entry["target"] == {"mpjpe_mm": mpjpe, "accel_mm_per_frame2": accel}
        assert "cure-lab/SmoothNet" in entry["source"]["reference"]
        assert f"{mpjpe:.2f}/" in entry["source"]["row"] and f"{accel:.2f}/" in entry["source"]["row"]


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_fitted_noise_matches_the_published_errors(name, doc, clips):
    # Re-measured now, with the current noise code: a change of the noise model that moves the errors fails here
    # until `jitterlab fit-noise` is run again.
    mpjpe, accel = noise_presets.measure(noise_presets.preset_params(name), tuple(doc["seeds"]), clips)
    target_mpjpe, target_accel = PUBLISHED[name]
    assert abs(mpjpe / target_mpjpe - 1) < 0.05, (mpjpe, target_mpjpe)
    assert abs(accel / target_accel - 1) < 0.05, (accel, target_accel)


def test_preset_is_the_same_noise_from_python_config_and_cli():
    clip = load("deepmimic/walk")
    params = noise_presets.preset_params("h36m-fcn")
    by_preset = noise.apply(clip, "final", 4, preset="h36m-fcn")
    np.testing.assert_array_equal(by_preset.rotations, noise.apply(clip, "final", 4, **params).rotations)
    # An explicit parameter overrides the preset's.
    louder = noise.apply(clip, "final", 4, preset="h36m-fcn", distort_sd=2 * params["distort_sd"])
    assert not np.array_equal(louder.rotations, by_preset.rotations)
    # --noise-param preset=h36m-fcn reaches noise.apply as the string it is.
    from jitterlab.commands._smoothing_args import noise_params

    assert noise_params(["preset=h36m-fcn"]) == {"preset": "h36m-fcn"}
    text = SMALL.read_text().replace("noise: {model: final, seed: 3}",
                                     "noise: {model: final, seed: 3, preset: h36m-fcn}")
    plan = parse_config(text.encode(), base_dir=SMALL.parent)
    first = plan.sections[0][1][0]
    assert first.noise_params == params and plan.config.sections[0].sets[0].noise.preset == "h36m-fcn"


def test_unknown_preset_or_model_is_a_clear_error():
    with pytest.raises(ValueError, match=r"unknown noise preset 'coco' \(known: 3dpw-spin, h36m-fcn, aistpp-spin\)"):
        noise.apply(load("deepmimic/walk"), "final", 0, preset="coco")
    with pytest.raises(ValueError, match="fitted for the final model"):
        noise.apply(load("deepmimic/walk"), "initial", 0, preset="3dpw-spin")
    text = SMALL.read_text().replace("noise: {model: final, seed: 3}", "noise: {model: final, seed: 3, preset: coco}")
    with pytest.raises(ConfigError, match=r"s\.yaml: sections\[0\]\.sets\[0\]\.noise: unknown noise preset 'coco'"):
        parse_config(text.encode(), file="s.yaml", base_dir=SMALL.parent)
