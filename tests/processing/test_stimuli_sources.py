"""Variants from files (a method's output computed elsewhere) and real noisy input, built into bundles."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

import processing
from processing.stimuli import build_bundle, load_config
from processing.stimuli.config import ConfigError
from processing.stimuli.readback import read_glb
from processing.stimuli.sources import resample

REPO = Path(__file__).resolve().parents[2]
WALK_BVH = REPO / "tests" / "data" / "bvh" / "walk.bvh"

HEAD = """survey_id: files
title: "Files"
seed: 99
texts: {welcome: W, consent: C, instructions: I, completion: D}
completion: {code: FILES123}
priority_rule: none
"""


def _config(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "survey.yaml"
    path.write_text(HEAD + body)
    return path


def _glb_positions(out: Path, key: dict, set_id: str, variant: str, skeleton) -> np.ndarray:
    sid = next(k for k, v in key["stimuli"].items() if v["set_id"] == set_id and v["variant"] == variant)
    glb = read_glb(out / "stimuli" / f"{sid}.glb")
    return processing.forward_kinematics(skeleton, glb.rotations.astype(float), glb.translation.astype(float))


@pytest.fixture(scope="module")
def walk():
    return processing.load("deepmimic/walk")


def test_a_precomputed_variant_is_shown_and_measured_like_any_other(tmp_path, walk):
    # "computed elsewhere": a Gaussian smoothing of the clean clip, over the whole clip, saved as a file
    processing.smooth(walk, "gaussian", sigma=4.0).save(tmp_path / "whole.npz")
    walk.slice(5, 25).save(tmp_path / "part.npz")  # exactly the set's frames of the truth itself
    walk.save(tmp_path / "long.npz")
    cfg = _config(tmp_path, """variants:
  - ground_truth
  - noisy
  - {name: elsewhere, source: whole.npz}
  - {name: truth_copy, source: part.npz}
  - {name: picked, source: long.npz, frames: [5, 25]}
sections:
  - id: s
    title: S
    criterion: "Rank."
    sets: [{clip: deepmimic/walk, frames: [5, 25], noise: {seed: 1}, priority: mpjpe}]
""")
    out = tmp_path / "b"
    build_bundle(load_config(cfg), out, cache=False)
    key = json.loads((out / "key.json").read_text())
    by_variant = {v["variant"]: v for v in key["stimuli"].values()}
    assert by_variant["elsewhere"]["method"] == "precomputed"
    assert by_variant["elsewhere"]["params"] == {"file": "whole.npz", "frames": [5, 25]}  # the set's cut of it
    assert len(by_variant["elsewhere"]["source_sha256"]) == 64
    for copy in ("truth_copy", "picked"):  # the truth's own frames: no error at all
        assert by_variant[copy]["metrics"] == {"mpjpe_mm": 0.0, "accel_mm_per_frame2": 0.0}
    truth = _glb_positions(out, key, "s-1", "ground_truth", walk.skeleton)
    shown = _glb_positions(out, key, "s-1", "elsewhere", walk.skeleton)
    assert processing.metrics.mpjpe(shown, truth) == pytest.approx(by_variant["elsewhere"]["metrics"]["mpjpe_mm"],
                                                                   abs=1e-3)
    assert by_variant["elsewhere"]["metrics"]["mpjpe_mm"] > 1.0
    # lifted with the truth: the same floor offset, so the file's frame 0 root height is where the truth's is
    assert shown[0, 0, 1] - truth[0, 0, 1] == pytest.approx(
        processing.smooth(walk, "gaussian", sigma=4.0).translation[5, 1] - walk.translation[5, 1], abs=1e-5)


@pytest.mark.parametrize(("make", "extra", "message"), [
    (lambda w: processing.load(WALK_BVH), "",
     r"variants\[2\]\.source: 'other\.npz' is on skeleton 'bvh/walk' \(21 joints\), clip 'deepmimic/walk' on "
     r"'deepmimic_humanoid' \(15 joints\)"),
    (lambda w: w.replace(fps=60.0), "",
     r"variants\[2\]\.source: 'other\.npz' has 39 frames at 60 fps, the set shows 20 frames of clip "
     r"'deepmimic/walk' \(39 frames at 30 fps\): a method's output must have the clip's fps"),
    (lambda w: w.slice(0, 30), "",
     r"'other\.npz' has 30 frames at 30 fps, the set shows 20 frames of clip 'deepmimic/walk' \(39 frames at 30 "
     r"fps\): give the file the set's frames, the whole clip, or say which"),
    (lambda w: w.slice(0, 30), ", frames: [20, 30]",
     r"'other\.npz' has 30 frames at 30 fps; frames \[20, 30\) of it are not the 20 frames"),
])
def test_a_mismatched_file_is_refused_naming_both_sides(tmp_path, walk, make, extra, message):
    make(walk).save(tmp_path / "other.npz")
    cfg = _config(tmp_path, f"""variants:
  - ground_truth
  - noisy
  - {{name: other, source: other.npz{extra}}}
sections:
  - id: s
    title: S
    criterion: "Rank."
    sets: [{{clip: deepmimic/walk, frames: [5, 25], priority: mpjpe}}]
""")
    with pytest.raises(ConfigError, match=message):
        load_config(cfg)


def test_resample_is_slerp_as_scipy_computes_it(walk):
    times = np.array([0.0, 0.01, 0.2, 0.4567, (walk.n_frames - 1) / walk.fps])
    ours = resample(walk, times)
    t = np.arange(walk.n_frames) / walk.fps
    for j in (0, 3, 7):  # scipy's Slerp, one joint at a time
        ref = Slerp(t, Rotation.from_quat(walk.rotations[:, j]))(times)
        angle = (Rotation.from_quat(ours.rotations[:, j]) * ref.inv()).magnitude()
        assert angle.max() < 1e-9
    np.testing.assert_allclose(ours.translation, np.stack([np.interp(times, t, walk.translation[:, k])
                                                           for k in range(3)], axis=1), atol=1e-12)


def _at_60fps(walk):
    """The clip at 60 fps by scipy's Slerp (an estimator running twice as fast)."""
    t = np.arange(walk.n_frames) / walk.fps
    fine = np.arange(2 * walk.n_frames - 1) / (2 * walk.fps)
    rotations = np.stack([Slerp(t, Rotation.from_quat(walk.rotations[:, j]))(fine).as_quat()
                          for j in range(walk.n_joints)], axis=1)
    translation = np.stack([np.interp(fine, t, walk.translation[:, k]) for k in range(3)], axis=1)
    return walk.replace(rotations=rotations, translation=translation, fps=2 * walk.fps)


def test_real_noisy_input_is_what_every_method_smooths(tmp_path, walk):
    noisy = processing.noise.apply(walk, "initial", seed=4)  # jitter: what smoothing removes
    lead = noisy.slice(0, 7)
    # the estimator started 7 frames before the mocap: its frame 7 is the clip's frame 0
    shifted = noisy.replace(rotations=np.concatenate([lead.rotations, noisy.rotations]),
                            translation=np.concatenate([lead.translation, noisy.translation]))
    shifted.save(tmp_path / "estimator.npz")
    _at_60fps(walk).save(tmp_path / "fast.npz")
    cfg = _config(tmp_path, """variants: [ground_truth, noisy, {name: savgol, params: {window_length: 9, polyorder: 2}}]
sections:
  - id: s
    title: S
    criterion: "Rank."
    sets:
      - {clip: deepmimic/walk, frames: [4, 34], noisy: {source: estimator.npz, offset: 7}, priority: mpjpe}
      - {clip: deepmimic/walk, frames: [0, 30], noisy: {source: fast.npz}, priority: mpjpe}
""")
    out = tmp_path / "b"
    build_bundle(load_config(cfg), out, cache=False)
    key = json.loads((out / "key.json").read_text())
    assert key["sets"]["s-1"]["noise"] == {"source": "estimator.npz", "sha256": key["sets"]["s-1"]["noise"]["sha256"],
                                           "offset": 7, "fps": 30.0, "resampled": None}
    assert key["sets"]["s-2"]["noise"]["resampled"] == "slerp from 60 fps to 30 fps"
    shown = _glb_positions(out, key, "s-1", "noisy", walk.skeleton)
    truth = _glb_positions(out, key, "s-1", "ground_truth", walk.skeleton)
    expected = noisy.slice(4, 34).positions()
    lift = truth[0, 0, 1] - walk.translation[4, 1]
    np.testing.assert_allclose(shown - [0.0, lift, 0.0], expected, atol=1e-4)  # rotations stored as shorts
    metrics = {v["variant"]: v["metrics"] for v in key["stimuli"].values() if v["set_id"] == "s-1"}
    assert metrics["noisy"]["mpjpe_mm"] == pytest.approx(processing.metrics.mpjpe(noisy.slice(4, 34),
                                                                                  walk.slice(4, 34)), abs=0.01)
    assert metrics["savgol"]["mpjpe_mm"] < metrics["noisy"]["mpjpe_mm"]
    # the 60 fps file resampled at the clip's frames is the clip itself: nothing left to measure
    fast = {v["variant"]: v["metrics"] for v in key["stimuli"].values() if v["set_id"] == "s-2"}
    assert fast["noisy"]["mpjpe_mm"] < 1e-3


def test_real_noise_outside_the_clips_frames_is_refused(tmp_path, walk):
    walk.slice(0, 20).save(tmp_path / "short.npz")
    cfg = _config(tmp_path, """variants: [ground_truth, noisy]
sections:
  - id: s
    title: S
    criterion: "Rank."
    sets: [{clip: deepmimic/walk, frames: [10, 30], noisy: {source: short.npz, offset: 2}, priority: mpjpe}]
""")
    with pytest.raises(ConfigError, match=r"sections\[0\]\.sets\[0\]\.noisy: 'short\.npz' \(20 frames at 30 fps, "
                                          r"offset 2\) covers clip 'deepmimic/walk''s frames \[0, 18\); the set shows "
                                          r"\[10, 30\)"):
        load_config(cfg)


def test_real_noise_without_ground_truth_has_no_metrics_and_says_so(tmp_path, walk):
    processing.noise.apply(walk, "initial", seed=2).save(tmp_path / "wild.npz")
    body = """sections:
  - id: s
    title: S
    criterion: "Rank."
    sets:
      - noisy: {source: wild.npz}
        frames: [0, 30]
        priority: mpjpe
        variants: VARIANTS
"""
    with pytest.raises(ConfigError, match=r"sections\[0\]\.sets\[0\]\.variants\[0\]: set s-1 has real noise and no "
                                          r"clip, so no ground truth to show"):
        load_config(_config(tmp_path, body.replace("VARIANTS", "[ground_truth, noisy]")))
    plan = load_config(_config(tmp_path, body.replace("VARIANTS", "[noisy, savgol, gaussian]")))
    out = tmp_path / "b"
    build_bundle(plan, out, cache=False)
    key = json.loads((out / "key.json").read_text())
    assert key["sets"]["s-1"]["ground_truth"] is False and key["sets"]["s-1"]["clip"] is None
    assert key["sets"]["s-1"]["metrics"].startswith("none: real noise without a clip has no ground truth")
    assert all(v["metrics"] is None and not v["is_ground_truth"] for v in key["stimuli"].values())
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["labels"] == ["A", "B", "C"]
