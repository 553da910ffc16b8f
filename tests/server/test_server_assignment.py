"""Randomisation and counterbalancing: Fisher-Yates from recorded seeds, Latin squares, balance over participants."""

from __future__ import annotations

import collections
import itertools
import json
import random

import pytest
from scipy import stats
from server_helpers import start
from sqlalchemy import select

from server.assignment import balanced_latin_square_row, build_assignment, fisher_yates, order
from server.db import get_session
from server.models import Participant


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_williams_square_balances_positions_and_carry_over(n):
    period = n if n % 2 == 0 else 2 * n
    rows = [balanced_latin_square_row(n, r) for r in range(period)]
    assert all(sorted(r) == list(range(n)) for r in rows)
    for pos in range(n):
        assert collections.Counter(r[pos] for r in rows) == {c: period // n for c in range(n)}
    pairs = collections.Counter((r[i], r[i + 1]) for r in rows for i in range(n - 1))
    # Every ordered pair follows the other equally often: carry-over from one condition is balanced.
    assert len(pairs) == n * (n - 1) and len(set(pairs.values())) == 1


def test_fisher_yates_is_uniform_over_permutations():
    rng = random.Random(1)
    counts = collections.Counter(tuple(fisher_yates("abcd", rng)) for _ in range(24000))
    assert set(counts) == set(itertools.permutations("abcd"))
    assert stats.chisquare(list(counts.values())).pvalue > 0.001


def test_order_modes_reject_unknown():
    with pytest.raises(ValueError, match="counterbalance mode"):
        order([1, 2], "shuffle", 0, random.Random(0))


def test_assignment_is_recomputable_from_the_recorded_seed(app, client, published):
    manifest, _ = published
    for _ in range(3):
        start(client)
    with app.app_context():
        rows = get_session().scalars(select(Participant)).all()
    assert len({p.seed for p in rows}) == 3 and [p.sequence for p in rows] == [0, 1, 2]
    for p in rows:
        assert json.loads(p.assignment_json) == build_assignment(manifest, p.latin_row, p.seed)


def test_counterbalancing_balanced_over_many_participants(client, published):
    """latin_square sections, random sets: section order alternates; set and screen positions are uniform."""
    manifest, key = published
    n = 48
    section_first = collections.Counter()
    set_position = collections.Counter()
    variant_at_position = collections.Counter()
    for _ in range(n):
        body, _ = start(client)
        secs = body["assignment"]["sections"]
        section_first[secs[0]["section_id"]] += 1
        for sec in secs:
            for pos, st in enumerate(sec["sets"]):
                set_position[(st["set_id"], pos)] += 1
                for s in st["stimuli"]:
                    variant = key["stimuli"][s["url"].rsplit("/", 1)[1][:16]]["variant"]
                    variant_at_position[(variant, s["label"])] += 1
    # Two sections in a Williams design: exactly half the participants start with each.
    assert section_first == {"jitter": n // 2, "naturalness": n // 2}
    # Random set order (4 sets per section) and random screen positions: uniform within chance.
    table = [[set_position[(st["set_id"], pos)] for pos in range(4)]
             for sec in manifest["sections"] for st in sec["sets"]]
    assert stats.chisquare(sum(table, [])).pvalue > 0.001
    labels = manifest["labels"]
    variants = sorted({k["variant"] for k in key["stimuli"].values()})
    grid = [[variant_at_position[(v, lab)] for lab in labels] for v in variants]
    assert stats.chi2_contingency(grid).pvalue > 0.001
    assert sum(sum(r) for r in grid) == n * 8 * 6


def test_latin_square_sets_give_every_set_every_position(client, make_bundle, app):
    from server.bundle import publish, read_bundle
    path, manifest, _ = make_bundle(survey_id="ls", counterbalance={"sections": "fixed", "sets": "latin_square"})
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()
    counts = collections.Counter()
    firsts = set()
    for _ in range(8):  # 4 sets per section: a Williams square has 4 rows, twice over
        body, _ = start(client, survey_id="ls")
        firsts.add(body["assignment"]["sections"][0]["section_id"])
        for pos, st in enumerate(body["assignment"]["sections"][0]["sets"]):
            counts[(st["set_id"], pos)] += 1
    assert firsts == {"jitter"}  # fixed section order
    assert set(counts.values()) == {2} and len(counts) == 16
