"""Agreement per set and each participant's consistency, on synthetic participants through the real API."""

from __future__ import annotations

import numpy as np
import pytest
from server_helpers import SQLITE_ONLY

from server import synthetic
from server.bundle import publish, read_bundle
from server.db import get_session
from server.report import agreement, build
from server.report.tidy import design_from_db, rows_from_db

UNJUDGEABLE = "jitter-mpjpe-1"


def _random(rng, criterion, shown):
    labels = [label for label, _ in shown]
    rng.shuffle(labels)
    return labels


def _published_with_a_repeat(app, make_bundle):
    """The thesis-like synthetic survey where set naturalness-aae-2 shows exactly the stimuli of -aae-1."""
    path, manifest, key = make_bundle(survey_id="agree")
    first = {k["variant"]: k for k in key["stimuli"].values() if k["set_id"] == "naturalness-aae-1"}
    for k in key["stimuli"].values():
        if k["set_id"] == "naturalness-aae-2":
            k["metrics"] = dict(first[k["variant"]]["metrics"])
    synthetic.write_bundle(path, manifest, key, {})
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()
    return key


@SQLITE_ONLY
def test_unjudgeable_set_and_random_participants_become_visible(app, client, make_bundle):
    key = _published_with_a_repeat(app, make_bundle)
    careful = synthetic.thurstone_ranker(synthetic.THESIS_LIKE, noise_sd=0.3)
    # Nobody can tell the variants of one set apart: everyone ranks it at random.
    good = synthetic.run_participants(client, "agree", key, 10, careful, seed=1, by_set={UNJUDGEABLE: _random})
    bad = synthetic.run_participants(client, "agree", key, 3, _random, seed=2, prolific_pids=["R0", "R1", "R2"])
    with app.app_context():
        rows = rows_from_db(get_session(), "agree")
        found = design_from_db(get_session(), "agree")
    rep = build.compute("agree", rows, n_boot=400, seed=0, design=found, with_figures=False)

    by_set = {r["set_id"]: r for r in rep.set_agreement}
    assert len(by_set) == 8 and all(r["n_participants"] == 13 and r["k_variants"] == 6 for r in by_set.values())
    for set_id, r in by_set.items():
        assert r["ci95_low"] <= r["kendall_w"] <= r["ci95_high"]
        assert r["panel"] == "/".join(set_id.split("-")[:2])
        if set_id != UNJUDGEABLE:
            assert r["kendall_w"] > 0.3 and r["beyond_chance"] and r["p"] < 0.01
    # Under no agreement W has mean 1 / m (here 0.077) and its Friedman p is uniform.
    assert by_set[UNJUDGEABLE]["kendall_w"] < 0.3 and by_set[UNJUDGEABLE]["p"] > 0.001
    assert by_set[UNJUDGEABLE]["ci95_low"] < 0.1

    people = {r["participant_id"]: r for r in rep.consistency}
    assert len(people) == 13 and all(r["n_sets"] == 8 for r in people.values())
    for body in good:
        r = people[body["participant_id"]]
        assert r["mean_rho_with_panel"] > 0.6 and r["p_random"] < 1e-4 and r["like_random"] is False
        # The repeated set: a careful participant orders it much as the first time.
        assert r["n_repeats"] == 1 and r["repeat_rho"] > 0.2
    worst_careful = min(people[b["participant_id"]]["mean_rho_with_panel"] for b in good)
    for body in bad:
        r = people[body["participant_id"]]
        assert r["mean_rho_with_panel"] < worst_careful and r["p_random"] > 0.001
        assert r["like_random"] == (r["p_random"] >= 0.05)
    flagged = [pid for pid, r in people.items() if r["like_random"]]
    if flagged:
        assert any(f"{len(flagged)} of 13 participants ranked no closer" in n for n in rep.notes)
    assert {r["set_id"] for r in rep.tables["set_agreement"]} == set(by_set)
    assert rep.tables["participant_consistency"][0].keys() >= {"participant_id", "mean_rho_with_panel",
                                                               "p_random", "repeat_rho"}


def test_w_interval_is_the_bootstrap_over_participants():
    perfect = np.tile(np.arange(1.0, 5.0), (6, 1))
    assert agreement.w_interval(perfect, 200, 0) == (1.0, 1.0)
    assert all(np.isnan(agreement.w_interval(perfect[:2], 200, 0)))
    rng = np.random.default_rng(0)
    noisy = np.argsort(np.arange(6) + rng.normal(0, 2.0, (40, 6)), axis=1).argsort(axis=1) + 1.0
    low, high = agreement.w_interval(noisy, 2000, 1)
    w = float(agreement.kendall_w(noisy))
    assert low < w < high and high - low < 0.3
    assert agreement.w_interval(noisy, 2000, 1) == pytest.approx((low, high))
