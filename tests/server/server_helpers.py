"""Helpers shared by the server tests (a module of its own: `conftest` names clash across folders)."""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator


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
