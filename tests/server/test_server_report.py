"""The report on seeded synthetic response sets with known answers, through the real API and database."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
from server_helpers import SQLITE_ONLY

from server import synthetic
from server.db import get_session
from server.report import build
from server.report.tidy import design_from_db, from_csv, rows_from_db, to_csv


def _rows(app, survey_id="synthetic"):
    with app.app_context():
        return rows_from_db(get_session(), survey_id)


def _report(app, survey_id="synthetic", rows=None, **kwargs):
    """The report as the admin page computes it: the stored rows on the published bundle's design."""
    with app.app_context():
        design = design_from_db(get_session(), survey_id)
    return build.compute(survey_id, _rows(app, survey_id) if rows is None else rows, design=design, **kwargs)


def _always_first(best):
    """A ranker: ``best`` first, the rest in a random order (the known answer)."""
    def rank(rng, criterion, shown):
        rest = [label for label, variant in shown if variant != best]
        rng.shuffle(rest)
        return [label for label, variant in shown if variant == best] + rest
    return rank


def _random_ranker(rng, criterion, shown):
    labels = [label for label, _ in shown]
    rng.shuffle(labels)
    return labels


@SQLITE_ONLY
def test_method_always_ranked_first_comes_out_first(app, client, published):
    _, key = published
    synthetic.run_participants(client, "synthetic", key, 20, _always_first("bspline"), seed=3)
    rep = _report(app, n_boot=500, seed=0)
    assert rep.n_participants == 20
    for result in rep.panels.values():
        assert result is not None and result.n_participants == 20 and result.n_sets == 2
        i = result.methods.index("bspline")
        assert result.mean_rank[i] == 1.0 and np.all(np.delete(result.mean_rank, i) > 2.0)
        assert result.friedman_p < 0.001 and result.kendall_w > 0.3
        assert result.ci_low[i] == result.ci_high[i] == 1.0
        others = [m for m in result.methods if m != "bspline"]
        assert all(result.posthoc.loc["bspline", m] < 0.05 for m in others)
        assert all(result.wilcoxon.loc["bspline", m] < 0.05 for m in others)
        assert np.all(result.ranks["bspline"] == 1)
    assert rep.position[0]["p"] > 0.001
    assert list(rep.panels) == ["jitter/mpjpe", "jitter/aae", "naturalness/mpjpe", "naturalness/aae"]


@SQLITE_ONLY
def test_no_effect_gives_no_significant_difference(app, client, published):
    _, key = published
    synthetic.run_participants(client, "synthetic", key, 30, _random_ranker, seed=11)
    rep = _report(app, n_boot=500, seed=0)
    covered = 0
    for result in rep.panels.values():
        assert result.friedman_p > 0.01 and result.kendall_w < 0.15
        covered += int(((result.ci_low <= 3.5) & (result.ci_high >= 3.5)).sum())
    # 95 % CIs of 24 mean ranks should mostly cover the no-effect value 3.5 (about 23 expected; a CI that
    # ignored the participant-level variance, or a biased mean, would miss most of them).
    assert covered >= 19
    assert rep.position[0]["p"] > 0.01


@SQLITE_ONLY
def test_position_bias_is_detected(app, client, published):
    _, key = published

    def lazy(rng, criterion, shown):  # ranks by screen position: A first
        return [label for label, _ in shown]

    synthetic.run_participants(client, "synthetic", key, 12, lazy, seed=5)
    rep = _report(app, n_boot=100, with_figures=False)
    assert len(rep.position) == 1 and rep.position[0]["k_variants"] == 6
    assert rep.position[0]["p"] < 0.001 and rep.position[0]["mean_rank"] == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    # Randomised positions keep the methods' mean ranks near 3.5 despite the bias.
    for result in rep.panels.values():
        assert np.all(np.abs(result.mean_rank - 3.5) < 1.5)


@SQLITE_ONLY
def test_metrics_predict_perception_when_people_see_the_error(app, client, published):
    """Rank by the stimulus's own MPJPE (plus noise): Spearman rho must be strongly positive."""
    _, key = published
    quality = {c: {} for c in ("jitter", "naturalness")}

    def by_metric(rng, criterion, shown):
        scored = []
        for label, url_variant in shown:
            scored.append((rng.gauss(0, 1.0), label, url_variant))
        return [label for _, label, _ in sorted(scored)]

    # The ranker only sees variants; map them to their mean metric via the key instead.
    mean_metric = {}
    for k in key["stimuli"].values():
        mean_metric.setdefault(k["variant"], []).append(k["metrics"]["mpjpe_mm"])
    for c in quality:
        quality[c] = {v: -float(np.mean(m)) / 5 for v, m in mean_metric.items()}
    synthetic.run_participants(client, "synthetic", key, 10, synthetic.thurstone_ranker(quality), seed=2)
    rep = _report(app, n_boot=100, with_figures=False)
    for c in rep.correlations:
        assert c["n_stimuli"] == 24 and c["spearman_rho"] > 0.7 and c["p"] < 0.001


@SQLITE_ONLY
def test_csv_round_trip_gives_the_same_report(app, client, admin_client, published):
    _, key = published
    synthetic.run_participants(client, "synthetic", key, 8, synthetic.thurstone_ranker(synthetic.THESIS_LIKE))
    exported = admin_client.get("/admin/surveys/synthetic/export.csv").get_data(as_text=True)
    parsed = from_csv(exported)
    assert parsed == _rows(app)
    assert to_csv(parsed) == exported
    a = _report(app, rows=parsed, n_boot=200, seed=4, with_figures=False)
    b = _report(app, n_boot=200, seed=4, with_figures=False)
    assert build.files(a) == build.files(b)  # byte-identical tables (figures: see the zip test)
    # Without its bundle a CSV still gives the same panels (criteria in alphabetical order) and says so.
    alone = build.compute("synthetic", parsed, n_boot=200, seed=4, with_figures=False)
    assert list(alone.panels) == list(a.panels)
    assert alone.tables["mean_ranks"] == a.tables["mean_ranks"]
    assert any("design read from the responses alone" in n for n in alone.notes)


def test_from_csv_names_the_problem():
    with pytest.raises(ValueError, match="expected the columns"):
        from_csv("a,b\n1,2\n")


def test_report_page_and_zip(admin_client, client, published):
    _, key = published
    synthetic.run_participants(client, "synthetic", key, 6, synthetic.thurstone_ranker(synthetic.THESIS_LIKE))
    page = admin_client.get("/admin/surveys/synthetic/report")
    assert page.status_code == 200
    html = page.get_data(as_text=True)
    for text in ("Friedman", "Kendall", "Nemenyi", "bootstrap", "Position bias", "data:image/svg+xml"):
        assert text in html
    first = admin_client.get("/admin/surveys/synthetic/report.zip")
    second = admin_client.get("/admin/surveys/synthetic/report.zip")
    assert first.data == second.data  # reproducible archive
    names = zipfile.ZipFile(io.BytesIO(first.data)).namelist()
    for name in ("figures/panels.png", "figures/panels.svg", "figures/position_bias.svg",
                 "figures/metric_correlation.png", "tables/friedman.csv", "tables/mean_ranks.csv",
                 "tables/posthoc.csv", "tables/responses.csv", "tables/metric_correlation.csv",
                 "tables/attention_checks.csv", "report.html"):
        assert f"synthetic-report/{name}" in names


@SQLITE_ONLY
def test_report_with_no_answers(app, published):
    rep = _report(app, n_boot=10)
    assert rep.n_participants == 0 and len(rep.panels) == 4 and all(r is None for r in rep.panels.values())
    assert "panel jitter/mpjpe: no answers yet." in rep.notes
    assert rep.figures["panels.png"].startswith(b"\x89PNG")


@SQLITE_ONLY
def test_attention_checks_are_counted_and_kept_out_of_the_statistics(app, client, make_bundle):
    from server.bundle import publish, read_bundle
    path, _, key = make_bundle(survey_id="checked", attention_check=True)
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()

    careful_checks = []

    def careless_every_other(rng, criterion, shown):
        labels = [label for label, _ in shown]
        careless = rng.random() < 0.5
        if any(v == "broken" for _, v in shown):
            careful_checks.append(not careless)
        if careless:
            rng.shuffle(labels)
            broken = [label for label, variant in shown if variant == "broken"]
            if broken and labels[-1] == broken[0]:  # make a careless answer really miss the check
                labels.insert(0, labels.pop())
            return labels
        return _always_first("bspline")(rng, criterion, [(lab, v) for lab, v in shown if v != "broken"]) + \
            [lab for lab, v in shown if v == "broken"]

    synthetic.run_participants(client, "checked", key, 10, careless_every_other, seed=1)
    rep = _report(app, "checked", n_boot=50, with_figures=False)
    checks = rep.tables["attention_checks"]
    assert len(checks) == 10 and all(c["checks"] == 1 for c in checks)
    passed = sum(c["passed"] for c in checks)
    assert passed == sum(careful_checks) and 0 < passed < 10
    jitter_mpjpe = rep.panels["jitter/mpjpe"]
    assert jitter_mpjpe.n_sets == 2 and "broken" not in jitter_mpjpe.methods
