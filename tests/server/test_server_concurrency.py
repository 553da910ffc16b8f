"""Concurrent requests on one app (threads, a real connection pool): rankings stored exactly once."""

from __future__ import annotations

import threading

from server_helpers import driver_statements, start
from sqlalchemy import func, select

from server.assignment import set_ids_in_order
from server.db import get_session
from server.models import Participant, Ranking


def _together(n, fn):
    barrier = threading.Barrier(n)
    results = [None] * n

    def run(i):
        barrier.wait()
        results[i] = fn(i)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    return results


def test_same_ranking_from_many_tabs_is_stored_once(app, published):
    client = app.test_client()
    body, headers = start(client)
    url = f"/api/v1/participants/{body['participant_id']}/rankings/{set_ids_in_order(body['assignment'])[0]}"
    results = _together(8, lambda i: app.test_client().put(url, json={"ranking": list("BADCFE")},
                                                           headers=headers))
    assert [r.status_code for r in results] == [200] * 8
    assert sorted(r.get_json()["stored"] for r in results) == [False] * 7 + [True]
    with app.app_context():
        assert get_session().scalar(select(func.count()).select_from(Ranking)) == 1


def test_concurrent_starts_get_distinct_sequence_numbers(app, published):
    results = _together(8, lambda i: app.test_client().post("/api/v1/surveys/synthetic/participants", json={}))
    assert [r.status_code for r in results] == [201] * 8
    with app.app_context():
        seqs = sorted(get_session().scalars(select(Participant.sequence)).all())
    assert seqs == list(range(8))


def test_bodies_are_checked_before_any_query(app, client, published):
    """A malformed body is refused without a single SQL statement: nothing is parsed while a lock is held."""
    from server.db import get_engine

    body, headers = start(client)
    set_id = set_ids_in_order(body["assignment"])[0]
    with driver_statements(get_engine(app)) as statements:
        for method, url, raw in (
                ("PUT", f"/api/v1/participants/{body['participant_id']}/rankings/{set_id}", b'{"ranking": 1}'),
                ("PUT", f"/api/v1/participants/{body['participant_id']}/feedback", b"[" * 5000),
                ("POST", "/api/v1/surveys/synthetic/participants", b'{"prolific_pid": 7}'),
                ("POST", "/api/v1/surveys/synthetic/screenouts", b'{"reason": "x"}')):
            resp = client.open(url, method=method, data=raw, content_type="application/json", headers=headers)
            assert resp.status_code == 400, (url, resp.get_json())
        assert statements == []
        ok = client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{set_id}",
                        json={"ranking": list("ABCDEF")}, headers=headers)
        assert ok.status_code == 200 and statements, "the driver sees the queries of a valid request"
