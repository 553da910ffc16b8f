"""The report follows the study's design: any sections and criteria, 2..8 variants, what the data cannot serve."""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
from server_helpers import SQLITE_ONLY

from server import synthetic
from server.bundle import publish, read_bundle
from server.db import get_session
from server.report import build, design
from server.report.tidy import design_from_db, rows_from_db

CONFIG = Path(__file__).parent / "data" / "three_by_four.yaml"
# The builder's variant names of that config, and the order the report lists them in.
METHODS = ["ground_truth", "noisy", "savgol", "smooth_more"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The 3-section / 4-variant config built by the real builder (tests may import processing)."""
    from processing.stimuli import build_bundle, load_config

    out = tmp_path_factory.mktemp("three_by_four") / "bundle"
    build_bundle(load_config(CONFIG), out, cache=False)
    return out


def _publish(app, path: Path) -> tuple[dict, dict]:
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()
    return json.loads((path / "manifest.json").read_text()), json.loads((path / "key.json").read_text())


def _report(app, survey_id, **kwargs):
    with app.app_context():
        rows = rows_from_db(get_session(), survey_id)
        found = design_from_db(get_session(), survey_id)
    return build.compute(survey_id, rows, design=found, **kwargs), rows


def _prefer(order):
    """A ranker: the variants in ``order`` (best first) with a little noise, the same for every criterion."""
    quality = {v: -float(i) for i, v in enumerate(order)}

    def rank(rng, criterion, shown):
        scored = [(quality[v] + rng.gauss(0.0, 0.3), label) for label, v in shown]
        return [label for _, label in sorted(scored, reverse=True)]

    return rank


@SQLITE_ONLY
def test_three_sections_four_variants_through_the_api(app, client, admin_client, built):
    manifest, key = _publish(app, built)
    assert manifest["labels"] == ["A", "B", "C", "D"]
    synthetic.run_participants(client, "three_by_four", key, 12,
                               _prefer(["savgol", "ground_truth", "smooth_more", "noisy"]), seed=4)
    rep, rows = _report(app, "three_by_four", n_boot=300, seed=1)
    # Panels: each section's criterion x the priorities its sets carry, in the manifest's section order.
    assert list(rep.panels) == ["shaking/mpjpe", "shaking/aae", "weight/aae", "liking/mpjpe"]
    n_sets = {"shaking/mpjpe": 1, "shaking/aae": 1, "weight/aae": 1, "liking/mpjpe": 2}
    texts = {sec["section_id"]: sec["criterion"] for sec in manifest["sections"]}
    for label, result in rep.panels.items():
        assert result is not None and result.n_participants == 12 and result.n_sets == n_sets[label]
        assert result.methods == METHODS and result.spec.criterion == texts[result.spec.criterion_id]
        assert result.methods[int(np.argmin(result.mean_rank))] == "savgol"
        assert result.friedman_p < 0.001 and result.kendall_w > 0.8
        assert np.all((result.ci_low <= result.mean_rank) & (result.mean_rank <= result.ci_high))
        assert all(len(r) == 12 * n_sets[label] for r in result.ranks.values())
        assert result.posthoc.shape == result.wilcoxon.shape == (4, 4)
    assert rep.n_participants == 12 and rep.n_rows == 12 * 5 * 4
    assert [b["k_variants"] for b in rep.position] == [4] and rep.position[0]["positions"] == [1, 2, 3, 4]
    assert [c["criterion"] for c in rep.correlations] == ["shaking"] * 2 + ["weight"] * 2 + ["liking"] * 2
    # The only note: the server's quality checks flag these scripted participants (they fetch no stimulus).
    assert [n for n in rep.notes if "carry a quality flag and are kept" not in n] == []
    assert {r["criterion_id"] for r in rows} == {"shaking", "weight", "liking"}
    # The tables and the CSV name the panels of this design and nothing of the thesis's.
    assert [r["panel"] for r in rep.tables["friedman"]] == list(rep.panels)
    exported = admin_client.get("/admin/surveys/three_by_four/export.csv").get_data(as_text=True)
    parsed = list(csv.DictReader(io.StringIO(exported)))
    assert {(r["criterion_id"], r["criterion"]) for r in parsed} == {(k, v) for k, v in texts.items()}
    html = admin_client.get("/admin/surveys/three_by_four/report").get_data(as_text=True)
    for text in ("shaking/mpjpe", "liking/mpjpe", "Most to least believable weight.", "smooth_more"):
        assert text in html
    assert re.search(r"\bjitter\b|naturalness", html, re.IGNORECASE) is None  # "jitterlab" is the app's name
    assert rep.figures["panels.png"].startswith(b"\x89PNG")


@SQLITE_ONLY
def test_criterion_id_pools_sections_and_is_never_guessed(app, client, make_bundle):
    """Two sections with the criterion_id "smooth" are one panel; a section id containing "jitter" is not."""
    path, manifest, key = make_bundle(survey_id="pooled", sections=(("jitter-a", "A"), ("other", "B"),
                                                                     ("naturalness-b", "C")), priorities=(None,))
    manifest["sections"][0]["criterion_id"] = manifest["sections"][1]["criterion_id"] = "smooth"
    synthetic.write_bundle(path, manifest, key, {})
    _publish(app, path)
    synthetic.run_participants(client, "pooled", key, 4, _prefer(list(synthetic.VARIANTS)), seed=2)
    rep, rows = _report(app, "pooled", n_boot=50, with_figures=False)
    assert list(rep.panels) == ["smooth", "naturalness-b"]
    assert rep.panels["smooth"].n_sets == 4 and rep.panels["naturalness-b"].n_sets == 2
    assert {r["criterion_id"] for r in rows if r["section_id"] == "jitter-a"} == {"smooth"}


@SQLITE_ONLY
def test_two_variants_and_one_participant_are_said_not_hidden(app, client, make_bundle):
    path, _, key = make_bundle(survey_id="pair", variants=("noisy", "savgol"), priorities=(None,),
                               sections=(("smoothness", "Smoothness"),))
    _publish(app, path)
    synthetic.run_participants(client, "pair", key, 1, _prefer(["savgol", "noisy"]), seed=0)
    rep, _ = _report(app, "pair", n_boot=50)
    result = rep.panels["smoothness"]
    assert result.methods == ["noisy", "savgol"] and np.isnan(result.friedman_p)
    assert np.isnan(result.ci_low).all() and result.mean_rank.tolist() == [2.0, 1.0]
    assert any("1 participant in the statistics" in n for n in rep.notes)
    assert any("1 participant:" in n for n in result.notes)
    synthetic.run_participants(client, "pair", key, 8, _prefer(["savgol", "noisy"]), seed=1,
                               prolific_pids=[f"Q{i}" for i in range(8)])
    rep, _ = _report(app, "pair", n_boot=50, with_figures=False)
    result = rep.panels["smoothness"]
    assert any("two variants" in n and "Wilcoxon" in n for n in result.notes)
    assert "panel smoothness: " + result.notes[0] + "." in rep.notes
    # 9 participants all rank savgol first: the exact two-sided signed-rank p is 2 / 2**9.
    assert result.wilcoxon.loc["noisy", "savgol"] == pytest.approx(2 / 2 ** 9)
    assert result.kendall_w == pytest.approx(1.0)
    assert rep.tables["friedman"][0]["notes"] == result.notes[0]


def test_sets_with_other_variant_lists_get_their_own_panel():
    manifest, key, _ = synthetic.make_bundle(sets_per_panel=1, priorities=(None,))
    # Give the naturalness set four of the six variants: its ranks are out of 4, so it cannot join a panel of 6.
    st = manifest["sections"][0]["sets"][0]
    manifest["sections"][1]["criterion_id"] = "jitter"
    other = manifest["sections"][1]["sets"][0]
    keep = [s for s in other["stimuli"] if key["stimuli"][s["stimulus_id"]]["variant"] not in ("des", "lstm")]
    for s in other["stimuli"]:
        if s not in keep:
            del key["stimuli"][s["stimulus_id"]]
    other["stimuli"] = keep
    found = design.from_bundle(manifest, key)
    assert [p.label for p in found.panels] == ["jitter/4 variants: bspline+ground_truth+noisy+savgol",
                                               "jitter/6 variants: bspline+des+ground_truth+lstm+noisy+savgol"]
    assert st["set_id"] in key["sets"]


def test_design_of_the_thesis_has_its_four_panels():
    manifest, key, _ = synthetic.make_bundle(attention_check=True)
    found = design.from_bundle(manifest, key)
    assert [(p.criterion_id, p.priority) for p in found.panels] == [
        ("jitter", "mpjpe"), ("jitter", "aae"), ("naturalness", "mpjpe"), ("naturalness", "aae")]
    assert all(p.variants == tuple(sorted(synthetic.VARIANTS)) for p in found.panels)  # the check set left out
    assert found.analysis == design.Analysis()


def test_sets_without_ground_truth_are_said_to_have_no_metrics():
    manifest, key, _ = synthetic.make_bundle(sets_per_panel=1)
    key["sets"]["naturalness-aae-1"]["ground_truth"] = False
    for k in key["stimuli"].values():
        if k["set_id"] == "naturalness-aae-1":
            k["metrics"] = None
    found = design.from_bundle(manifest, key)
    assert found.no_truth == ("naturalness-aae-1",)
    rep = build.compute("synthetic", [], design=found, n_boot=10, with_figures=False)
    assert any(n.startswith("1 sets have real noise and no ground truth (naturalness-aae-1): no metrics")
               for n in rep.notes)
