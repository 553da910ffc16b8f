"""The bundle: manifest and key as docs/contracts.md section 3 fixes them, deterministic builds, the cache."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import processing
from processing.stimuli import build_bundle, load_config, parse_config, stimulus_id
from processing.stimuli.readback import read_glb

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "stimuli" / "small.yaml"
NAMES = ("ground_truth", "noisy", "bspline", "savgol", "des", "smooth_more", "gaussian", "broken", "mpjpe", "aae")


@pytest.fixture
def bundle(small_bundle):
    return small_bundle  # small.yaml built once per session (tests/conftest.py), read only


def _tree(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and ".cache" not in p.parts}


def _all_sets(manifest):
    sets = [s for sec in manifest["sections"] for s in sec["sets"]]
    return sets + ([manifest["training"]] if manifest["training"] else [])


def test_manifest_follows_the_contract(bundle):
    out, result = bundle
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["format"] == "jitterlab-bundle/1" and manifest["survey_id"] == "small"
    assert set(manifest) == {"format", "survey_id", "title", "texts", "feedback", "completion", "counterbalance",
                             "analysis", "labels", "training", "sections"}
    assert set(manifest["texts"]) == {"welcome", "consent", "instructions", "completion"}
    assert manifest["feedback"][0] == {"id": "difficulty", "text": "How hard?", "kind": "scale", "min": 1, "max": 5}
    assert manifest["feedback"][1] == {"id": "comments", "text": "Anything else?", "kind": "text"}
    assert manifest["completion"] == {"code": "TEST1234",
                                      "redirect_url": "https://app.prolific.com/submissions/complete?cc=TEST1234"}
    assert manifest["counterbalance"] == {"sections": "latin_square", "sets": "random"}
    assert manifest["labels"] == ["A", "B", "C", "D", "E", "F"]
    assert [s["section_id"] for s in manifest["sections"]] == ["jitter", "naturalness"]
    # no criterion_id in the config: the section's id, never a guess from the criterion's words
    assert [s["criterion_id"] for s in manifest["sections"]] == ["jitter", "naturalness"]
    assert manifest["sections"][0]["criterion"] == "Least to most jitter."
    assert manifest["training"]["set_id"] == "training"
    sets = _all_sets(manifest)
    set_ids = [s["set_id"] for s in sets]
    assert len(set_ids) == len(set(set_ids)) == 6
    listed = set()
    for s in sets:
        ids = [st["stimulus_id"] for st in s["stimuli"]]
        assert ids == sorted(ids) and len(ids) == 6
        for st in s["stimuli"]:
            assert re.fullmatch(r"[0-9a-f]{16}", st["stimulus_id"])
            assert st["file"] == f"stimuli/{st['stimulus_id']}.glb"
            data = (out / st["file"]).read_bytes()
            assert st["bytes"] == len(data) and st["sha256"] == hashlib.sha256(data).hexdigest()
            listed.add(st["stimulus_id"])
    for s in manifest["sections"][0]["sets"]:
        assert s["duration_s"] == pytest.approx((s["frames"] - 1) / s["fps"])
    assert {p.stem for p in (out / "stimuli").glob("*")} == listed
    # The ground truth is the same motion in both sections, yet no two files are equal.
    hashes = [st["sha256"] for s in sets for st in s["stimuli"]]
    assert len(set(hashes)) == len(hashes)
    assert result.n_stimuli == len(listed) == 36


def test_manifest_reveals_no_method(bundle):
    out, _ = bundle
    # Digests are hex: strip them, or one that happens to contain "aae" or "dec" reads as a leak.
    text = re.sub(r'"[0-9a-f]{16,64}"', '""', (out / "manifest.json").read_text().lower())
    for name in NAMES:
        assert name not in text, name


def test_key_maps_every_stimulus_to_its_method_and_metrics(bundle):
    out, _ = bundle
    manifest = json.loads((out / "manifest.json").read_text())
    key = json.loads((out / "key.json").read_text())
    assert key["format"] == "jitterlab-key/1" and key["survey_id"] == "small" and key["seed"] == 12345
    assert key["config_sha256"] == hashlib.sha256(SMALL.read_bytes()).hexdigest()
    listed = {st["stimulus_id"]: s["set_id"] for s in _all_sets(manifest) for st in s["stimuli"]}
    assert set(key["stimuli"]) == set(listed)
    assert set(key["sets"]) == set(listed.values())
    for sid, info in key["stimuli"].items():
        assert info["set_id"] == listed[sid]
        assert set(info) == {"set_id", "variant", "method", "params", "is_ground_truth", "is_noisy",
                             "is_attention_check", "metrics"}
        assert set(info["metrics"]) == {"mpjpe_mm", "accel_mm_per_frame2"}
        if info["is_ground_truth"]:
            assert info["metrics"] == {"mpjpe_mm": 0.0, "accel_mm_per_frame2": 0.0}
        else:
            assert info["metrics"]["mpjpe_mm"] > 0
    jitter1 = key["sets"]["jitter-1"]
    assert jitter1 == {"section_id": "jitter", "clip": "deepmimic/walk", "priority": "mpjpe",
                       "noise": {"model": "final", "seed": 3, "params": {}}, "frames": 77, "fps": 30.0,
                       "attention_check": False}
    assert key["sets"]["naturalness-1"]["priority"] == "aae"
    assert key["sets"]["training"]["section_id"] is None
    savgol = [i for i in key["stimuli"].values() if i["set_id"] == "jitter-1" and i["variant"] == "savgol"][0]
    assert savgol["method"] == "savgol" and savgol["params"] == {"window_length": 21, "polyorder": 4}
    # The attention check: its broken variant is by far the worst of its set.
    check = [i for i in key["stimuli"].values() if i["set_id"] == "naturalness-3"]
    assert key["sets"]["naturalness-3"]["attention_check"] is True
    broken = [i for i in check if i["is_attention_check"]]
    assert len(broken) == 1 and broken[0]["method"] == "broken"
    others = max(i["metrics"]["accel_mm_per_frame2"] for i in check if not i["is_attention_check"])
    assert broken[0]["metrics"]["accel_mm_per_frame2"] > 5 * others


def test_key_metrics_are_those_of_the_files(bundle):
    out, _ = bundle
    key = json.loads((out / "key.json").read_text())
    stimuli = {i["variant"]: sid for sid, i in key["stimuli"].items() if i["set_id"] == "jitter-2"}
    truth = read_glb(out / "stimuli" / f"{stimuli['ground_truth']}.glb")
    skeleton = processing.load("deepmimic/run").skeleton
    ref = processing.forward_kinematics(skeleton, truth.rotations.astype(float), truth.translation.astype(float))
    for variant in ("noisy", "savgol"):
        glb = read_glb(out / "stimuli" / f"{stimuli[variant]}.glb")
        est = processing.forward_kinematics(skeleton, glb.rotations.astype(float), glb.translation.astype(float))
        metrics = key["stimuli"][stimuli[variant]]["metrics"]
        # the key measures the files as stored (quantised): the same numbers, up to float32
        assert processing.metrics.mpjpe(est, ref) == pytest.approx(metrics["mpjpe_mm"], abs=1e-3)
        assert processing.metrics.acceleration_error(est, ref) == pytest.approx(metrics["accel_mm_per_frame2"],
                                                                               abs=1e-3)


def test_two_builds_are_byte_identical(bundle, tmp_path):
    out, _ = bundle
    proc = subprocess.run([sys.executable, "-m", "jitterlab.cli", "build", str(SMALL), "--out", str(tmp_path / "b2"),
                           "--no-cache"], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "wrote 36 stimuli in 6 sets" in proc.stdout
    first, second = _tree(out), _tree(tmp_path / "b2")
    assert list(first) == list(second)
    assert all(first[name] == second[name] for name in first)


def test_cache_reuses_unchanged_sets_and_never_changes_the_output(tmp_path):
    plan = load_config(SMALL)
    out = tmp_path / "cached"
    first = build_bundle(plan, out)
    before = _tree(out)
    again = build_bundle(plan, out)
    assert again.n_cached == again.n_stimuli == 36
    assert _tree(out) == before
    # A new noise seed for the run clip (jitter-2, copied to naturalness-2) rebuilds those sets only.
    text = SMALL.read_text().replace("noise: {model: final, seed: 4}", "noise: {model: final, seed: 40}")
    changed = parse_config(text.encode(), file="small.yaml", base_dir=SMALL.parent)
    third = build_bundle(changed, out)
    assert first.n_cached < third.n_cached < 36
    after = _tree(out)
    key = json.loads(after["key.json"])
    differ = {key["stimuli"][Path(name).stem]["set_id"] for name in after
              if name.startswith("stimuli/") and after[name] != before.get(name)}
    assert differ == {"jitter-2", "naturalness-2"}
    fresh = tmp_path / "fresh"
    build_bundle(changed, fresh, cache=False)
    assert after == _tree(fresh), "a build from the cache equals a build from scratch, byte for byte"
    # The cache holds exactly this config's distinct stimuli (a .glb and its .json each): the entries made with
    # the old noise seed are gone.
    from processing.stimuli.bundle import _cache_key

    expected = {_cache_key(s, v) for s in changed.all_sets() for v in s.variants}
    cache_files = {p.name for p in (out / ".cache").iterdir()}
    assert cache_files == {f"{k}.glb" for k in expected} | {f"{k}.json" for k in expected}
    assert len(expected) < 36, "identical stimuli (the ground truth in both sections) share one entry"


def test_a_failed_build_leaves_no_manifest(bundle, tmp_path, monkeypatch):
    # A complete earlier build of the same config in the folder (a copy of the session's), then a build that fails.
    out = shutil.copytree(bundle[0], tmp_path / "b")
    plan = load_config(SMALL)
    assert (out / "manifest.json").is_file() and (out / "key.json").is_file()
    import processing.stimuli.bundle as bundle_module

    def fail(*args, **kwargs):
        raise ValueError("method failed")

    monkeypatch.setattr(bundle_module._SetBuilder, "stimulus", fail)
    with pytest.raises(ValueError, match="method failed"):
        build_bundle(plan, out)
    assert not (out / "manifest.json").exists() and not (out / "key.json").exists()


def test_stale_stimuli_are_removed(tmp_path):
    out = tmp_path / "b"
    (out / "stimuli").mkdir(parents=True)
    (out / "stimuli" / "0123456789abcdef.glb").write_bytes(b"old")
    build_bundle(load_config(SMALL), out)
    assert not (out / "stimuli" / "0123456789abcdef.glb").exists()
    assert len(list((out / "stimuli").glob("*.glb"))) == 36


def test_stimulus_ids_are_stable_opaque_and_independent_of_variant_order():
    a = stimulus_id(12345, "small", "jitter", "jitter-1", "savgol")
    assert a == stimulus_id(12345, "small", "jitter", "jitter-1", "savgol")
    assert a != stimulus_id(12346, "small", "jitter", "jitter-1", "savgol")
    assert a != stimulus_id(12345, "small", "naturalness", "jitter-1", "savgol")
    text = SMALL.read_text()
    reordered = text.replace("  - ground_truth\n  - noisy\n", "  - noisy\n  - ground_truth\n")
    assert reordered != text
    plans = [parse_config(t.encode(), file="small.yaml", base_dir=SMALL.parent) for t in (text, reordered)]
    ids = [{(s.set_id, v.name): stimulus_id(p.config.seed, "small", s.section_id, s.set_id, v.name)
            for s in p.all_sets() for v in s.variants} for p in plans]
    assert ids[0] == ids[1]
    assert len(set(ids[0].values())) == 36


def test_noise_is_reproducible_from_the_recorded_seed(bundle):
    out, _ = bundle
    key = json.loads((out / "key.json").read_text())
    stimuli = {i["variant"]: sid for sid, i in key["stimuli"].items() if i["set_id"] == "jitter-1"}
    truth = read_glb(out / "stimuli" / f"{stimuli['ground_truth']}.glb")
    noisy = read_glb(out / "stimuli" / f"{stimuli['noisy']}.glb")
    walk = processing.load("deepmimic/walk")
    motion = walk.replace(rotations=truth.rotations.astype(float) / np.linalg.norm(
        truth.rotations.astype(float), axis=-1, keepdims=True), translation=truth.translation.astype(float))
    noise = key["sets"]["jitter-1"]["noise"]
    again = processing.noise.apply(motion, noise["model"], seed=noise["seed"], **noise["params"])
    # Same seed, same noise (up to the quantisation of the stored ground truth and noisy file: 3e-5 a component).
    assert np.abs(np.abs(np.sum(again.rotations * noisy.rotations, axis=-1)) - 1).max() < 1e-4


@pytest.mark.slow
def test_demo_survey_builds_and_every_file_validates(tmp_path):
    """The issue's done-when: the demo bundle builds and all its files validate (its speed: bench/bench_build.py).

    The LSTM variant runs the shipped model (processing/models/deepmimic_lstm.onnx).
    """
    text = (REPO / "survey_configs" / "demo.yaml").read_text()
    plan = parse_config(text.encode(), file="demo.yaml", base_dir=REPO / "survey_configs")
    result = build_bundle(plan, tmp_path / "demo", cache=False)
    assert result.n_stimuli == 60
    files = sorted(str(p) for p in (tmp_path / "demo" / "stimuli").glob("*.glb"))
    proc = subprocess.run(["node", str(REPO / "tests" / "stimuli" / "validate_gltf.mjs"), *files],
                          capture_output=True, text=True, cwd=REPO, timeout=600)
    reports = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(reports) == 60 and proc.returncode == 0
    assert all(r["errors"] == 0 and r["warnings"] == 0 for r in reports)
    assert max(Path(f).stat().st_size for f in files) < 300_000
