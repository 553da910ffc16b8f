"""The database engine, one session per request, and migrations (plain Alembic, scripts in server/migrations).

SQLite runs in WAL mode with a busy timeout, and a request that may write takes the write lock at ``BEGIN``
(``BEGIN IMMEDIATE``): several gunicorn workers then queue for the lock instead of failing with "database is
locked" when two readers try to upgrade to writers at once. GET requests begin deferred and read in parallel,
and so does a write request inside :func:`reading` (the login reads the password hash that way, then checks it
with no transaction open). Bodies are parsed before the first query, so nothing slow runs while the write lock
is held. PostgreSQL needs nothing special; row locks serialise the few hot rows.
"""

from __future__ import annotations

import contextlib
import fcntl
from collections.abc import Iterator
from pathlib import Path

from flask import Flask, Response, current_app, g, has_request_context, request
from sqlalchemy import Engine, create_engine, event, text
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker

MIGRATIONS_DIR = Path(__file__).resolve().parent / "migrations"


def make_engine(url: str, busy_timeout_ms: int = 15000) -> Engine:
    """An engine for ``url``; SQLite files get their directory created and the pragmas set on every connection."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite":
        # No pool_pre_ping: it costs a round trip on every request. A connection that died with a restarted server
        # fails its request with a disconnect error (503, retried by the client), and SQLAlchemy then discards
        # every pooled connection of that generation, so the next requests get fresh ones.
        return create_engine(url, future=True)
    if parsed.database and parsed.database != ":memory:":
        Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
    engine = create_engine(url, connect_args={"timeout": busy_timeout_ms / 1000}, future=True)

    @event.listens_for(engine, "connect")
    def _sqlite_pragmas(dbapi_conn, _record):
        # Let us issue BEGIN ourselves (pysqlite's implicit BEGIN is deferred and cannot be made IMMEDIATE).
        dbapi_conn.isolation_level = None
        cur = dbapi_conn.cursor()
        cur.execute(f"PRAGMA busy_timeout = {int(busy_timeout_ms)}")
        cur.execute("PRAGMA journal_mode = WAL")
        # NORMAL in WAL mode survives a killed process (only a power cut can lose the last commits).
        cur.execute("PRAGMA synchronous = NORMAL")
        cur.execute("PRAGMA foreign_keys = ON")
        cur.close()

    @event.listens_for(engine, "begin")
    def _sqlite_begin(conn):
        # Requests that read only (GET: stimuli, resume, dashboards) never write, so they begin deferred and
        # run in parallel on WAL snapshots; everything else takes the write lock up front.
        read_only = has_request_context() and not g.get("jitterlab_write", False) and (
            request.method in ("GET", "HEAD", "OPTIONS") or g.get("jitterlab_read_only", False))
        conn.exec_driver_sql("BEGIN" if read_only else "BEGIN IMMEDIATE")

    return engine


def init_app(app: Flask) -> None:
    engine = make_engine(app.config["DATABASE_URL"], app.config["SQLITE_BUSY_TIMEOUT_MS"])
    app.extensions["jitterlab_engine"] = engine
    app.extensions["jitterlab_sessionmaker"] = sessionmaker(engine, expire_on_commit=False, future=True)
    app.teardown_appcontext(_close_session)


def get_engine(app: Flask | None = None) -> Engine:
    return (app or current_app).extensions["jitterlab_engine"]


def get_session() -> Session:
    """The request's session, opened on first use and closed (rolled back if uncommitted) at teardown."""
    if "db_session" not in g:
        g.db_session = current_app.extensions["jitterlab_sessionmaker"]()
    return g.db_session


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Transactions begun inside the block begin deferred on SQLite (they only read; no write lock)."""
    if not has_request_context():
        yield
        return
    before = g.get("jitterlab_read_only", False)
    g.jitterlab_read_only = True
    try:
        yield
    finally:
        g.jitterlab_read_only = before


@contextlib.contextmanager
def writing() -> Iterator[None]:
    """Transactions begun inside the block take SQLite's write lock at BEGIN, even in a GET request (a deferred
    transaction that reads and then writes fails at once when another worker wrote in between)."""
    g.jitterlab_write = True
    try:
        yield
    finally:
        g.jitterlab_write = False


@contextlib.contextmanager
def reading() -> Iterator[Session]:
    """The request's session for reads only: on SQLite it begins deferred (no write lock), and the transaction
    ends when the block does, so slow work after it (a password check) holds nothing."""
    session = get_session()
    session.rollback()  # a transaction that began earlier in the request (IMMEDIATE on SQLite) ends here
    with deferred():
        try:
            yield session
        finally:
            session.rollback()


def end_request_transaction(response: Response) -> Response:
    """``after_request``: views commit what they keep, so whatever is still open is ended here, before other
    ``after_request`` work (the rate limiter's counters) needs the database; teardown would only do it later."""
    session = g.get("db_session")
    if session is not None:
        session.rollback()
    return response


def _close_session(_exc: BaseException | None) -> None:
    session = g.pop("db_session", None)
    if session is not None:
        session.close()


@contextlib.contextmanager
def _migration_lock(engine: Engine) -> Iterator[None]:
    """Serialise concurrent ``upgrade`` calls (several gunicorn workers start at once on a fresh database)."""
    url = engine.url
    if url.get_backend_name() == "sqlite":
        db = url.database or ""
        lock_path = Path(db + ".migrate-lock") if db and db != ":memory:" else None
        if lock_path is None:
            yield
            return
        with open(lock_path, "a+") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)
        return
    with engine.connect() as conn:
        # An arbitrary constant key: "jitterlab migrations".
        conn.execute(text("SELECT pg_advisory_lock(740158)"))
        conn.commit()
        try:
            yield
        finally:
            conn.execute(text("SELECT pg_advisory_unlock(740158)"))
            conn.commit()


def upgrade(engine: Engine) -> None:
    """Bring the schema to the newest migration (``alembic upgrade head``); a no-op when already there."""
    from alembic import command
    from alembic.config import Config

    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS_DIR))
    cfg.set_main_option("sqlalchemy.url", engine.url.render_as_string(hide_password=False).replace("%", "%%"))
    with _migration_lock(engine):
        cfg.attributes["engine"] = engine
        command.upgrade(cfg, "head")
