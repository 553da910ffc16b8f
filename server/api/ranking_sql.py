"""The ranking PUT's statements, compiled once per engine and run on the pool's own DBAPI connection.

The PUT is the one request every participant sends per set, so its database work is kept to two statements in one
transaction (the participant row ``FOR UPDATE``, then one upsert) plus ``BEGIN IMMEDIATE`` on SQLite; on PostgreSQL,
for a participant the process has seen before, one statement in autocommit (one round trip: psycopg sends BEGIN and
COMMIT as round trips of their own, and each costs the server CPU time). SQLAlchemy
builds and compiles them (with the dialect's own bind processors, so the stored values are exactly what the ORM
stores); only their execution skips SQLAlchemy's per-call Connection and Session machinery, which was most of a
PUT's remaining CPU time. Database errors are raised as SQLAlchemy's wrapped ``DBAPIError`` (the app answers 503),
and the connection is discarded rather than pooled after one, as SQLAlchemy does for a disconnect.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, cast

from flask import current_app
from sqlalchemy import Engine, Table, bindparam, select
from sqlalchemy import cast as sql_cast
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.exc import DBAPIError
from sqlalchemy.sql import ClauseElement
from sqlalchemy.sql.compiler import SQLCompiler

from server.models import Participant, Ranking, Survey

_P, _R, _S = Participant.__table__.c, cast(Table, Ranking.__table__), Survey.__table__.c
VALUES = ("participant_pk", "set_id", "ranking_json", "seconds_on_set", "loops_watched", "playback_fps",
          "playback_hidden", "playback_frames", "seconds_shown", "speed", "created_at", "updated_at")


def _statements(dialect_name: str) -> dict[str, ClauseElement]:
    insert = postgresql.insert if dialect_name == "postgresql" else sqlite.insert

    def upserted(ins: Any) -> ClauseElement:
        # ON CONFLICT ... DO UPDATE ... WHERE the ranking changed, RETURNING id: a row comes back when this call
        # stored something (a new answer or a revision), none when the same answer was already stored.
        return ins.on_conflict_do_update(
            index_elements=["participant_pk", "set_id"],
            set_={name: ins.excluded[name] for name in VALUES[2:] if name != "created_at"},
            where=_R.c.ranking_json != ins.excluded.ranking_json).returning(_R.c.id)

    upsert = upserted(insert(_R).values({name: bindparam(name) for name in VALUES}))
    # PostgreSQL, for a participant this process knows already (its id, survey and assigned sets never change): the
    # whole PUT as one statement in autocommit, one round trip. The row lock and the token and completion checks
    # happen in it; a participant it does not find there (another token, completed, gone) gets no row, and so does
    # the same answer again: the full transaction then decides (and answers the canonical error).
    known = select(_P.id).where(_P.id == bindparam("participant_pk"), _P.token_sha256 == bindparam("digest"),
                                _P.completed_at.is_(None)).with_for_update().cte("known")
    # (typed: a NULL in a SELECT list would otherwise be text, not the column's type)
    single = upserted(insert(_R).from_select(list(VALUES), select(
        known.c.id, *[sql_cast(bindparam(n, type_=_R.c[n].type), _R.c[n].type) for n in VALUES[1:]])))
    return {
        "single": single,
        # FOR UPDATE serialises a participant's writes on PostgreSQL (SQLite holds the write lock from BEGIN).
        "participant": select(_P.id, _P.survey_id, _P.token_sha256, _P.assignment_json, _P.completed_at)
        .where(_P.participant_id == bindparam("pid")).with_for_update(),
        "stored": select(_R.c.ranking_json).where(_R.c.participant_pk == bindparam("participant_pk"),
                                                  _R.c.set_id == bindparam("set_id")),
        "upsert": upsert,
        "survey": select(_S.manifest_json, _S.key_json).where(_S.survey_id == bindparam("survey_id")),
    }


@dataclass(frozen=True)
class _Compiled:
    sql: str
    names: tuple[str, ...] | None  # positional paramstyle: the bind names in order; None: named parameters
    processors: Mapping[str, Callable[[Any], Any]]


def _compile(stmt: ClauseElement, engine: Engine) -> _Compiled:
    dialect = engine.dialect
    compiled = cast(SQLCompiler, stmt.compile(dialect=dialect))
    processors = {}
    for name, bind in compiled.binds.items():
        proc = bind.type.dialect_impl(dialect).bind_processor(dialect)
        if proc is not None:
            processors[name] = proc
    positions = compiled.positiontup
    return _Compiled(compiled.string, tuple(positions) if positions is not None else None, processors)


class Cursor:
    """A DBAPI cursor running the compiled statements by name; rows come back as plain tuples."""

    def __init__(self, connection: Any, cursor: Any, compiled: Mapping[str, _Compiled]) -> None:
        self.connection, self.cursor, self.compiled = connection, cursor, compiled

    def one(self, name: str, params: Mapping[str, Any], commit: bool = False) -> tuple | None:
        """The first row of statement ``name`` (None without one); ``commit``: the transaction ends with it."""
        c = self.compiled[name]
        values = {k: (c.processors[k](v) if k in c.processors else v) for k, v in params.items()}
        self.cursor.execute(c.sql, [values[k] for k in c.names] if c.names is not None else values)
        row = self.cursor.fetchone()  # (SQLite: a RETURNING statement must finish before COMMIT)
        if commit:
            self.connection.commit()
        return row


class RankingStatements:
    """The compiled statements of one engine and a transaction to run them in."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.sqlite = engine.dialect.name == "sqlite"
        self.single = engine.dialect.name == "postgresql"  # the one-statement PUT for known participants
        self.compiled = {name: _compile(stmt, engine) for name, stmt in _statements(engine.dialect.name).items()}
        self.dbapi_error: type[Exception] = engine.dialect.loaded_dbapi.Error

    def _wrapped(self, exc: Exception) -> BaseException:
        return DBAPIError.instance(None, None, exc, self.dbapi_error, dialect=self.engine.dialect)

    @contextlib.contextmanager
    def transaction(self, autocommit: bool = False) -> Iterator[Cursor]:
        """A write transaction (``BEGIN IMMEDIATE`` on SQLite): committed by ``Cursor.one(..., commit=True)``,
        else rolled back when the pooled connection is returned. ``autocommit`` (PostgreSQL): each statement is
        its own transaction, with no BEGIN and COMMIT round trips."""
        try:
            conn = self.engine.raw_connection()
        except self.dbapi_error as exc:  # the pool does not wrap a failed connect (a server down, a read-only dir)
            raise self._wrapped(exc) from exc
        cursor = None
        try:
            if autocommit:
                cast(Any, conn.dbapi_connection).autocommit = True
            cursor = conn.cursor()
            if self.sqlite:
                cursor.execute("BEGIN IMMEDIATE")
            yield Cursor(conn, cursor, self.compiled)
        except self.dbapi_error as exc:
            conn.invalidate(exc)  # a broken or locked connection is not pooled again
            raise self._wrapped(exc) from exc
        finally:
            if cursor is not None:
                with contextlib.suppress(self.dbapi_error):
                    cursor.close()
            if autocommit and conn.dbapi_connection is not None:
                with contextlib.suppress(self.dbapi_error):
                    conn.dbapi_connection.autocommit = False  # the pool hands out transactional connections
            conn.close()  # back to the pool, which rolls back whatever was not committed


def statements() -> RankingStatements:
    """The app's compiled ranking statements (built on first use, one set per engine)."""
    found = current_app.extensions.get("jitterlab_ranking_sql")
    if found is None:
        found = current_app.extensions["jitterlab_ranking_sql"] = RankingStatements(
            current_app.extensions["jitterlab_engine"])
    return cast(RankingStatements, found)
