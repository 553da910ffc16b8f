"""Noise presets: SmoothNet's published input errors, met on the DeepMimic, SMPL and Bandai Namco skeletons alike."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import processing
from processing import noise, noise_presets, rotations
from processing.datasets import embedded_clips, load
from processing.evaluation.cases import prepare_clip
from processing.noise_model import NoiseParams, final_terms
from processing.stimuli import parse_config
from processing.stimuli.config import ConfigError
from research.fit_noise import measure
from tests.processing.bandai_layout import write_bvh

REPO = Path(__file__).resolve().parents[2]
# The licensed BEDLAM file, outside the repository (tests/conftest.py's fixture; importing conftest again as
# tests.conftest would run it twice, patching the Flask test client twice).
BEDLAM_FIXTURE = REPO.parent / "shared" / "fixtures" / "bedlam_smplx_animation.npz"
SMALL = REPO / "tests" / "stimuli" / "small.yaml"
# SmoothNet README, '3D Keypoint Results', input MPJPE / Accel: typed here from the README, not from the code.
PUBLISHED = {"3dpw-spin": (87.58, 30.84), "h36m-fcn": (54.55, 19.17), "aistpp-spin": (107.17, 33.19)}
# Seeds results use (the calibration's own lie above 2**63). One seed's MPJPE varies by about a third (runs of
# distortion), so the figure pools 15 clips x 32 seeds: about 1.6 % spread, well inside the 5 % asked.
SEEDS = tuple(range(32))


def pooled_error(clips, seeds=SEEDS, **params) -> tuple[float, float]:
    """Root-relative MPJPE and Accel of the final noise, pooled frame by frame over clips and seeds."""
    return measure(list(clips), tuple(seeds), **params)


@pytest.fixture(scope="module")
def deepmimic():
    return [prepare_clip(c) for c in embedded_clips()]  # looping clips tiled to 5 s, as evaluate does


@pytest.fixture(scope="module")
def smpl(deepmimic):
    from processing.training.smpl_data import retarget

    return [retarget(m) for m in deepmimic] + ([processing.load(str(BEDLAM_FIXTURE))] if BEDLAM_FIXTURE.is_file()
                                               else [])


@pytest.fixture(scope="module")
def bandai(deepmimic, tmp_path_factory):
    folder = tmp_path_factory.mktemp("bandai")
    return [processing.load(str(write_bvh(folder / f"{m.clip.split('/')[-1]}.bvh", m))) for m in deepmimic]


def test_presets_file_names_its_sources():
    doc = json.loads(noise_presets.PRESETS_FILE.read_text(encoding="utf-8"))
    assert set(doc["presets"]) == set(PUBLISHED)
    for name, (mpjpe, accel) in PUBLISHED.items():
        entry = doc["presets"][name]
        assert entry["target"] == {"mpjpe_mm": mpjpe, "accel_mm_per_frame2": accel}
        assert noise_presets.target(name) == (mpjpe, accel)
        assert "cure-lab/SmoothNet" in entry["source"]["reference"]
        assert f"{mpjpe:.2f}/" in entry["source"]["row"] and f"{accel:.2f}/" in entry["source"]["row"]


def test_the_bandai_namco_file_is_read_in_its_layout(bandai):
    m = bandai[0]
    assert m.skeleton.n_joints == 21 and m.skeleton.joint_names[0] == "Hips"
    assert m.metadata["bvh"]["reference_root"] == ["joint_Root"] and m.metadata["bvh"]["units"] == "cm"
    # Every bone lies along +-x at rest: the hips carry the body's upright pose, about 90 degrees, in every frame.
    hips = np.degrees(np.linalg.norm(rotations.quat_to_rotvec(m.rotations[:, 0]), axis=-1))
    assert hips.min() > 45


def test_one_set_of_strengths_does_not_hold_across_skeletons(deepmimic, bandai):
    # The problem presets solve: the strengths fitted on DeepMimic clips pooled give this skeleton far more error.
    start = json.loads(noise_presets.PRESETS_FILE.read_text(encoding="utf-8"))["presets"]["3dpw-spin"]["start"]
    fixed = {"jitter_mean": start["jitter_mean"], "jitter_sd": start["jitter_mean"], "distort_sd": start["distort_sd"]}
    on_deepmimic = pooled_error(deepmimic, SEEDS[:4], **fixed)[0]
    on_bandai = pooled_error(bandai, SEEDS[:4], **fixed)[0]
    assert on_bandai > 1.3 * on_deepmimic, (on_bandai, on_deepmimic)


@pytest.mark.parametrize("skeleton", ["deepmimic", "smpl", "bandai"])
def test_3dpw_spin_gives_the_published_mpjpe_on_every_skeleton(skeleton, request):
    clips = request.getfixturevalue(skeleton)
    mpjpe, accel = pooled_error(clips, preset="3dpw-spin")
    target_mpjpe, target_accel = PUBLISHED["3dpw-spin"]
    assert abs(mpjpe / target_mpjpe - 1) < 0.05, (skeleton, mpjpe, target_mpjpe)
    # Accel is met where a clip allows it (a fast clip's distortion alone exceeds it): within 15 % pooled.
    assert abs(accel / target_accel - 1) < 0.15, (skeleton, accel, target_accel)


def test_every_preset_meets_its_expected_mpjpe_on_the_bandai_namco_skeleton(bandai):
    # The expectation itself, on fresh seeds, with the model's distribution per frame but independent frames (the
    # estimator the calibration solves with; its spread is a twentieth of one seed's): each clip within 5 %.
    from scipy.stats import norm

    for name in ("h36m-fcn", "aistpp-spin"):
        for clip in bandai[::3]:
            p = noise_presets.preset_params(name, "final", clip)
            terms = final_terms(clip, tuple(range(7_000, 7_000 + 2000 // clip.n_frames + 8)), NoiseParams(), runs=False)
            z = norm.ppf((np.arange(len(terms.z)) + 0.5) / len(terms.z))
            mpjpe = noise_presets.expected_error(terms, p["jitter_mean"], p["distort_sd"], z)[0]
            assert abs(mpjpe / PUBLISHED[name][0] - 1) < 0.05, (name, clip.clip, mpjpe)


def test_calibration_is_reproducible_to_the_byte_and_never_uses_the_results_seeds(bandai):
    clip = bandai[3]
    first = noise_presets.preset_params("3dpw-spin", "final", clip)
    noise_presets._CACHE.clear()
    again = noise_presets.preset_params("3dpw-spin", "final", clip)
    assert json.dumps(first) == json.dumps(again)
    assert min(noise_presets.calibration_seeds(clip)) >= 2**63
    assert noise_presets.calibration_seeds(clip) != noise_presets.calibration_seeds(bandai[4])
    noisy = [noise.apply(clip, "final", 5, preset="3dpw-spin").rotations for _ in range(2)]
    assert noisy[0].tobytes() == noisy[1].tobytes()


def test_the_calibration_draws_are_the_models_draws():
    clip = load("deepmimic/walk")
    terms = final_terms(clip, (3, 11), NoiseParams())
    positions = terms.positions(np.abs(0.004 * (1 + terms.z)), 0.8)
    for k, seed in enumerate((3, 11)):
        expected = noise.apply(clip, "final", seed, jitter_mean=0.004, jitter_sd=0.004, distort_sd=0.8).positions()
        np.testing.assert_allclose(positions[k], expected, atol=1e-12)


def test_preset_is_the_same_noise_from_python_config_and_cli():
    clip = load("deepmimic/walk")
    params = noise_presets.preset_params("h36m-fcn", "final", clip)
    by_preset = noise.apply(clip, "final", 4, preset="h36m-fcn")
    np.testing.assert_array_equal(by_preset.rotations, noise.apply(clip, "final", 4, **params).rotations)
    # An explicit parameter overrides the preset's.
    louder = noise.apply(clip, "final", 4, preset="h36m-fcn", distort_sd=2 * params["distort_sd"])
    assert not np.array_equal(louder.rotations, by_preset.rotations)
    from jitterlab.commands._smoothing_args import noise_params

    assert noise_params(["preset=h36m-fcn"]) == {"preset": "h36m-fcn"}
    # In a config the preset is calibrated on the set's frames and written out as numbers.
    text = SMALL.read_text().replace("noise: {model: final, seed: 3}",
                                     "noise: {model: final, seed: 3, preset: h36m-fcn}")
    plan = parse_config(text.encode(), base_dir=SMALL.parent)
    first = plan.sections[0][1][0]
    assert plan.config.sections[0].sets[0].noise.preset == "h36m-fcn"
    assert set(first.noise_params) == {"jitter_mean", "jitter_sd", "distort_sd"}
    assert all(isinstance(v, float) for v in first.noise_params.values())


def test_unknown_preset_or_model_is_a_clear_error():
    with pytest.raises(ValueError, match=r"unknown noise preset 'coco' \(known: 3dpw-spin, aistpp-spin, h36m-fcn\)"):
        noise.apply(load("deepmimic/walk"), "final", 0, preset="coco")
    with pytest.raises(ValueError, match="calibrated for the final model"):
        noise.apply(load("deepmimic/walk"), "initial", 0, preset="3dpw-spin")
    text = SMALL.read_text().replace("noise: {model: final, seed: 3}", "noise: {model: final, seed: 3, preset: coco}")
    with pytest.raises(ConfigError, match=r"s\.yaml: sections\[0\]\.sets\[0\]\.noise: .*unknown noise preset 'coco'"):
        parse_config(text.encode(), file="s.yaml", base_dir=SMALL.parent)


def _processing_imports(path: Path) -> set[str]:
    """The processing modules a file imports, at its top or inside a function (``from processing import x`` is
    ``processing.x``)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out |= {f"{node.module}.{a.name}" if node.module == "processing" else node.module for a in node.names}
    return {m for m in out if m.split(".")[0] in ("processing", "jitterlab", "research")}


def test_the_presets_import_neither_the_noise_entry_nor_the_evaluation():
    # The circle noise -> noise_presets -> evaluation.cases -> noise is gone: the layers are one way.
    assert _processing_imports(REPO / "processing" / "noise_presets.py") <= {
        "processing.metrics", "processing.motion", "processing.noise_model", "processing.resources"}
    assert _processing_imports(REPO / "processing" / "noise_model.py") <= {"processing.rotations", "processing.motion"}


@pytest.mark.parametrize("module", ["processing.noise_presets", "processing.noise", "processing.evaluation.cases",
                                    "research.fit_noise"])
def test_noise_modules_import_alone(module):
    subprocess.run([sys.executable, "-c", f"import {module}"], cwd=REPO, check=True)
