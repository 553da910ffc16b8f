"""``python -m server.report.worker SURVEY_ID N_BOOT SEED``: compute a survey's report and store it in the report
cache with the revision it was computed from (:mod:`server.report.cache` starts it; ``DATABASE_URL`` names the
database)."""

from __future__ import annotations

import datetime as dt
import sys
from typing import TYPE_CHECKING

from sqlalchemy.orm import Session

from server.config import default_database_url
from server.db import make_engine
from server.models import ReportCache

if TYPE_CHECKING:
    from server.report.build import Report


def body_html(rep: Report) -> str:
    """The report's content with its figures inline, as the admin page shows it."""
    from jinja2 import Environment, FileSystemLoader, select_autoescape

    from server.report.build import _TEMPLATES, data_uri

    env = Environment(loader=FileSystemLoader(_TEMPLATES), autoescape=select_autoescape(["html"]))
    images = {name: data_uri(data, "image/svg+xml") for name, data in rep.figures.items() if name.endswith(".svg")}
    return env.get_template("admin/report_body.html").render(rep=rep, images=images, zip_url=None)


def compute(session: Session, survey_id: str, n_boot: int, seed: int) -> None:
    from server.report import build, cache
    from server.report.tidy import design_from_db, rows_from_db

    # One read transaction: the revision stored is the one of exactly these rows.
    rev = cache.revision(session, survey_id, n_boot, seed)
    rows, design = rows_from_db(session, survey_id), design_from_db(session, survey_id)
    session.rollback()
    rep = build.compute(survey_id, rows, n_boot=n_boot, seed=seed, design=design)
    html, data = body_html(rep), build.zip_bytes(rep)
    row = session.get(ReportCache, survey_id) or ReportCache(survey_id=survey_id)
    session.add(row)
    row.revision, row.computed_at, row.body_html, row.zip_data, row.error = rev, dt.datetime.now(dt.UTC), html, \
        data, None
    if row.pending_revision == rev:
        row.pending_revision, row.pending_since = None, None
    session.commit()


def main(argv: list[str]) -> int:
    survey_id, n_boot, seed = argv[0], int(argv[1]), int(argv[2])
    engine = make_engine(default_database_url())
    with Session(engine) as session:
        try:
            compute(session, survey_id, n_boot, seed)
        except Exception as exc:  # stored for the researcher's page; the worker itself has no one to tell
            session.rollback()
            row = session.get(ReportCache, survey_id)
            if row is not None:
                row.error, row.pending_revision, row.pending_since = f"{type(exc).__name__}: {exc}", None, None
                session.commit()
            print(f"report worker: {survey_id}: {type(exc).__name__}: {exc}", file=sys.stderr)
            return 1
    engine.dispose()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
