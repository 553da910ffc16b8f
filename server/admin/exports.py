"""Researcher downloads besides the responses: the feedback answers as a tidy CSV (one row per participant x
question) and the participants with their quality signals, both joined to the responses by ``participant_id``.
Every cell goes through :mod:`server.csvsafe`."""

from __future__ import annotations

import json

from flask import Response, abort, current_app, request
from sqlalchemy import select
from sqlalchemy.orm import Session

from server import quality
from server import surveys as survey_store
from server.admin.blueprint import bp
from server.csvsafe import write_csv
from server.db import get_session
from server.models import Participant

FEEDBACK_COLUMNS = ["participant_id", "prolific_pid", "question_id", "kind", "question", "answer", "completed_at"]


def feedback_rows(session: Session, survey_id: str) -> list[dict]:
    """One row per participant who answered and question of the survey (in the manifest's order); unanswered
    questions of such a participant are rows with an empty answer."""
    docs = survey_store.docs(session, survey_id)
    if docs is None:
        raise ValueError(f"survey_id: no published survey {survey_id!r}")
    questions = docs.manifest.get("feedback") or []
    rows = []
    for pid, prolific, feedback, completed in session.execute(
            select(Participant.participant_id, Participant.prolific_pid, Participant.feedback_json,
                   Participant.completed_at).where(Participant.survey_id == survey_id,
                                                   Participant.feedback_json.is_not(None))
            .order_by(Participant.id)):
        answers = json.loads(feedback or "{}")
        for q in questions:
            rows.append({"participant_id": pid, "prolific_pid": prolific, "question_id": q["id"], "kind": q["kind"],
                         "question": q.get("text", q.get("label", "")), "answer": answers.get(q["id"]),
                         "completed_at": completed.isoformat() if completed else None})
    return rows


def maybe_pseudonymised(rows: list[dict]) -> list[dict]:
    """``rows`` with Prolific and session ids replaced by keyed hashes when the request asks ``?pseudonymise=1``."""
    if request.args.get("pseudonymise") != "1":
        return rows
    from pathlib import Path

    from server.withdraw import pseudonym_key, pseudonymise

    return pseudonymise(rows, pseudonym_key(Path(current_app.instance_path)))


def _csv(name: str, survey_id: str, text: str) -> Response:
    return Response(text, mimetype="text/csv",
                    headers={"Content-Disposition": f'attachment; filename="{survey_id}-{name}.csv"'})


@bp.get("/surveys/<survey_id>/feedback.csv")
def export_feedback(survey_id: str):
    session = get_session()
    if survey_store.docs(session, survey_id) is None:
        abort(404)
    return _csv("feedback", survey_id, write_csv(FEEDBACK_COLUMNS, maybe_pseudonymised(
        feedback_rows(session, survey_id))))


@bp.get("/surveys/<survey_id>/participants.csv")
def export_participants(survey_id: str):
    session = get_session()
    docs = survey_store.docs(session, survey_id)
    if docs is None:
        abort(404)
    return _csv("participants", survey_id, write_csv(quality.COLUMNS, maybe_pseudonymised(
        quality.participant_quality(session, docs))))
