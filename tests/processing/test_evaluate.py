"""`jitterlab evaluate` and the tables it writes, on short embedded clips."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from jitterlab.cli import main
from processing.evaluation import evaluate, make_cases, parse_variant, suite
from processing.tuning.thesis import THESIS_PARAMS

REPO = Path(__file__).resolve().parents[2]


def test_parse_variant_reads_numbers_seconds_and_rejects_mistakes() -> None:
    v = parse_variant("savgol:window_length=0.5s,polyorder=3")
    assert (v.method, dict(v.params)) == ("savgol", {"window_length": "0.5s", "polyorder": 3})
    assert dict(parse_variant("des:alpha=0.5,beta=1e-2").params) == {"alpha": 0.5, "beta": 0.01}
    with pytest.raises(ValueError, match="unknown smoothing method 'sagvol'"):
        parse_variant("sagvol")
    with pytest.raises(ValueError, match="'alpha' is not NAME=VALUE"):
        parse_variant("des:alpha")
    with pytest.raises(ValueError, match="no parameter 'window'"):
        parse_variant("savgol:window=21")
    assert dict(parse_variant("gaussian:sigma=2,translation=true").params) == {"sigma": 2, "translation": True}


def test_rows_are_pooled_errors_as_percent_of_the_noise() -> None:
    cases = make_cases(["deepmimic/walk"], "final", [0, 1], tile_seconds=0)
    rows = evaluate(cases, [parse_variant("gaussian:sigma=2")])
    noise, row = rows[("noisy",)], rows[parse_variant("gaussian:sigma=2").key]
    assert noise.mpjpe_pct == 100.0 and noise.aae_pct == 100.0
    assert row.mpjpe_pct == pytest.approx(100 * row.mpjpe / noise.mpjpe)
    assert row.aae < noise.aae  # smoothing removes acceleration error
    assert [(c["clip"], c["seed"]) for c in row.per_case] == [("deepmimic/walk", 0), ("deepmimic/walk", 1)]


def test_a_parameter_a_clip_rejects_names_variant_and_clip() -> None:
    cases = make_cases(["deepmimic/run"], "final", [0], tile_seconds=0)  # 25 frames
    with pytest.raises(ValueError, match=r"savgol:window_length=31 on deepmimic/run \(seed 0\).*25 frames"):
        evaluate(cases, [parse_variant("savgol:window_length=31")])


def test_the_default_suite_has_the_thesis_parameters_per_priority() -> None:
    tables = suite(None)
    assert [dict(v.params) for v in tables["mpjpe"]] == list(THESIS_PARAMS["mpjpe"].values())
    assert [dict(v.params) for v in tables["aae"]] == list(THESIS_PARAMS["aae"].values())


def test_cli_writes_csv_json_markdown_and_is_reproducible(tmp_path, capsys) -> None:
    args = ["evaluate", "--clips", "deepmimic/kick", "--seeds", "0", "1", "--no-progress",
            "--methods", "savgol:window_length=0.5s,polyorder=3", "des", "butterworth:cutoff=4"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    printed = capsys.readouterr().out
    assert "MPJPE/frame (mm)" in printed and "savgol:window_length=0.5s,polyorder=3" in printed
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    for name in ("evaluate.csv", "evaluate.json", "evaluate.md"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    rows = list(csv.DictReader((tmp_path / "a" / "evaluate.csv").read_text().splitlines()))
    assert [r["method"] for r in rows] == ["noisy", "savgol", "des", "butterworth"]
    doc = json.loads((tmp_path / "a" / "evaluate.json").read_text())
    assert doc["config"]["seeds"] == [0, 1] and doc["config"]["noise"]["model"] == "final"
    assert "| Noise | " in (tmp_path / "a" / "evaluate.md").read_text()


def test_cli_errors_are_one_line(tmp_path, capsys) -> None:
    assert main(["evaluate", "--clips", "deepmimic/kick", "--methods", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown smoothing method 'nope'" in err[0]
    assert main(["evaluate", "--clips", "deepmimic/nothing", "--no-tune", "--out", str(tmp_path)]) == 2
    assert "unknown embedded clip" in capsys.readouterr().err
    assert main(["evaluate", "--tune", str(tmp_path / "none.json"), "--out", str(tmp_path)]) == 2
    assert "no such tune result" in capsys.readouterr().err


@pytest.mark.slow
def test_tune_then_results_document(tmp_path, capsys) -> None:
    tune_json = tmp_path / "tune.json"
    assert main(["tune", "--clips", "deepmimic/walk", "deepmimic/punch", "--validation-clips", "deepmimic/run",
                 "--methods", "gaussian", "savgol", "--weights", "0.75", "0.25", "--tile-seconds", "0",
                 "--no-progress", "--out", str(tune_json)]) == 0
    assert "gaussian" in capsys.readouterr().out
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"ratio": 3.0, "vectorised_fps": 300.0, "loop_fps": 100.0, "pipeline_fps": 50.0,
                                 "per_method": {"savgol": {"ratio": 20.0}}}))
    results = tmp_path / "results.md"
    assert main(["evaluate", "--clips", "deepmimic/kick", "--seeds", "0", "1", "--tune", str(tune_json),
                 "--no-lstm", "--no-progress", "--out", str(tmp_path / "ev"), "--results-md", str(results),
                 "--bench-json", str(bench), "--scale-json", str(tmp_path / "none.json")]) == 0
    text = results.read_text()
    assert "## Every noise condition" in text
    for name in ("initial", "dropout", "jitter x2", "distortion sd 0.5"):
        assert f"### {name}:" in text
    assert "| best filter |" in text and ("Against the best filter" in text or "It is also the best filter" in text)
    doc = json.loads((tmp_path / "ev" / "evaluate.json").read_text())
    assert set(doc["conditions"]) >= {"initial", "dropout", "jitter x2", "distortion sd 0.5"}
    row = doc["tables"]["mpjpe"][1]
    low, high = row["mpjpe_ci_mm"]
    assert low < row["mpjpe_mm"] < high and "vs_best_filter" in row
    assert "savgol thesis (window_length=21, polyorder=4)" in text
    assert "gaussian tuned w=0.75" in text and "savgol thesis standard grid w=0.25" in text
    assert "## Closing note" in text and "**3.0x**" in text and "savgol 20.0x" in text
    # A variant can take its parameters from the tune result.
    assert main(["evaluate", "--clips", "deepmimic/kick", "--seeds", "0", "--tune", str(tune_json), "--no-progress",
                 "--out", str(tmp_path / "ev2"), "--methods", "gaussian:tune=0.25",
                 "savgol:tune=0.75,strategy=adaptive_grid"]) == 0
    doc = json.loads((tmp_path / "ev2" / "evaluate.json").read_text())
    tuned = json.loads(tune_json.read_text())["results"]
    rows = doc["tables"]["methods"]
    assert rows[1]["params"] == tuned["gaussian"]["0.25"]["mean_error"]["params"]
    assert rows[2]["params"] == tuned["savgol"]["0.75"]["adaptive_grid"]["params"]
    assert main(["evaluate", "--clips", "deepmimic/kick", "--seeds", "0", "--tune", str(tune_json), "--no-progress",
                 "--out", str(tmp_path / "ev2"), "--methods", "gaussian:tune=0.5"]) == 2
    assert "no weight 0.5 for gaussian" in capsys.readouterr().err


def test_an_unreadable_checkpoint_is_left_out_with_a_warning_not_a_lost_run(tmp_path, capsys) -> None:
    models = tmp_path / "models"
    models.mkdir()
    (models / "broken.pt").write_bytes(b"not a checkpoint")
    out = tmp_path / "ev"
    assert main(["evaluate", "--clips", "deepmimic/kick", "--seeds", "0", "--no-tune", "--no-progress",
                 "--models-dir", str(models), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "warning: lstm (broken.pt) left out" in captured.err
    doc = json.loads((out / "evaluate.json").read_text())
    assert "lstm (broken.pt)" in doc["config"]["left_out"]
    assert [r["method"] for r in doc["tables"]["mpjpe"]] == ["noisy", "bspline", "savgol", "des"]
    # Asked for explicitly, the same failure is an error.
    assert main(["evaluate", "--clips", "deepmimic/kick", "--seeds", "0", "--no-progress", "--out", str(out),
                 "--methods", f"lstm:checkpoint={models / 'broken.pt'}"]) == 2


def test_intervals_are_the_t_intervals_of_scipy_for_one_clip_and_combine_clips_as_strata() -> None:
    from scipy import stats

    from processing.evaluation.stats import stratified_mean_ci

    rng = np.random.default_rng(5)
    x = rng.normal(10, 2, 12)
    mean, low, high = stratified_mean_ci(x, ["a"] * 12, np.full(12, 100.0))
    ci = stats.ttest_1samp(x, 0).confidence_interval(0.95)
    assert mean == pytest.approx(x.mean()) and (low, high) == pytest.approx((ci.low, ci.high), rel=1e-12)
    y = x + rng.normal(0.5, 0.1, 12)  # paired: the interval of the differences is ttest_rel's
    ci = stats.ttest_rel(y, x).confidence_interval(0.95)
    assert stratified_mean_ci(y - x, ["a"] * 12, np.ones(12))[1:] == pytest.approx((ci.low, ci.high), rel=1e-12)
    # Two clips, one three times longer: the mean is frame-weighted; the clips' own levels add no spread.
    v = np.concatenate([x[:6], x[6:] + 100.0])
    w = np.array([300.0] * 6 + [100.0] * 6)
    mean, low, high = stratified_mean_ci(v, ["a"] * 6 + ["b"] * 6, w)
    assert mean == pytest.approx(np.sum(v * w) / np.sum(w))
    var = 0.75**2 * x[:6].var(ddof=1) / 6 + 0.25**2 * x[6:].var(ddof=1) / 6
    half = high - mean  # Welch-Satterthwaite's df lies between one clip's (5) and both clips' (10)
    assert half == pytest.approx(mean - low)
    assert stats.t.ppf(0.975, 10) * np.sqrt(var) <= half <= stats.t.ppf(0.975, 5) * np.sqrt(var)
    assert np.isnan(stratified_mean_ci(x[:2], ["a", "b"], np.ones(2))[1])


def test_a_clip_too_short_for_a_window_is_left_out_of_every_row_by_name(tmp_path, capsys) -> None:
    # A folder of three BVH clips, one cut to 12 frames: shorter than the 21-frame Savitzky-Golay window.
    lines = (REPO / "tests" / "data" / "bvh" / "walk.bvh").read_text().splitlines()
    motion = lines.index("MOTION")
    (tmp_path / "clips").mkdir()
    for name in ("walk.bvh", "walk_again.bvh"):
        (tmp_path / "clips" / name).write_text("\n".join(lines) + "\n")
    short = lines[:motion + 1] + ["Frames: 12", lines[motion + 2]] + lines[motion + 3:motion + 15]
    (tmp_path / "clips" / "short.bvh").write_text("\n".join(short) + "\n")
    out = tmp_path / "ev"
    code = main(["evaluate", "--clips", str(tmp_path / "clips" / "*.bvh"), "--part", "all", "--seeds", "0", "1",
                 "--no-progress", "--tile-seconds", "0", "--methods", "savgol:window_length=21,polyorder=4",
                 "gaussian:sigma=2",
                 "--out", str(out)])
    assert code == 0
    err = capsys.readouterr().err
    assert "short.bvh left out" in err and "window_length" in err
    doc = json.loads((out / "evaluate.json").read_text())
    assert list(doc["config"]["left_out_clips"]) == [str(tmp_path / "clips" / "short.bvh")]
    rows = doc["tables"]["methods"]
    assert {c["clip"] for r in rows for c in r["per_case"]} == {str(tmp_path / "clips" / n)
                                                                for n in ("walk.bvh", "walk_again.bvh")}
    # With only the short clip, nothing is left to compare: one line, exit 2.
    assert main(["evaluate", "--clips", str(tmp_path / "clips" / "short.bvh"), "--seeds", "0", "--no-progress",
                 "--methods", "savgol:window_length=21,polyorder=4", "--out", str(out)]) == 2
    assert "no clip is long enough for every method" in capsys.readouterr().err
