"""The Alembic migrations build exactly the schema of the SQLAlchemy models, on SQLite and PostgreSQL."""

from __future__ import annotations

from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext

from server.db import get_engine
from server.models import Base


def test_migrations_match_the_models(app):
    with get_engine(app).connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    assert diff == []
