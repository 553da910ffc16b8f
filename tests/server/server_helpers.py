"""Helpers shared by the server tests (a module of its own: `conftest` names clash across folders)."""

from __future__ import annotations

import contextlib
import re
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import pytest

# For tests of what is computed from the stored rows (the report's statistics, figures and exclusions; pages that
# read no answers): SQLite alone. test_server_report_sources.py shows both databases give the report the same rows.
SQLITE_ONLY = pytest.mark.parametrize("database_url", ["sqlite"], indirect=True)

TABLES = ("report_cache", "rankings", "stimulus_fetches", "rate_limits", "screenouts", "participants", "stimuli",
          "surveys", "researchers")


def copy_sqlite(template: Path, path: Path) -> str:
    """A copy of the migrated SQLite ``template`` at ``path`` (SQLite's backup API: the WAL's pages included); its
    URL. Each test starts on its own database at head; create_app's upgrade then finds nothing to do."""
    with contextlib.closing(sqlite3.connect(template)) as src, contextlib.closing(sqlite3.connect(path)) as dst:
        src.backup(dst)
    return f"sqlite:///{path}"


def emptied_postgres(url: str) -> str:
    """``url`` with every table of the session's one migrated database emptied (much faster than a database per
    test)."""
    from sqlalchemy import create_engine, text

    engine = create_engine(url)
    with engine.begin() as conn:
        if conn.execute(text("SELECT to_regclass('public.rankings')")).scalar():
            conn.execute(text(f"TRUNCATE {', '.join(TABLES)} RESTART IDENTITY CASCADE"))
    engine.dispose()
    return url


def csrf_token(html: str) -> str:
    match = re.search(r'name="csrf_token" type="hidden" value="([^"]+)"', html)
    if match is None:
        raise AssertionError("no CSRF token in the form")
    return match.group(1)


def start(client, survey_id="synthetic", **ids):
    resp = client.post(f"/api/v1/surveys/{survey_id}/participants", json=ids)
    assert resp.status_code == 201, resp.get_data(as_text=True)
    body = resp.get_json()
    return body, {"Authorization": f"Bearer {body['token']}"}


@contextlib.contextmanager
def driver_statements(engine) -> Iterator[list[str]]:
    """Every statement the database driver runs while the block runs, however it was issued (through SQLAlchemy
    or on the pool's raw DBAPI connection): sqlite3's trace callback (which also sees BEGIN and COMMIT), or a
    psycopg cursor class that notes each ``execute`` (psycopg sends BEGIN and COMMIT itself, not through one).
    The pool is emptied first, so every connection the block uses is a new, traced one."""
    import psycopg
    from sqlalchemy import event

    seen: list[str] = []

    class Noting(psycopg.Cursor):
        def execute(self, query, params=None, **kw):  # type: ignore[no-untyped-def, override]
            seen.append(str(query))
            return super().execute(query, params, **kw)

    def trace(dbapi_conn, _record) -> None:  # type: ignore[no-untyped-def]
        if engine.dialect.name == "sqlite":
            dbapi_conn.set_trace_callback(seen.append)
        else:
            dbapi_conn.cursor_factory = Noting

    engine.dispose()
    event.listen(engine, "connect", trace)
    try:
        yield seen
    finally:
        event.remove(engine, "connect", trace)
        engine.dispose()
