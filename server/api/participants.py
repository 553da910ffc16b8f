"""A participant's own resources: resume state, rankings, feedback, completion. Bearer-token authenticated."""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
import json

from flask import request
from sqlalchemy import select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from server import assignment
from server import surveys as survey_store
from server.api.body import parse_body
from server.api.reply import reply
from server.api.schemas import (
    Completion,
    FeedbackBody,
    FeedbackStored,
    ParticipantState,
    RankingBody,
    RankingStored,
)
from server.api.spec import route
from server.db import get_session
from server.errors import ApiError
from server.models import Participant, Ranking


def _authenticate(session: Session, participant_id: str, lock: bool = False) -> Participant:
    header = request.headers.get("Authorization", "")
    scheme, _, token = header.partition(" ")
    if scheme.lower() != "bearer" or not token.strip():
        raise ApiError(401, "missing_token", "send the participant token as 'Authorization: Bearer TOKEN'")
    query = select(Participant).where(Participant.participant_id == participant_id)
    if lock:
        # Serialises a participant's writes on PostgreSQL (SQLite already holds the write lock from BEGIN).
        query = query.with_for_update()
    participant = session.scalars(query).first()
    if participant is None:
        raise ApiError(404, "unknown_participant", f"no participant {participant_id!r}")
    digest = hashlib.sha256(token.strip().encode()).hexdigest()
    if not hmac.compare_digest(digest, participant.token_sha256):
        raise ApiError(403, "invalid_token", "the token does not belong to this participant")
    return participant


def _answers(session: Session, participant: Participant) -> dict[str, list[str]]:
    rows = session.scalars(select(Ranking).where(Ranking.participant_pk == participant.id)).all()
    return {r.set_id: json.loads(r.ranking_json) for r in rows}


def _docs(session: Session, participant: Participant) -> survey_store.SurveyDocs:
    found = survey_store.docs(session, participant.survey_id)
    if found is None:  # the survey row is gone (cascade deletes the participant too): only in a race
        raise ApiError(404, "unknown_survey", f"no published survey {participant.survey_id!r}")
    return found


@route("GET", "/participants/<participant_id>", operation_id="getParticipant",
       summary="Resume: the assignment and the answers stored so far", ok=ParticipantState, auth=True)
def get_participant(participant_id: str):  # type: ignore[no-untyped-def]
    session = get_session()
    p = _authenticate(session, participant_id)
    return reply(ParticipantState(
        participant_id=p.participant_id, survey_id=p.survey_id,
        assignment=assignment.public_assignment(json.loads(p.assignment_json), p.participant_id),
        answered=_answers(session, p), completed=p.completed_at is not None,
        feedback=json.loads(p.feedback_json) if p.feedback_json else None))


def _check_ranking(value: list[str], labels: list[str]) -> list[str]:
    if sorted(value) != sorted(labels):
        missing = sorted(set(labels) - set(value))
        extra = sorted(set(value) - set(labels))
        dup = sorted({x for x in value if value.count(x) > 1})
        detail = "; ".join(p for p in (f"missing {missing}" if missing else "", f"unknown {extra}" if extra else "",
                                       f"repeated {dup}" if dup else "") if p)
        raise ApiError(422, "invalid_ranking",
                       f"'ranking' must be a permutation of the set's labels {labels}: {detail}")
    return value


def _insert_ignore(session: Session, values: dict) -> bool:
    """INSERT ... ON CONFLICT DO NOTHING on (participant, set); True when this call stored the row."""
    dialect = session.get_bind().dialect.name
    insert = postgresql.insert if dialect == "postgresql" else sqlite.insert
    stmt = (insert(Ranking).values(**values)
            .on_conflict_do_nothing(index_elements=["participant_pk", "set_id"]).returning(Ranking.id))
    # RETURNING gives a row only when this statement inserted (rowcount is not reliable across drivers).
    return session.execute(stmt).first() is not None


@route("PUT", "/participants/<participant_id>/rankings/<set_id>", operation_id="putRanking",
       summary="Store one set's ranking (idempotent per participant and set)", ok=RankingStored, body=RankingBody,
       auth=True, errors=(409, 422))
def put_ranking(participant_id: str, set_id: str):  # type: ignore[no-untyped-def]
    # Parsed before the first query: on SQLite that query takes the write lock, which no parsing may hold.
    body = parse_body(RankingBody)
    session = get_session()
    participant = _authenticate(session, participant_id, lock=True)
    doc = json.loads(participant.assignment_json)
    if set_id not in assignment.set_ids_in_order(doc):
        raise ApiError(404, "set_not_assigned", f"set {set_id!r} is not in this participant's assignment")
    ranking = _check_ranking(body.ranking, _docs(session, participant).labels)
    ranking_json = json.dumps(ranking, separators=(",", ":"))
    play = body.playback
    values = {"seconds_on_set": body.seconds_on_set, "loops_watched": body.loops_watched,
              "playback_fps": play.fps if play else None, "playback_hidden": play.hidden if play else None,
              "playback_frames": play.frames if play else None}
    now = dt.datetime.now(dt.UTC)
    stored = participant.completed_at is None and _insert_ignore(session, {
        "participant_pk": participant.id, "set_id": set_id, "ranking_json": ranking_json,
        "created_at": now, "updated_at": now, **values})
    if not stored:
        existing = session.scalars(select(Ranking).where(Ranking.participant_pk == participant.id,
                                                         Ranking.set_id == set_id)).first()
        if existing is not None and existing.ranking_json == ranking_json:
            session.rollback()
            return reply(RankingStored(set_id=set_id, ranking=ranking, stored=False))
        if participant.completed_at is not None:
            raise ApiError(409, "already_completed",
                           "this participant has completed the survey; answers can no longer change")
        # Before completion a participant may revise a set (for example after going back in the survey).
        existing.ranking_json, existing.updated_at = ranking_json, now
        for name, value in values.items():
            setattr(existing, name, value)
    session.commit()
    return reply(RankingStored(set_id=set_id, ranking=ranking, stored=True))


def _check_feedback(answers: dict, questions: list[dict]) -> dict:
    by_id = {q["id"]: q for q in questions}
    for qid, value in answers.items():
        q = by_id.get(qid)
        if q is None:
            raise ApiError(422, "unknown_question", f"no feedback question {qid!r}; questions: {sorted(by_id)}")
        if q["kind"] == "scale":
            if isinstance(value, bool) or not isinstance(value, int) or not q["min"] <= value <= q["max"]:
                raise ApiError(422, "invalid_answer",
                               f"answer to {qid!r} must be an integer from {q['min']} to {q['max']}")
        elif not isinstance(value, str) or len(value) > 5000:
            raise ApiError(422, "invalid_answer", f"answer to {qid!r} must be text of at most 5000 characters")
    return answers


@route("PUT", "/participants/<participant_id>/feedback", operation_id="putFeedback",
       summary="Store the feedback answers (idempotent)", ok=FeedbackStored, body=FeedbackBody, auth=True,
       errors=(409, 422))
def put_feedback(participant_id: str):  # type: ignore[no-untyped-def]
    body = parse_body(FeedbackBody)
    session = get_session()
    participant = _authenticate(session, participant_id, lock=True)
    questions = _docs(session, participant).manifest.get("feedback") or []
    answers = _check_feedback(body.answers, questions)
    new = json.dumps(answers, sort_keys=True, separators=(",", ":"))
    if participant.feedback_json == new:
        session.rollback()
        return reply(FeedbackStored(answers=answers, stored=False))
    if participant.completed_at is not None:
        raise ApiError(409, "already_completed", "this participant has completed the survey")
    participant.feedback_json = new
    session.commit()
    return reply(FeedbackStored(answers=answers, stored=True))


@route("POST", "/participants/<participant_id>/complete", operation_id="complete",
       summary="Finish: the completion code, or 409 with the sets still missing", ok=Completion, auth=True,
       errors=(409,))
def complete(participant_id: str):  # type: ignore[no-untyped-def]
    session = get_session()
    participant = _authenticate(session, participant_id, lock=True)
    answered = _answers(session, participant)
    missing = [s for s in assignment.set_ids_in_order(json.loads(participant.assignment_json))
               if s not in answered]
    if missing:
        raise ApiError(409, "sets_missing", f"{len(missing)} sets are not answered yet", missing_sets=missing)
    completion = _docs(session, participant).manifest.get("completion") or {}
    if participant.completed_at is None:
        participant.completed_at = dt.datetime.now(dt.UTC)
    session.commit()
    return reply(Completion(completion_code=completion.get("code"), redirect_url=completion.get("redirect_url")))
