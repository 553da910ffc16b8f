"""Shared by the server commands: a migrated database session from DATABASE_URL (server imported lazily)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sqlalchemy.orm import Session


@contextlib.contextmanager
def migrated_session() -> Iterator[Session]:
    """A SQLAlchemy session on ``DATABASE_URL`` (default: the instance folder's jitterlab.sqlite3), schema at head."""
    from sqlalchemy.exc import OperationalError
    from sqlalchemy.orm import Session

    from server.config import default_database_url
    from server.db import make_engine, upgrade

    url = default_database_url()
    engine = make_engine(url)
    safe = engine.url.render_as_string(hide_password=True)
    try:
        upgrade(engine)
        with Session(engine, expire_on_commit=False) as session:
            yield session
    except OperationalError as exc:
        raise ValueError(f"DATABASE_URL={safe}: cannot use the database ({exc.orig})") from None
    except ValueError as exc:
        # "no published survey 'demo'" must say where it looked: the default database depends on settings.
        raise ValueError(f"{exc} (database {safe})") from None
    finally:
        engine.dispose()
