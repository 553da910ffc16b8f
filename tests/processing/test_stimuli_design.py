"""Any design: sections with their own criteria and ids, 2 to 8 variants, sets of different clips and lengths,
priorities optional; the manifest carries what the report follows."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from processing.stimuli import build_bundle, load_config, parse_config
from processing.stimuli.config import ConfigError

REPO = Path(__file__).resolve().parents[2]
THREE = REPO / "tests" / "stimuli" / "three_sections.yaml"


def test_a_three_section_four_variant_study_builds_with_its_design_in_the_manifest(tmp_path):
    out = tmp_path / "b"
    build_bundle(load_config(THREE), out, cache=False)
    manifest = json.loads((out / "manifest.json").read_text())
    key = json.loads((out / "key.json").read_text())
    assert manifest["labels"] == ["A", "B", "C", "D"]
    assert [(s["section_id"], s["criterion_id"]) for s in manifest["sections"]] == [
        ("smooth", "jitter"), ("natural", "naturalness"), ("weight", "weight")]
    assert manifest["sections"][2]["criterion"].startswith("Rank from the character that seems heaviest")
    frames = [[s["frames"] for s in sec["sets"]] for sec in manifest["sections"]]
    assert frames == [[39, 31], [40], [25, 31]]  # walk's one cycle, 1 s of run at 30 fps, ...
    assert all(len(s["stimuli"]) == 4 for sec in manifest["sections"] for s in sec["sets"])
    assert {s["priority"] for s in key["sets"].values()} == {None}
    assert {key["sets"][s["set_id"]]["clip"] for s in manifest["sections"][2]["sets"]} == {
        "deepmimic/walk", "../data/bvh/walk.bvh"}


def _with(**changes) -> bytes:
    doc = yaml.safe_load(THREE.read_text())
    doc.update(changes)
    return yaml.safe_dump(doc).encode()


@pytest.mark.parametrize("n", [2, 8])
def test_two_to_eight_variants_are_a_design(n):
    variants = ["ground_truth", "noisy"] + [{"name": f"g{k}", "method": "gaussian", "params": {"sigma": 1.0 + k}}
                                            for k in range(n - 2)]
    plan = parse_config(_with(variants=variants), file="d.yaml", base_dir=THREE.parent)
    assert {len(s.variants) for s in plan.all_sets()} == {n}


@pytest.mark.parametrize("n", [1, 9])
def test_fewer_than_two_or_more_than_eight_variants_are_refused(n):
    variants = (["ground_truth", "noisy"] + [{"name": f"g{k}", "method": "gaussian", "params": {"sigma": 1.0 + k}}
                                             for k in range(7)])[:n]
    with pytest.raises(ConfigError, match=rf"d\.yaml: variants: a set shows 2 to 8 variants \(the viewer lays out "
                                          rf"that many\), these sets show {n}"):
        parse_config(_with(variants=variants), file="d.yaml", base_dir=THREE.parent)


def test_per_priority_parameters_need_a_priority():
    variants = ["ground_truth", "noisy", {"name": "savgol", "by_priority": {"mpjpe": {"window_length": 9}}},
                "gaussian"]
    with pytest.raises(ConfigError, match=r"variants\[2\]\.by_priority: the set has no priority"):
        parse_config(_with(variants=variants), file="d.yaml", base_dir=THREE.parent)


def test_criterion_id_defaults_to_the_section_id_and_is_an_identifier(tmp_path):
    doc = yaml.safe_load(THREE.read_text())
    del doc["sections"][1]["criterion_id"]
    plan = parse_config(yaml.safe_dump(doc).encode(), file="d.yaml", base_dir=THREE.parent)
    assert plan.config.sections[1].criterion_id is None  # the manifest writes the section id for it
    doc["sections"][1]["criterion_id"] = "Natural ness"
    with pytest.raises(ConfigError, match=r"d\.yaml: sections\[1\]\.criterion_id: String should match pattern"):
        parse_config(yaml.safe_dump(doc).encode(), file="d.yaml", base_dir=THREE.parent)
