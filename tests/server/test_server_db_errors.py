"""A database that cannot take a write answers 503 JSON (retry later), and the app recovers by itself.

The cause here is real: another process holds SQLite's write lock longer than the busy timeout. Read-only
directories, full disks and killed servers are exercised by the reliability tests (tests/reliability).
"""

from __future__ import annotations

import sqlite3

from server_helpers import start
from sqlalchemy.engine import make_url

from server import create_app
from server.assignment import set_ids_in_order


def _published_app(tmp_path, make_bundle):  # type: ignore[no-untyped-def]
    """An app on a SQLite file with a short busy timeout and a published bundle: (url, app, client, key)."""
    from server.bundle import publish, read_bundle
    from server.db import get_session

    url = f"sqlite:///{tmp_path / 'db.sqlite3'}"
    app = create_app({"TESTING": True, "DATABASE_URL": url, "SECRET_KEY": "x", "SQLITE_BUSY_TIMEOUT_MS": 200})
    path, _, key = make_bundle()
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()
    return url, app, app.test_client(), key


def test_locked_sqlite_gives_503_then_recovers(tmp_path, make_bundle):
    url, app, client, key = _published_app(tmp_path, make_bundle)
    body, headers = start(client)
    set_id = set_ids_in_order(body["assignment"])[0]
    put_url = f"/api/v1/participants/{body['participant_id']}/rankings/{set_id}"

    blocker = sqlite3.connect(make_url(url).database, isolation_level=None)
    blocker.execute("BEGIN EXCLUSIVE")
    try:
        resp = client.put(put_url, json={"ranking": list("ABCDEF")}, headers=headers)
        assert resp.status_code == 503
        assert resp.get_json()["error"]["code"] == "database_unavailable"
        assert resp.headers["Retry-After"] == "5"
        assert "Traceback" not in resp.get_data(as_text=True)
    finally:
        blocker.execute("ROLLBACK")
        blocker.close()
    resp = client.put(put_url, json={"ranking": list("ABCDEF")}, headers=headers)
    assert resp.status_code == 200 and resp.get_json()["stored"] is True
    state = client.get(f"/api/v1/participants/{body['participant_id']}", headers=headers).get_json()
    assert state["answered"] == {set_id: list("ABCDEF")}
    app.extensions["jitterlab_engine"].dispose()


def test_sqlite_runs_in_wal_mode(tmp_path):
    url = f"sqlite:///{tmp_path / 'wal.sqlite3'}"
    app = create_app({"TESTING": True, "DATABASE_URL": url, "SECRET_KEY": "x"})
    with app.extensions["jitterlab_engine"].connect() as conn:
        assert conn.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
        assert conn.exec_driver_sql("PRAGMA busy_timeout").scalar() == 15000
    app.extensions["jitterlab_engine"].dispose()


def test_reads_go_on_while_another_process_holds_the_write_lock(tmp_path, make_bundle):
    """GET requests read a WAL snapshot: a writer holding the lock does not block participants' downloads."""
    url, app, client, key = _published_app(tmp_path, make_bundle)
    body, headers = start(client)
    blocker = sqlite3.connect(make_url(url).database, isolation_level=None)
    blocker.execute("BEGIN IMMEDIATE")
    try:
        sid = next(iter(key["stimuli"]))
        assert client.get(f"/api/v1/stimuli/{sid}.glb").status_code == 200
        assert client.get(f"/api/v1/participants/{body['participant_id']}", headers=headers).status_code == 200
        assert client.post("/api/v1/surveys/synthetic/participants", json={}).status_code == 503
    finally:
        blocker.execute("ROLLBACK")
        blocker.close()
    app.extensions["jitterlab_engine"].dispose()
