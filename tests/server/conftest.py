"""Fixtures: a PostgreSQL cluster per session, ``app``/``client`` on a fresh database of each kind, a synthetic
bundle (docs/contracts.md section 3 layout) and a logged-in researcher client."""

from __future__ import annotations

import pytest
from pg_cluster import Cluster, PostgresUnavailable
from server_helpers import copy_sqlite, csrf_token, emptied_postgres

from server import create_app, synthetic
from server.bundle import publish, read_bundle
from server.db import get_session, make_engine, upgrade


@pytest.fixture(scope="session")
def postgres_url():
    try:
        with Cluster() as cluster:
            yield cluster.url
    except PostgresUnavailable as exc:
        pytest.fail(str(exc), pytrace=False)


@pytest.fixture(scope="session")
def migrated_sqlite(tmp_path_factory):
    """A SQLite file migrated to head once per session by the server's own ``upgrade`` (Alembic)."""
    path = tmp_path_factory.mktemp("sqlite-template") / "template.sqlite3"
    engine = make_engine(f"sqlite:///{path}")
    upgrade(engine)
    engine.dispose()
    return path


@pytest.fixture(params=["sqlite", "postgres"])
def database_url(request, tmp_path, migrated_sqlite):
    """A fresh database of each kind. Tests of what is computed from the stored rows, whatever stored them, take
    SQLite alone (``SQLITE_ONLY``); test_server_report_sources.py shows that both give the report the same rows."""
    if request.param == "sqlite":
        return copy_sqlite(migrated_sqlite, tmp_path / "test.sqlite3")
    return emptied_postgres(request.getfixturevalue("postgres_url"))


@pytest.fixture
def web_dist(tmp_path):
    dist = tmp_path / "dist"
    (dist / "assets").mkdir(parents=True)
    (dist / "index.html").write_text("<!doctype html><title>jitterlab app</title><div id=root></div>")
    (dist / "assets" / "app.js").write_text("console.log('app')")
    return dist


@pytest.fixture
def app(database_url, web_dist):
    app = create_app({"TESTING": True, "DATABASE_URL": database_url, "SECRET_KEY": "test-secret",
                      "WEB_DIST": str(web_dist), "REPORT_BOOTSTRAP": 300,
                      "RATELIMIT_ENABLED": False, "REPORT_WAIT_S": 600})
    yield app
    app.extensions["jitterlab_engine"].dispose()


@pytest.fixture
def client(app):
    return app.test_client()


@pytest.fixture
def make_bundle(tmp_path):
    """``make_bundle(**kwargs) -> (path, manifest, key)``: a synthetic bundle written in tmp_path."""
    counter = iter(range(1000))

    def make(**kwargs):
        manifest, key, blobs = synthetic.make_bundle(**kwargs)
        path = synthetic.write_bundle(tmp_path / f"bundle-{next(counter)}", manifest, key, blobs)
        return path, manifest, key

    return make


@pytest.fixture
def published(app, make_bundle):
    """The default synthetic survey ("synthetic"), published: ``(manifest, key)``."""
    path, manifest, key = make_bundle()
    with app.app_context():
        session = get_session()
        publish(session, read_bundle(path))
        session.commit()
    return manifest, key


@pytest.fixture
def admin_client(app):
    from server.admin.auth import create_researcher

    with app.app_context():
        create_researcher(get_session(), "alice", "correct horse")
    client = app.test_client()
    token = csrf_token(client.get("/admin/login").get_data(as_text=True))
    resp = client.post("/admin/login", data={"username": "alice", "password": "correct horse",
                                             "csrf_token": token})
    assert resp.status_code == 302, resp.get_data(as_text=True)
    return client
