"""The ranking PUT's database work, counted at the driver: two statements in one transaction, and what they store
reads back through the ORM exactly as the ORM itself would have stored it."""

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


def test_a_ranking_put_is_two_statements_in_one_transaction(app, client, published):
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
        # SQLite: BEGIN IMMEDIATE and COMMIT are statements too; psycopg sends them without a cursor
        assert _kinds(statements) == (["BEGIN IMMEDIATE", "SELECT", "INSERT", "COMMIT"] if sqlite
                                      else ["SELECT", "INSERT"])
        if not sqlite:
            assert "FOR UPDATE" in statements[0]  # a participant's writes are serialised
        statements.clear()
        same = client.put(url + second, json={"ranking": list("FEDCBA")}, headers=headers)
        assert same.status_code == 200 and same.get_json()["stored"] is False
        assert [k for k in _kinds(statements) if k in ("SELECT", "INSERT", "UPDATE")] == ["SELECT", "INSERT"]
        assert "COMMIT" not in _kinds(statements)  # nothing changed: nothing committed
    with app.app_context():
        row = get_session().scalars(select(Ranking).where(Ranking.set_id == second)).one()
        assert (row.ranking_json, row.seconds_on_set, row.loops_watched) == ('["F","E","D","C","B","A"]', 12.5, 3)
        assert (row.playback_fps, row.playback_hidden, row.playback_frames) == (59.5, False, 700)
        created = row.created_at if row.created_at.tzinfo else row.created_at.replace(tzinfo=dt.UTC)
        assert abs(dt.datetime.now(dt.UTC) - created) < dt.timedelta(minutes=5)
        assert row.updated_at == row.created_at
