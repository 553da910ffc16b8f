"""Fixtures for the reliability tests: fresh databases of both kinds, a published synthetic survey, and the
production server command (gunicorn) on a random high port, stopped by a finalizer even when a test fails."""

from __future__ import annotations

import itertools
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text

from bench.load_harness import Server, publish
from tests.reliability.bundles import make_bundle

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "server"))
from pg_cluster import Cluster, PostgresUnavailable  # noqa: E402

_names = itertools.count()


@pytest.fixture(scope="session")
def pg_cluster() -> Iterator[Cluster]:
    try:
        with Cluster(dbname="reliability") as cluster:
            yield cluster
    except PostgresUnavailable as exc:
        pytest.fail(str(exc), pytrace=False)


@pytest.fixture
def bundle(tmp_path: Path) -> Path:
    return make_bundle(tmp_path / "bundle")


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def database_url(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> str:
    """A new, empty database for the module: a SQLite file, or a new database in the session's cluster."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path_factory.mktemp('sqlite') / 'reliability.sqlite3'}"
    cluster: Cluster = request.getfixturevalue("pg_cluster")
    name = f"rel_{next(_names)}"
    engine = create_engine(cluster.url, isolation_level="AUTOCOMMIT")
    with engine.connect() as conn:
        conn.execute(text(f"CREATE DATABASE {name}"))
    engine.dispose()
    return cluster.url.replace("/reliability?", f"/{name}?")


@dataclass
class Served:
    server: Server
    database_url: str
    workdir: Path

    def new_survey(self, survey_id: str) -> str:
        """Publish a fresh synthetic survey with ``jitterlab publish``; each test uses its own."""
        return publish(make_bundle(self.workdir / survey_id, survey_id), self.database_url, self.workdir)


@pytest.fixture(scope="module")
def served(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    """The production server command (gunicorn, 2 workers) on ``database_url``, stopped even if a test fails.

    One server per module and database: a gunicorn start costs seconds (every worker imports the report's
    scipy/matplotlib stack), and the tests keep apart by using a survey each.
    """
    workdir = tmp_path_factory.mktemp("served")
    publish(make_bundle(workdir / "first"), database_url, workdir)  # migrates the database before the workers start
    server = Server(database_url, workdir / "server", workers=2)
    try:
        server.start()
        yield Served(server, database_url, workdir)
    finally:
        server.stop()
