"""A participant's own resources: resume state, rankings, feedback, completion. Bearer-token authenticated."""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
import json
from typing import NamedTuple

from flask import current_app, request
from sqlalchemy import select
from sqlalchemy.orm import Session

from server import assignment, study
from server import surveys as survey_store
from server.api import ranking_sql
from server.api.body import parse_body
from server.api.reply import reply
from server.api.schemas import (
    Assignment,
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


def _bearer_digest() -> str:
    header = request.headers.get("Authorization", "")
    scheme, _, token = header.partition(" ")
    if scheme.lower() != "bearer" or not token.strip():
        raise ApiError(401, "missing_token", "send the participant token as 'Authorization: Bearer TOKEN'")
    return hashlib.sha256(token.strip().encode()).hexdigest()


def _check(found, participant_id: str, digest: str):
    if found is None:
        raise ApiError(404, "unknown_participant", f"no participant {participant_id!r}")
    if not hmac.compare_digest(digest, found.token_sha256):
        raise ApiError(403, "invalid_token", "the token does not belong to this participant")
    return found


def _authenticate(session: Session, participant_id: str, lock: bool = False) -> Participant:
    digest = _bearer_digest()
    query = select(Participant).where(Participant.participant_id == participant_id)
    if lock:
        # Serialises a participant's writes on PostgreSQL (SQLite already holds the write lock from BEGIN).
        query = query.with_for_update()
    return _check(session.scalars(query).first(), participant_id, digest)


def _answers(session: Session, participant: Participant) -> dict[str, list[str]]:
    rows = session.scalars(select(Ranking).where(Ranking.participant_pk == participant.id)).all()
    return {r.set_id: json.loads(r.ranking_json) for r in rows}


def _cached_docs(survey_id: str, load) -> survey_store.SurveyDocs:
    # A survey that has participants cannot be replaced (publish refuses), so its documents are fixed for good:
    # kept per app by survey id, read from the database once.
    cache = current_app.extensions.setdefault("jitterlab_participant_docs", {})
    found = cache.get(survey_id)
    if found is None:
        found = load()
        if found is None:  # the survey row is gone (cascade deletes the participant too): only in a race
            raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
        cache[survey_id] = found
    return found


def _docs(session: Session, participant) -> survey_store.SurveyDocs:
    return _cached_docs(participant.survey_id, lambda: survey_store.docs(session, participant.survey_id))


@route("GET", "/participants/<participant_id>", operation_id="getParticipant",
       summary="Resume: the assignment and the answers stored so far", ok=ParticipantState, auth=True)
def get_participant(participant_id: str):
    session = get_session()
    p = _authenticate(session, participant_id)
    return reply(ParticipantState(
        participant_id=p.participant_id, survey_id=p.survey_id,
        assignment=Assignment.model_validate(assignment.public_assignment(json.loads(p.assignment_json),
                                                                          p.participant_id)),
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


class _Ranker(NamedTuple):
    id: int
    survey_id: str
    token_sha256: str
    assignment_json: str
    completed_at: object


_KNOWN_MAX = 50_000


class _Known(NamedTuple):
    pk: int
    survey_id: str
    sets: frozenset[str]


def _known(participant_id: str) -> _Known | None:
    """What never changes about a participant (its row id, survey and assigned sets), once a PUT has read its row."""
    return current_app.extensions.get("jitterlab_known_participants", {}).get(participant_id)


def _remember(participant_id: str, row: _Ranker) -> _Known:
    # kept per app by participant id: parsing the assignment JSON was the largest single cost left in a PUT
    cache = current_app.extensions.setdefault("jitterlab_known_participants", {})
    found = cache.get(participant_id)
    if found is None:
        if len(cache) >= _KNOWN_MAX:
            cache.clear()
        sets = frozenset(assignment.set_ids_in_order(json.loads(row.assignment_json)))
        found = cache[participant_id] = _Known(row.id, row.survey_id, sets)
    return found


def _row_values(pk: int, set_id: str, ranking_json: str, body: RankingBody) -> dict:
    play, now = body.playback, dt.datetime.now(dt.UTC)
    return {"participant_pk": pk, "set_id": set_id, "ranking_json": ranking_json,
            "seconds_on_set": body.seconds_on_set, "loops_watched": body.loops_watched,
            "playback_fps": play.fps if play else None, "playback_hidden": play.hidden if play else None,
            "playback_frames": play.frames if play else None, "seconds_shown": body.seconds_shown,
            "speed": body.speed, "created_at": now, "updated_at": now}


def _check_speed(body: RankingBody, docs: survey_store.SurveyDocs) -> None:
    # jl_speed is a switch for a survey's browser tests: a study's answers are made at the animation's own speed.
    if body.speed not in (None, 1.0) and not study.settings(docs.manifest).allow_speed:
        raise ApiError(422, "speed_not_allowed",
                       f"'speed' {body.speed} differs from 1, and this survey's config does not allow jl_speed")


def _stored_in_one_statement(stmts: ranking_sql.RankingStatements, participant_id: str, set_id: str,
                             body: RankingBody, digest: str) -> list[str] | None:
    """The one-statement PUT for a participant this process knows; the ranking when it stored it, else None (the
    full transaction then decides: an unknown participant, a wrong token, completion, the same answer again)."""
    known = _known(participant_id) if stmts.single else None
    if known is None or set_id not in known.sets:
        return None
    docs = current_app.extensions.get("jitterlab_participant_docs", {}).get(known.survey_id)
    if docs is None or sorted(body.ranking) != sorted(docs.labels):
        return None
    _check_speed(body, docs)
    ranking_json = json.dumps(body.ranking, separators=(",", ":"))
    with stmts.transaction(autocommit=True) as db:
        row = db.one("single", {**_row_values(known.pk, set_id, ranking_json, body), "digest": digest})
    return body.ranking if row is not None else None


def _docs_row(db: ranking_sql.Cursor, survey_id: str) -> survey_store.SurveyDocs | None:
    row = db.one("survey", {"survey_id": survey_id})
    return None if row is None else survey_store.SurveyDocs(survey_id, json.loads(row[0]), json.loads(row[1]))


@route("PUT", "/participants/<participant_id>/rankings/<set_id>", operation_id="putRanking",
       summary="Store one set's ranking (idempotent per participant and set)", ok=RankingStored, body=RankingBody,
       auth=True, errors=(409, 422))
def put_ranking(participant_id: str, set_id: str):
    # Parsed before the first query: on SQLite that query takes the write lock, which no parsing may hold.
    body = parse_body(RankingBody)
    digest = _bearer_digest()
    stmts = ranking_sql.statements()
    stored = _stored_in_one_statement(stmts, participant_id, set_id, body, digest)
    if stored is not None:
        return reply(RankingStored(set_id=set_id, ranking=stored, stored=True))
    with stmts.transaction() as db:
        row = db.one("participant", {"pid": participant_id})
        participant = _check(_Ranker._make(row) if row else None, participant_id, digest)
        if set_id not in _remember(participant_id, participant).sets:
            raise ApiError(404, "set_not_assigned", f"set {set_id!r} is not in this participant's assignment")
        docs = _cached_docs(participant.survey_id, lambda: _docs_row(db, participant.survey_id))
        ranking = _check_ranking(body.ranking, docs.labels)
        _check_speed(body, docs)
        ranking_json = json.dumps(ranking, separators=(",", ":"))
        if participant.completed_at is not None:
            stored_row = db.one("stored", {"participant_pk": participant.id, "set_id": set_id})
            if stored_row is None or stored_row[0] != ranking_json:
                raise ApiError(409, "already_completed",
                               "this participant has completed the survey; answers can no longer change")
            return reply(RankingStored(set_id=set_id, ranking=ranking, stored=False))
        # Before completion a participant may revise a set (for example after going back in the survey).
        changed = db.one("upsert", _row_values(participant.id, set_id, ranking_json, body), commit=True)
    return reply(RankingStored(set_id=set_id, ranking=ranking, stored=changed is not None))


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
def put_feedback(participant_id: str):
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
def complete(participant_id: str):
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
