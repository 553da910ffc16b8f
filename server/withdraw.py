"""Withdrawal and pseudonyms: deleting a participant for good, and exports without Prolific ids.

A participant who withdraws is deleted with everything stored of them: their rankings, feedback (a column of
their row), stimulus fetches and screen-outs. Nothing else refers to them: the exports and the report are made
from these tables, and the cached report is dropped so that the next one is computed without them. The survey
keeps only the number of deletions, never the id. docs/data-protection.md says what is stored where.
"""

from __future__ import annotations

import hashlib
import hmac
import os
from pathlib import Path

from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from server.models import Participant, Ranking, ReportCache, Screenout, StimulusFetch, Survey

ENV_KEY = "JITTERLAB_PSEUDONYM_KEY"


def delete_participant(session: Session, survey_id: str, prolific_pid: str) -> int:
    """Delete every participant of ``survey_id`` started with ``prolific_pid`` and their answers; the count.

    Raises
    ------
    ValueError
        The survey is not published, or no participant or screen-out of it has this Prolific id.
    """
    survey = session.get(Survey, survey_id)
    if survey is None:
        raise ValueError(f"survey_id: no published survey {survey_id!r}")
    pks = list(session.scalars(select(Participant.id).where(Participant.survey_id == survey_id,
                                                            Participant.prolific_pid == prolific_pid)))
    result = session.execute(delete(Screenout).where(Screenout.survey_id == survey_id,
                                                     Screenout.prolific_pid == prolific_pid))
    screened = int(getattr(result, "rowcount", 0))
    if not pks and not screened:
        raise ValueError(f"prolific_pid: no participant of survey {survey_id!r} has this Prolific id")
    if pks:
        session.execute(delete(Ranking).where(Ranking.participant_pk.in_(pks)))
        session.execute(delete(StimulusFetch).where(StimulusFetch.participant_pk.in_(pks)))
        session.execute(delete(Participant).where(Participant.id.in_(pks)))
    session.execute(delete(ReportCache).where(ReportCache.survey_id == survey_id))
    survey.deletions = (survey.deletions or 0) + len(pks)
    return len(pks)


def pseudonym_key(instance_dir: Path) -> bytes:
    """The key of the pseudonyms: ``JITTERLAB_PSEUDONYM_KEY``, else ``instance/pseudonym_key`` (made once).

    Keep it apart from the exports: with it, anyone holding a Prolific id can find that person's rows.
    """
    env = os.environ.get(ENV_KEY)
    if env:
        return env.encode()
    from server.config import load_secret_file

    return load_secret_file(instance_dir / "pseudonym_key", ENV_KEY).encode()


def pseudonym(key: bytes, value: str | None) -> str | None:
    """A keyed hash (HMAC-SHA256, 20 hex digits) of a Prolific id: the same id -> the same pseudonym."""
    if not value:
        return value
    return "psn-" + hmac.new(key, value.encode(), hashlib.sha256).hexdigest()[:20]


IDENTIFYING = ("prolific_pid", "session_id")


def pseudonymise(rows: list[dict], key: bytes) -> list[dict]:
    """``rows`` with the Prolific id and session id of each replaced by their pseudonyms."""
    return [{**r, **{k: pseudonym(key, r.get(k)) for k in IDENTIFYING if k in r}} for r in rows]
