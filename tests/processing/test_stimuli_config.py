"""Survey configs: the shipped ones load with the thesis's design; every kind of mistake is one clear error."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from processing.stimuli import ConfigError, load_config, parse_config
from processing.stimuli.schema import THESIS_VARIANTS, SurveyConfig

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "stimuli" / "small.yaml"
SMALL_TEXT = SMALL.read_text()


def _parse(text: str):
    return parse_config(text.encode(), file="demo.yaml", base_dir=REPO / "survey_configs")


def _error(text: str) -> str:
    with pytest.raises(ConfigError) as info:
        _parse(text)
    message = str(info.value)
    assert "\n" not in message, "an error is one line"
    assert message.startswith("demo.yaml: "), "an error names the file"
    return message


def _edit(old: str, new: str) -> str:
    assert old in SMALL_TEXT, old
    return SMALL_TEXT.replace(old, new, 1)


def test_small_config_resolves_to_the_planned_sets():
    plan = _parse(SMALL_TEXT)
    assert [sid for sid, _ in plan.sections] == ["jitter", "naturalness"]
    jitter, natural = (sets for _, sets in plan.sections)
    assert [s.set_id for s in jitter] == ["jitter-1", "jitter-2"]
    # The attention check joins its section under an ordinary-looking id.
    assert [s.set_id for s in natural] == ["naturalness-1", "naturalness-2", "naturalness-3"]
    assert natural[2].attention_check and not any(s.attention_check for s in jitter + natural[:2])
    assert plan.training is not None and plan.training.set_id == "training"
    # cycles: 2 of walk (39 frames, last = first pose one stride on) -> 2 * 38 + 1 keyframes
    assert jitter[0].n_frames == 77 and jitter[0].cut == ("tile", 77, 0)
    # duration 1.5 s at 30 fps -> 46 keyframes (0 .. 1.5 s), longer than run's 25 frames: tiled
    assert jitter[1].n_frames == 46 and jitter[1].cut == ("tile", 46, 0)
    assert plan.training.cut == ("slice", 0, 30)


def test_a_variant_may_fill_held_poses_and_the_build_smooths_with_them_filled():
    import numpy as np

    import processing
    from processing import noise, smooth
    from processing.smoothing.holds import fill_holds
    from processing.stimuli.variants import set_frames, variant_motion

    plan = _parse(_edit("    method: gaussian", "    method: gaussian\n    params: {sigma: 2, fill_holds: true}"))
    first = plan.sections[0][1][0]
    variant = next(v for v in first.variants if v.name == "smooth_more")
    assert variant.params == {"sigma": 2.0, "fill_holds": True}
    truth = set_frames(first, processing.load(first.source))
    noisy = noise.apply(truth, "dropout", seed=2)
    shown = variant_motion(variant, truth, noisy)
    np.testing.assert_array_equal(shown.rotations, smooth(fill_holds(noisy), "gaussian", sigma=2.0).rotations)
    assert "fill_holds must be true or false, got 3" in _error(
        _edit("    method: gaussian", "    method: gaussian\n    params: {fill_holds: 3}"))


def test_priority_rule_swaps_priorities_between_sections_and_picks_parameters():
    plan = _parse(SMALL_TEXT)
    jitter, natural = (sets for _, sets in plan.sections)
    assert [s.priority for s in jitter] == ["mpjpe", "aae"]
    assert [s.priority for s in natural[:2]] == ["aae", "mpjpe"]
    walk_j = {v.name: v for v in jitter[0].variants}
    walk_n = {v.name: v for v in natural[0].variants}
    assert walk_j["bspline"].params == {"s": 0.0041} and walk_n["bspline"].params == {"s": 0.0068}
    assert walk_j["savgol"].params == {"window_length": 21, "polyorder": 4}
    assert walk_n["savgol"].params == {"window_length": 21, "polyorder": 3}
    # The same clip and noise in both sections.
    assert (jitter[0].clip, jitter[0].noise_seed) == (natural[0].clip, natural[0].noise_seed)


def test_priority_rule_none_keeps_priorities():
    plan = _parse(_edit("priority_rule: swap", "priority_rule: none"))
    jitter, natural = (sets for _, sets in plan.sections)
    assert [s.priority for s in natural[:2]] == [s.priority for s in jitter]


def test_attention_check_replaces_one_variant_with_the_broken_one():
    plan = _parse(SMALL_TEXT)
    check = plan.sections[1][1][2]
    kinds = [v.kind for v in check.variants]
    assert kinds.count("broken") == 1 and "noisy" not in kinds
    assert len(check.variants) == 6


def test_demo_config_has_the_thesis_design(tmp_path):
    # The design, whether or not the LSTM checkpoint is trained yet (`make models` trains it before a build).
    checkpoint = tmp_path / "lstm.pt"
    checkpoint.write_bytes(b"")
    text = (REPO / "survey_configs" / "demo.yaml").read_text()
    assert "checkpoint: deepmimic_lstm.pt" in text
    text = text.replace("checkpoint: deepmimic_lstm.pt", f"checkpoint: {checkpoint}")
    plan = parse_config(text.encode(), file="demo.yaml", base_dir=REPO / "survey_configs")
    cfg = plan.config
    assert [v.name for v in cfg.variants] == list(THESIS_VARIANTS)
    sections = dict(plan.sections)
    assert list(sections) == ["jitter", "naturalness"]
    regular = {sid: [s for s in sets if not s.attention_check] for sid, sets in sections.items()}
    assert [len(v) for v in regular.values()] == [4, 4]
    jitter, natural = regular["jitter"], regular["naturalness"]
    assert [s.clip for s in jitter] == [s.clip for s in natural]
    assert all(a.priority != b.priority for a, b in zip(jitter, natural, strict=True))
    assert sorted(s.priority for s in jitter) == ["aae", "aae", "mpjpe", "mpjpe"]
    for s in jitter:
        assert 4.0 <= (s.n_frames - 1) / s.fps <= 5.5, s.clip
    assert plan.training is not None
    assert sum(s.attention_check for sets in sections.values() for s in sets) == 1


def test_thesis_config_loads_with_bedlam_files_in_place(tmp_path, bedlam_path):
    configs = tmp_path / "survey_configs"
    configs.mkdir()
    shutil.copy(REPO / "survey_configs" / "thesis.yaml", configs / "thesis.yaml")
    data = yaml.safe_load((configs / "thesis.yaml").read_text())
    SurveyConfig.model_validate(data)
    for s in data["sections"][0]["sets"]:
        target = (configs / s["clip"]).resolve()
        target.parent.mkdir(parents=True, exist_ok=True)
        target.symlink_to(bedlam_path)
    # The LSTM checkpoints are not trained here; the other five variants and the design are checked.
    text = (configs / "thesis.yaml").read_text()
    cut = text.index("  - name: lstm")
    end = text.index("\nsections:")
    (configs / "thesis.yaml").write_text(text[:cut] + "  - name: gaussian\n" + text[end:])
    plan = load_config(configs / "thesis.yaml")
    jitter, natural = (sets for _, sets in plan.sections)
    assert len(jitter) == len(natural) == 4
    assert all(s.fps == 30.0 and s.n_frames == 121 for s in jitter + natural)
    assert [s.priority for s in natural] == ["aae", "mpjpe", "aae", "mpjpe"]


def test_thesis_config_without_the_data_names_the_missing_file():
    with pytest.raises(ConfigError, match=r"thesis\.yaml: sections\[0\]\.sets\[0\]\.clip: cannot load clip "
                                          r"'\.\./data/bedlam/real_noise_1\.npz'"):
        load_config(REPO / "survey_configs" / "thesis.yaml")


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        # the five mistakes
        ("clip: deepmimic/run,", "clip: deepmimic/wlak,",
         "demo.yaml: sections[0].sets[1].clip: unknown clip 'deepmimic/wlak' (known: deepmimic/backflip"),
        ("    method: gaussian", "    method: kalman",
         "demo.yaml: variants[5].method: unknown method 'kalman' (known: "),
        ("sets_from: jitter", "sets_from: jiter",
         "demo.yaml: sections[1].sets_from: unknown section 'jiter' (sections before this one: jitter)"),
        ("  section: naturalness", "  section: natural",
         "demo.yaml: attention_check.section: unknown section 'natural' (sections: jitter, naturalness)"),
        ("  - name: smooth_more\n    method: gaussian", "  - savgol",
         "demo.yaml: variants[5]: variant name 'savgol' is used twice (also variants[3])"),
        ("    params: {alpha: 0.6, beta: 0.07}",
         "    method: bspline\n    by_priority: {mpjpe: {s: 0.0041}, aae: {s: 0.0068}}",
         "demo.yaml: variants[4]: variant 'des' is a duplicate of 'bspline' (variants[2]): same method 'bspline'"),
        ("{clip: deepmimic/run, duration_s: 1.5,", "{clip: deepmimic/kick, duration_s: 5,",
         "demo.yaml: sections[0].sets[1].duration_s: clip 'deepmimic/kick' does not loop and is shorter "
         "(47 frames, 1.53 s at 30 fps) than 5 s"),
        # and the other ways to get a config wrong
        ("title: \"Test survey\"\n", "", "demo.yaml: title: required key is missing"),
        ("priority_rule: swap", "priority_rule: swap\nprioritie: 3", "demo.yaml: prioritie: unknown key"),
        ("seed: 12345", "seed: 12345\nseed: 3", "demo.yaml: line 6, column 1: invalid YAML: key 'seed' is given twice"),
        ("survey_id: small", "survey_id: [small", "demo.yaml: line 4, column 6: invalid YAML: expected ',' or ']'"),
        ("noise: {model: final, seed: 3}, priority: mpjpe", "noise: {model: final, seed: 3}, priority: maybe",
         "demo.yaml: sections[0].sets[0].priority: Input should be 'mpjpe' or 'aae'"),
        ("noise: {model: final, seed: 3}, priority: mpjpe", "noise: {model: final, seed: 3}",
         "demo.yaml: sections[0].sets[0].priority: required key is missing (mpjpe or aae)"),
        ("sets_from: jitter", "sets:\n      - {clip: deepmimic/walk, cycles: 1, priority: mpjpe}",
         "demo.yaml: sections[1].sets[0].priority: 'mpjpe' breaks priority_rule swap: clip 'deepmimic/walk' "
         "already has priority 'mpjpe' in sections[0].sets[0]"),
        ("{clip: deepmimic/walk, cycles: 2,", "{clip: deepmimic/walk, cycles: 2, duration_s: 3,",
         "demo.yaml: sections[0].sets[0]: give exactly one of duration_s (seconds), cycles"),
        ("{clip: deepmimic/walk, cycles: 2,", "{clip: deepmimic/kick, cycles: 2,",
         "demo.yaml: sections[0].sets[0].cycles: clip 'deepmimic/kick' does not loop; use duration_s or frames"),
        ("frames: [0, 30]", "frames: [0, 300]",
         "demo.yaml: training.frames: [0, 300) is outside clip 'deepmimic/walk'"),
        ("noise: {model: final, seed: 3}", "noise: {model: final, seed: 3, params: {jitter: 2}}",
         "demo.yaml: sections[0].sets[0].noise.params: unknown noise parameter(s) jitter (known: "),
        ("mpjpe: {s: 0.0041}", "mpjpe: {s: -1}",
         "demo.yaml: variants[2]: bspline: parameter 's' must be >= 0, got -1"),
        ("mpjpe: {s: 0.0041}", "mpjpe: {smoothing: 1}",
         "demo.yaml: variants[2]: method 'bspline' has no parameter 'smoothing' (its parameters: s)"),
        ("{clip: deepmimic/walk, cycles: 2,", "{clip: data/missing.npz, cycles: 2,",
         "demo.yaml: sections[0].sets[0].clip: cannot load clip 'data/missing.npz': no such file"),
        ("    method: gaussian", "    method: lstm\n    params: {checkpoint: models/none.pt}",
         "demo.yaml: variants[5]: lstm: checkpoint 'models/none.pt' is not a file "
         "(a path is taken relative to the config's folder, "),
        ("redirect_url: \"https:", "redirect_url: \"ftp:", "demo.yaml: completion.redirect_url: String should match"),
        ("broken: {replaces: noisy,", "broken: {replaces: nosy,",
         "demo.yaml: attention_check.broken.replaces: no variant 'nosy' (variants: ground_truth, noisy, "),
        ("  - {id: comments, text: \"Anything else?\"}", "  - {id: difficulty, text: \"Again?\"}",
         "demo.yaml: feedback[1]: question id 'difficulty' is used twice (also feedback[0])"),
        ("  - name: smooth_more\n    method: gaussian", "  - name: broken\n    method: gaussian",
         "demo.yaml: variants[5]: 'broken' is reserved for the attention check's variant"),
        ("kind: scale, min: 1, max: 5", "kind: scale, min: 5, max: 1",
         "demo.yaml: feedback[0]: a scale question needs integers min < max"),
        ("  - {clip: deepmimic/run, duration_s: 1.5, noise: {model: final, seed: 4}, priority: aae}",
         "  - {clip: deepmimic/run, duration_s: 1.5, noise: {model: final, seed: 4}, priority: aae,\n"
         "     variants: [ground_truth, noisy]}",
         "demo.yaml: variants: every set must show the same number of variants, found [2, 6]"),
    ],
)
def test_a_mistake_gives_one_clear_error(old, new, expected):
    assert expected in _error(_edit(old, new))


def test_no_sections_is_an_error():
    text = SMALL_TEXT[: SMALL_TEXT.index("\nsections:")] + "\nsections: []\n"
    assert "demo.yaml: sections: List should have at least 1 item" in _error(text)
    text = SMALL_TEXT[: SMALL_TEXT.index("\nsections:")] + "\n"
    assert "demo.yaml: sections: required key is missing" in _error(text)


def test_tune_result_supplies_parameters_per_priority(tmp_path):
    tune = tmp_path / "tune.json"
    entry = {"mean_error": {"params": {"alpha": 0.7, "beta": 0.05}},
             "adaptive_grid": {"params": {"alpha": 0.66, "beta": 0.07}}}
    tune.write_text(json.dumps({"format": "jitterlab-tune/1", "results": {"des": {
        "0.75": entry, "0.25": {"mean_error": {"params": {"alpha": 0.5, "beta": 0.1}}}}}}))
    text = _edit("    params: {alpha: 0.6, beta: 0.07}",
                 f"    tune: {{file: {tune}, weight: {{mpjpe: 0.75, aae: 0.25}}}}")
    jitter = _parse(text).sections[0][1]
    # (the method's other parameters keep their defaults)
    des = [{k: {v.name: v for v in s.variants}["des"].params[k] for k in ("alpha", "beta")} for s in jitter]
    assert des == [{"alpha": 0.7, "beta": 0.05}, {"alpha": 0.5, "beta": 0.1}]
    grid = _edit("    params: {alpha: 0.6, beta: 0.07}",
                 f"    tune: {{file: {tune}, weight: 0.75, strategy: adaptive_grid}}")
    chosen = {v.name: v for v in _parse(grid).sections[0][1][0].variants}["des"].params
    assert (chosen["alpha"], chosen["beta"]) == (0.66, 0.07)
    missing = _edit("    params: {alpha: 0.6, beta: 0.07}", f"    tune: {{file: {tune}, weight: 0.5}}")
    assert "demo.yaml: variants[4].tune: the tune result has no weight 0.5 for des (it has 0.75, 0.25)" in _error(
        missing)
    absent = _edit("    params: {alpha: 0.6, beta: 0.07}", "    tune: {file: nowhere.json, weight: 0.5}")
    assert "demo.yaml: variants[4].tune: " in _error(absent) and "no such tune result" in _error(absent)


def test_cli_prints_one_line_and_exit_code_2(tmp_path):
    bad = tmp_path / "demo.yaml"
    bad.write_text(_edit("clip: deepmimic/run,", "clip: deepmimic/wlak,"))
    proc = subprocess.run([sys.executable, "-m", "jitterlab.cli", "build", str(bad), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "sections[0].sets[1].clip: unknown clip 'deepmimic/wlak'" in lines[0]
    assert not (tmp_path / "o").exists(), "a bad config writes nothing"


def test_cli_check_validates_without_writing(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "jitterlab.cli", "build", str(SMALL), "--check"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(REPO)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"{SMALL}: ok (6 sets, 36 stimuli)"
    assert list(tmp_path.iterdir()) == []
