"""The ranking PUT's database work, counted at the driver: two statements in one transaction (on PostgreSQL, for a
participant the process has seen, one statement in autocommit), and what they store reads back through the ORM
exactly as the ORM itself would have stored it."""

from __future__ import annotations

import datetime as dt

from server_helpers import driver_statements, start
from sqlalchemy import select

from server.assignment import set_ids_in_order
from server.db import get_engine, get_session
from server.models import Ranking


def _kinds(statements: list[str]) -> list[str]:
    return [" ".join(s.split()[:2]).upper() if s.upper().startswith("BEGIN") else s.split()[0].upper()
            for s in statements]


def test_a_ranking_put_is_at_most_two_statements_in_one_transaction(app, client, published):
    body, headers = start(client)
    pid = body["participant_id"]
    first, second = set_ids_in_order(body["assignment"])[:2]
    url = f"/api/v1/participants/{pid}/rankings/"
    # the first PUT of a worker also reads the survey's manifest once (kept for good: see the next PUTs)
    assert client.put(url + first, json={"ranking": list("ABCDEF")}, headers=headers).status_code == 200
    sqlite = get_engine(app).dialect.name == "sqlite"
    with driver_statements(get_engine(app)) as statements:
        new = client.put(url + second, json={"ranking": list("FEDCBA"), "seconds_on_set": 12.5, "loops_watched": 3,
                                             "playback": {"fps": 59.5, "hidden": False, "frames": 700}},
                         headers=headers)
        assert new.status_code == 200 and new.get_json()["stored"] is True
        # SQLite: BEGIN IMMEDIATE and COMMIT are statements too. PostgreSQL: the participant is known from the
        # first PUT, so the row lock, the token check and the upsert are one statement, in autocommit
        assert _kinds(statements) == (["BEGIN IMMEDIATE", "SELECT", "INSERT", "COMMIT"] if sqlite else ["WITH"])
        if not sqlite:
            assert "FOR UPDATE" in statements[0] and "INSERT INTO rankings" in statements[0]
        statements.clear()
        same = client.put(url + second, json={"ranking": list("FEDCBA")}, headers=headers)
        assert same.status_code == 200 and same.get_json()["stored"] is False
        # the same answer again stores nothing (PostgreSQL: the one statement returns no row, the full path decides)
        assert [k for k in _kinds(statements) if k in ("SELECT", "INSERT", "UPDATE", "WITH")] == \
            (["SELECT", "INSERT"] if sqlite else ["WITH", "SELECT", "INSERT"])
    with app.app_context():
        row = get_session().scalars(select(Ranking).where(Ranking.set_id == second)).one()
        assert (row.ranking_json, row.seconds_on_set, row.loops_watched) == ('["F","E","D","C","B","A"]', 12.5, 3)
        assert (row.playback_fps, row.playback_hidden, row.playback_frames) == (59.5, False, 700)
        created = row.created_at if row.created_at.tzinfo else row.created_at.replace(tzinfo=dt.UTC)
        assert abs(dt.datetime.now(dt.UTC) - created) < dt.timedelta(minutes=5)
        assert row.updated_at == row.created_at


def test_a_known_participant_still_needs_its_current_token(app, client, published):
    """A resume issues a new token (only its hash is stored): the old one is refused even for a participant whose
    row the process keeps, the new one stores, and a completed participant cannot change an answer."""
    body, old = start(client, prolific_pid="known-1", session_id="session-1")
    pid = body["participant_id"]
    sets = set_ids_in_order(body["assignment"])
    url = f"/api/v1/participants/{pid}/rankings/"
    assert client.put(url + sets[0], json={"ranking": list("ABCDEF")}, headers=old).get_json()["stored"] is True
    resumed = client.post("/api/v1/surveys/synthetic/participants",
                          json={"prolific_pid": "known-1", "session_id": "session-1"})
    assert resumed.status_code == 200 and resumed.get_json()["participant_id"] == pid
    new = {"Authorization": f"Bearer {resumed.get_json()['token']}"}
    refused = client.put(url + sets[1], json={"ranking": list("ABCDEF")}, headers=old)
    assert refused.status_code == 403 and refused.get_json()["error"]["code"] == "invalid_token"
    for set_id in sets:
        assert client.put(url + set_id, json={"ranking": list("BACDEF")}, headers=new).status_code == 200
    assert client.post(f"/api/v1/participants/{pid}/complete", headers=new).status_code == 200
    late = client.put(url + sets[0], json={"ranking": list("FEDCBA")}, headers=new)
    assert late.status_code == 409 and late.get_json()["error"]["code"] == "already_completed"
    assert client.put(url + sets[0], json={"ranking": list("BACDEF")}, headers=new).get_json()["stored"] is False
    unassigned = client.put(url + "not-a-set", json={"ranking": list("ABCDEF")}, headers=new)
    assert unassigned.status_code == 404 and unassigned.get_json()["error"]["code"] == "set_not_assigned"
    with app.app_context():
        rows = get_session().scalars(select(Ranking.ranking_json)).all()  # this test's participant only
    assert sorted(rows) == ['["B","A","C","D","E","F"]'] * len(sets)
