"""The study record of a build: config hash, code hash, every seed, the parameters used, the planned analysis."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import pytest

from processing.noise import NoiseParams
from processing.stimuli import build_bundle, load_config, parse_config
from processing.stimuli.config import ConfigError

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "stimuli" / "small.yaml"


@pytest.fixture(scope="module")
def built(small_bundle):
    out, _ = small_bundle  # small.yaml built once per session (tests/conftest.py), read only
    return out, json.loads((out / "record.json").read_text()), json.loads((out / "key.json").read_text())


def test_record_names_config_code_and_seeds(built):
    out, record, key = built
    assert record == key["record"]  # the server keeps the key: the record travels with it
    assert record["format"] == "jitterlab-record/1"
    assert record["config"] == {"file": "small.yaml", "sha256": hashlib.sha256(SMALL.read_bytes()).hexdigest()}
    assert len(record["jitterlab"]["code_sha256"]) == 64
    # Every seed of the config: the survey's, each set's noise seed, the attention check's broken seed.
    assert record["seeds"]["survey"] == 12345
    assert record["seeds"]["noise"] == {"jitter-1": 3, "jitter-2": 4, "naturalness-1": 3, "naturalness-2": 4,
                                        "naturalness-3": 5, "training": 1}
    assert record["seeds"]["attention_check"] == {"naturalness-3": 9}


def test_record_holds_every_parameter_used(built):
    _, record, key = built
    by_id = {s["set_id"]: s for s in record["sets"]}
    assert set(by_id) == set(key["sets"])
    full = dataclasses.asdict(NoiseParams())
    for s in record["sets"]:
        assert s["noise"]["params"] == full  # small.yaml overrides nothing: the defaults, written out
    # The resolved method parameters, as in the key (the priority decides which of by_priority applies).
    stim = {(v["set_id"], v["variant"]): v for v in key["stimuli"].values()}
    for s in record["sets"]:
        for v in s["variants"]:
            assert v["params"] == stim[(s["set_id"], v["name"])]["params"]
    assert by_id["jitter-1"]["variants"][3]["params"]["polyorder"] == 4      # savgol, MPJPE priority
    assert by_id["naturalness-1"]["variants"][3]["params"]["polyorder"] == 3  # the same clip, AAE priority


def test_record_holds_the_planned_analysis(built):
    _, record, _ = built
    analysis = record["analysis"]
    assert {k: analysis[k] for k in ("alpha", "power", "effect", "min_fps", "exclude_flagged")} == {
        "alpha": 0.05, "power": 0.8, "effect": 0.5, "min_fps": 0.0, "exclude_flagged": False}
    assert [c["section_id"] for c in analysis["criteria"]] == ["jitter", "naturalness"]
    assert analysis["tests"]["omnibus"] == "friedman" and analysis["tests"]["correction"] == "holm"


def test_record_is_byte_identical_across_builds(built, tmp_path):
    out, _, _ = built
    build_bundle(load_config(SMALL), tmp_path / "again", cache=False)
    assert (tmp_path / "again" / "record.json").read_bytes() == (out / "record.json").read_bytes()


def _with(extra: str) -> bytes:
    return SMALL.read_bytes() + extra.encode()


def test_analysis_block_is_read_and_checked():
    plan = parse_config(_with("analysis: {alpha: 0.01, power: 0.9, effect: 0.75, min_fps: 20, "
                              "exclude_flagged: true}\n"), base_dir=SMALL.parent)
    assert plan.config.analysis.alpha == 0.01 and plan.config.analysis.exclude_flagged is True
    with pytest.raises(ConfigError, match=r"analysis\.alpha: .*less than 1"):
        parse_config(_with("analysis: {alpha: 1.5}\n"), file="s.yaml", base_dir=SMALL.parent)
    with pytest.raises(ConfigError, match=r"analysis\.power_target: unknown key"):
        parse_config(_with("analysis: {power_target: 0.8}\n"), file="s.yaml", base_dir=SMALL.parent)
