"""The report, computed off the request path and cached by the answers' revision.

A researcher's view asks for the report of the current revision (a digest of what the report is made from: the
rankings, the participants, their fetches, the deletions, the bundle and the report settings). A stored report of
that revision is served as it is. Otherwise one computation starts in a separate process
(``python -m server.report.worker``), never in the thread of a request: a participant's request in the same worker
never waits for numpy, pandas or matplotlib (which the web workers do not even import). The researcher's request
waits up to ``REPORT_WAIT_S`` seconds for it, then gets the last report with a note (or a page that refreshes).
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from server.db import writing
from server.models import Participant, Ranking, ReportCache, StimulusFetch, Survey

# A computation older than this is taken as lost (its process died) and started again.
STALE_AFTER_S = 600


def revision(session: Session, survey_id: str, n_boot: int, seed: int) -> str | None:
    """The answers' revision of ``survey_id`` (None: no such survey)."""
    survey = session.get(Survey, survey_id)
    if survey is None:
        return None
    ranked = session.execute(select(func.count(Ranking.id), func.max(Ranking.updated_at))
                             .join(Participant).where(Participant.survey_id == survey_id)).one()
    people = session.execute(select(func.count(Participant.id), func.count(Participant.completed_at),
                                    func.max(Participant.created_at), func.sum(Participant.starts))
                             .where(Participant.survey_id == survey_id)).one()
    fetched = session.scalar(select(func.count()).select_from(StimulusFetch).join(Participant)
                             .where(Participant.survey_id == survey_id))
    parts = [survey.bundle_sha256, survey.deletions, list(ranked), list(people), fetched, n_boot, seed]
    return hashlib.sha256(json.dumps(parts, default=str).encode()).hexdigest()


def cached(session: Session, survey_id: str) -> ReportCache | None:
    """The stored report as the database holds it now. ``populate_existing``: a row already in the session's
    identity map (kept alive by a caller's reference) is read again, since the worker writes from another process
    and a rollback with no transaction open expires nothing."""
    return session.get(ReportCache, survey_id, populate_existing=True)


def _aware(when: dt.datetime) -> dt.datetime:
    return when if when.tzinfo is not None else when.replace(tzinfo=dt.UTC)


def _claim(session: Session, survey_id: str, rev: str) -> bool:
    """Mark a computation of ``rev`` as under way; False when one is already (and not lost)."""
    row = session.get(ReportCache, survey_id)
    now = dt.datetime.now(dt.UTC)
    if row is None:
        row = ReportCache(survey_id=survey_id)
        session.add(row)
    elif row.pending_revision == rev and row.pending_since is not None and \
            (now - _aware(row.pending_since)).total_seconds() < STALE_AFTER_S:
        return False
    row.pending_revision, row.pending_since = rev, now
    session.commit()
    return True


def _spawn(database_url: str, survey_id: str, n_boot: int, seed: int) -> None:
    root = str(Path(__file__).resolve().parents[2])  # the folder holding the server package
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep),
           "DATABASE_URL": database_url}
    proc = subprocess.Popen([sys.executable, "-m", "server.report.worker", survey_id, str(n_boot), str(seed)],
                            env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)  # errors: the server's log
    # Reaped by a thread of its own, so that no finished worker lingers as a zombie of the web worker.
    threading.Thread(target=proc.wait, daemon=True).start()


def request(session: Session, survey_id: str, cfg: dict) -> tuple[ReportCache | None, bool]:
    """The cached report and whether it is of the current revision, starting a computation when it is not and
    waiting up to ``cfg["REPORT_WAIT_S"]`` seconds for it."""
    n_boot, seed = int(cfg["REPORT_BOOTSTRAP"]), int(cfg["REPORT_SEED"])
    rev = revision(session, survey_id, n_boot, seed)
    row = cached(session, survey_id)
    if rev is None or (row is not None and row.revision == rev):
        return row, rev is not None
    session.rollback()  # the claim is a write of its own (SQLite: begun with the write lock)
    with writing():
        claimed = _claim(session, survey_id, rev)
    if claimed:
        _spawn(str(cfg["DATABASE_URL"]), survey_id, n_boot, seed)
    until = time.monotonic() + float(cfg.get("REPORT_WAIT_S", 60))
    while time.monotonic() < until:
        session.rollback()  # a new snapshot: see what the worker committed
        row = cached(session, survey_id)
        if row is not None and (row.revision == rev or (row.error and row.pending_revision is None)):
            break
        time.sleep(0.25)
    session.rollback()
    row = cached(session, survey_id)
    return row, row is not None and row.revision == rev
