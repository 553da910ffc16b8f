"""`jitterlab init DIR` gives a study that checks and builds as it is; `build --check` reports every problem."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from processing.stimuli.config import ConfigError

REPO = Path(__file__).resolve().parents[2]


def _jitterlab(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "jitterlab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_init_writes_a_study_that_checks_and_builds(tmp_path):
    study = tmp_path / "gait-study"
    out = _jitterlab("init", str(study))
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in study.iterdir()) == ["README.md", "build", "data", "outputs", "survey.yaml"]
    config = yaml.safe_load((study / "survey.yaml").read_text())
    assert config["survey_id"] == "gait-study" and config["title"] == "Gait study"
    assert len(str(config["seed"])) == 10
    assert config["completion"]["redirect_url"].endswith(f"cc={config['completion']['code']}")
    assert "/s/gait-study?PROLIFIC_PID={{%PROLIFIC_PID%}}" in (study / "README.md").read_text()
    check = _jitterlab("build", "survey.yaml", "--check", cwd=study)
    assert check.returncode == 0 and "survey.yaml: ok (5 sets, 20 stimuli)" in check.stdout, check.stderr
    build = _jitterlab("build", "survey.yaml", "--out", "build/bundle", "--quiet", cwd=study)
    assert build.returncode == 0, build.stderr
    manifest = json.loads((study / "build" / "bundle" / "manifest.json").read_text())
    assert [s["criterion_id"] for s in manifest["sections"]] == ["jitter", "naturalness"]
    again = _jitterlab("init", str(study))
    assert again.returncode == 2 and again.stderr.count("\n") == 1 and "is not an empty folder" in again.stderr


def test_two_inits_differ_in_seed_and_code(tmp_path):
    a, b = (yaml.safe_load(((tmp_path / n) / "survey.yaml").read_text())
            for n in ("a", "b") if _jitterlab("init", str(tmp_path / n)).returncode == 0)
    assert a["seed"] != b["seed"] and a["completion"]["code"] != b["completion"]["code"]


BAD = """survey_id: bad
title: "Bad"
seed: 1
texts: {welcome: W, consent: C, instructions: I, completion: D}
completion: {code: BAD12345}
priority_rule: none
variants: [ground_truth, noisy, {name: sg, method: savgol, params: {window_length: 8}}, gaussian]
sections:
  - id: s
    title: S
    criterion: "Rank."
    sets:
      - {clip: deepmimic/wlak, duration_s: 1}
      - {clip: deepmimic/run, frames: [0, 20], noise: {params: {distort_sd: -1}}}
      - {clip: deepmimic/walk, frames: [0, 20], noisy: {source: missing.npz}}
"""


def test_check_reports_every_data_problem_at_once_with_its_key_path(tmp_path):
    (tmp_path / "bad.yaml").write_text(BAD)
    out = _jitterlab("build", str(tmp_path / "bad.yaml"), "--check")
    assert out.returncode == 2
    lines = out.stderr.splitlines()
    assert lines[0] == f"jitterlab build: 4 problems in {tmp_path / 'bad.yaml'}:"
    paths = [line.split(": ")[1] for line in lines[1:]]
    assert paths == ["sections[0].sets[0].clip", "sections[0].sets[1].noise.params", "variants[2]",
                     "sections[0].sets[2].noisy.source"]
    assert "unknown clip 'deepmimic/wlak'" in lines[1] and "must be odd, got 8" in lines[3]


def test_check_reports_every_shape_problem_at_once(tmp_path):
    text = BAD.replace('title: "Bad"\n', "").replace("criterion:", "kriterion:").replace("seed: 1", "seed: -1")
    (tmp_path / "bad.yaml").write_text(text)
    out = _jitterlab("build", str(tmp_path / "bad.yaml"), "--check")
    assert out.returncode == 2
    problems = [line.strip().split(": ", 1)[1] for line in out.stderr.splitlines()[1:]]
    assert "title: required key is missing" in problems
    assert "sections[0].criterion: required key is missing" in problems
    assert "sections[0].kriterion: unknown key" in problems
    assert any(p.startswith("seed: Input should be greater than or equal to 0") for p in problems)
    # without --check, the first problem alone, in one line
    single = _jitterlab("build", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "b"))
    assert single.returncode == 2 and single.stderr.count("\n") == 1


def test_a_checkpoint_is_a_shipped_model_or_a_file_beside_the_config_whatever_folder_we_run_in(tmp_path,
                                                                                              monkeypatch):
    from processing.resources import packaged
    from processing.stimuli import load_config

    study = tmp_path / "study"
    study.mkdir()
    (study / "ckpt.pt").write_bytes(packaged("deepmimic_lstm.pt").read_bytes())
    text = (REPO / "tests" / "stimuli" / "three_sections.yaml").read_text().replace("../data/bvh/walk.bvh",
                                                                                     "deepmimic/run")
    elsewhere = tmp_path / "elsewhere"
    (elsewhere / "models").mkdir(parents=True)
    (elsewhere / "models" / "x.pt").write_bytes(b"")  # a file in the current folder is never looked up
    monkeypatch.chdir(elsewhere)
    for value, used in (("deepmimic_lstm.pt", "deepmimic_lstm.pt"), ("ckpt.pt", str(study / "ckpt.pt"))):
        config = text.replace("  - name: butterworth\n    params: {cutoff: 4.0, order: 2}",
                              f"  - name: lstm\n    params: {{checkpoint: {value}}}")
        (study / "survey.yaml").write_text(config)
        variant = load_config(study / "survey.yaml").all_sets()[0].variants[-1]
        # the method opens the shipped model by its name, the config's file by its absolute path; the key and
        # the record show both as written, so they do not depend on where the study folder is
        assert variant.params["checkpoint"] == used
        assert variant.shown_params["checkpoint"] == value
    (study / "survey.yaml").write_text(text.replace("  - name: butterworth\n    params: {cutoff: 4.0, order: 2}",
                                                    "  - name: lstm\n    params: {checkpoint: models/x.pt}"))
    with pytest.raises(ConfigError, match=r"checkpoint 'models/x.pt' is not a file \(a path is taken relative to "
                                          r"the config's folder"):
        load_config(study / "survey.yaml")


def test_a_starter_config_keeps_a_completion_code_of_digits_as_text():
    from jitterlab.commands.init import CONFIG
    from processing.stimuli import parse_config

    # token_hex gives digits only about once in 40 inits: unquoted, YAML would read an integer
    for code in ("12345678", "0E123456"):
        text = CONFIG.format(survey_id="s", title="T", seed=1234567890, code=code)
        plan = parse_config(text.encode(), file="survey.yaml", base_dir=REPO)
        assert plan.config.completion.code == code
