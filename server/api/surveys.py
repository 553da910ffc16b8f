"""Survey information, participant creation and the generated OpenAPI document."""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import secrets

from flask import jsonify
from sqlalchemy import exists, func, select, update
from sqlalchemy.orm import Session

from server import assignment, study
from server import surveys as survey_store
from server.api.body import parse_body
from server.api.reply import reply
from server.api.schemas import Assignment, ParticipantCreate, ParticipantCreated, PublicSet, SurveyInfo
from server.api.spec import openapi_document, route
from server.db import get_session
from server.errors import ApiError
from server.models import Participant, Ranking, Survey


def survey_or_404(survey_id: str) -> survey_store.SurveyDocs:
    found = survey_store.load(get_session(), survey_id)
    if found is None:
        raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
    return found[1]


@route("GET", "/openapi.json", operation_id="getOpenApi", summary="This document")
def openapi():
    resp = jsonify(openapi_document())
    resp.cache_control.max_age = 60
    return resp


@route("GET", "/surveys/<survey_id>", operation_id="getSurvey", summary="Public survey information",
       ok=SurveyInfo, errors=(404,))
def get_survey(survey_id: str):
    session = get_session()
    found = survey_store.load(session, survey_id)
    if found is None:
        raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
    survey, docs = found
    m = docs.manifest
    training = m.get("training")
    if training:
        training = {"set_id": training["set_id"], "stimuli": [
            {"label": label, "url": assignment.stimulus_url(s["stimulus_id"])}
            for label, s in zip(m["labels"], training["stimuli"], strict=True)]}
    return reply(SurveyInfo(survey_id=docs.survey_id, title=m["title"], texts=m.get("texts") or {},
                            feedback=m.get("feedback") or [], labels=m["labels"],
                            training=PublicSet.model_validate(training) if training else None,
                            n_sets=sum(len(sec["sets"]) for sec in m["sections"]),
                            bounds={st["set_id"]: st["bounds"] for st in _all_sets(m) if "bounds" in st},
                            min_fps=float((m.get("analysis") or {}).get("min_fps") or 0),
                            status=study.status(session, survey),
                            allow_speed=study.settings(m).allow_speed))


def _all_sets(manifest: dict) -> list[dict]:
    training = [manifest["training"]] if manifest.get("training") else []
    return [st for sec in manifest["sections"] for st in sec["sets"]] + training


def _latin_row(session: Session, survey_id: str, period: int) -> int:
    """The Latin-square row used least by participants who answered at least one set (ties: least started).

    Counting answers, not starts, keeps abandoned starts and floods of POSTs from unbalancing the design.
    """
    if period == 1:
        return 0
    answered = dict(session.execute(
        select(Participant.latin_row, func.count()).where(
            Participant.survey_id == survey_id, Participant.latin_row.is_not(None),
            exists().where(Ranking.participant_pk == Participant.id)).group_by(Participant.latin_row)).all())
    started = dict(session.execute(
        select(Participant.latin_row, func.count()).where(Participant.survey_id == survey_id,
                                                          Participant.latin_row.is_not(None))
        .group_by(Participant.latin_row)).all())
    return min(range(period), key=lambda r: (answered.get(r, 0), started.get(r, 0), r))


def _earlier_start(session: Session, survey_id: str, body: ParticipantCreate) -> tuple[Participant, bool] | None:
    """The participant this POST already started: by the client's key (a retry from the same browser), else by
    the same Prolific id *and* session id (the same person again, e.g. in a cleared browser: a restart).
    ``(participant, restarted)``. The same Prolific id from another session takes over nothing (see
    :func:`_duplicate_of`)."""
    if body.client_key:
        found = session.scalars(select(Participant).where(Participant.survey_id == survey_id,
                                                          Participant.client_key == body.client_key)).first()
        if found is not None:
            return found, False
    if body.prolific_pid and body.session_id:
        found = session.scalars(select(Participant).where(Participant.survey_id == survey_id,
                                                          Participant.prolific_pid == body.prolific_pid,
                                                          Participant.session_id == body.session_id)
                                .order_by(Participant.id)).first()
        if found is not None:
            return found, True
    return None


def _duplicate_of(session: Session, survey_id: str, prolific_pid: str | None) -> str | None:
    """The participant id of an earlier start of this Prolific id (from another session): the new start becomes a
    participant of its own, flagged ``duplicate_prolific_id``, and the earlier one keeps its place."""
    if not prolific_pid:
        return None
    return session.scalars(select(Participant.participant_id).where(
        Participant.survey_id == survey_id, Participant.prolific_pid == prolific_pid)
        .order_by(Participant.id)).first()


def _admit(session: Session, survey_id: str, docs: survey_store.SurveyDocs, body: ParticipantCreate) -> None:
    """Refuse a new start: 410 when the survey takes no new participants, 403 without a required Prolific id."""
    survey = session.get(Survey, survey_id)
    if survey is None:
        raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
    state = study.status(session, survey)
    if state != "open":
        raise ApiError(410, f"survey_{state}", f"survey {survey_id!r} is {state} and takes no new participants; "
                       "participants already in can finish")
    if study.settings(docs.manifest).require_prolific and not body.prolific_pid:
        raise ApiError(403, "prolific_id_required",
                       "this survey is run on Prolific: open it from the Prolific study link (PROLIFIC_PID missing)")


def _new_token() -> tuple[str, str]:
    token = secrets.token_urlsafe(32)
    return token, hashlib.sha256(token.encode()).hexdigest()


@route("POST", "/surveys/<survey_id>/participants", operation_id="createParticipant",
       summary="Start a participant (201), or resume the one this client key or Prolific id and session started (200)",
       ok=ParticipantCreated, status=201, also=(200,), body=ParticipantCreate, errors=(403, 404, 410, 429))
def create_participant(survey_id: str):
    body = parse_body(ParticipantCreate, allow_empty=True)
    session = get_session()
    docs = survey_or_404(survey_id)
    # The UPDATE locks the survey row until commit, so starts of one survey are serialised: distinct sequence
    # numbers (seeds), and two retries of one start cannot both create a participant.
    n = session.execute(update(Survey).where(Survey.survey_id == survey_id)
                        .values(n_participants=Survey.n_participants + 1)
                        .returning(Survey.n_participants)).scalar_one()
    token, digest = _new_token()
    earlier = _earlier_start(session, survey_id, body)
    if earlier is not None:
        participant, restarted = earlier
        # Only the token's hash is stored, so the earlier token cannot be given again: a new one replaces it.
        participant.token_sha256 = digest
        participant.starts += int(restarted)
        doc = json.loads(participant.assignment_json)
        session.commit()
        return reply(ParticipantCreated(participant_id=participant.participant_id, token=token, resumed=True,
                                        assignment=Assignment.model_validate(
                                            assignment.public_assignment(doc, participant.participant_id))))
    _admit(session, survey_id, docs, body)
    sequence = n - 1
    seed = assignment.participant_seed(int(docs.key.get("seed", 0)), survey_id, sequence)
    row = _latin_row(session, survey_id, assignment.latin_period(docs.manifest))
    doc = assignment.build_assignment(docs.manifest, row, seed)
    participant = Participant(
        participant_id=secrets.token_hex(16), survey_id=survey_id, token_sha256=digest, sequence=sequence,
        seed=seed, latin_row=row, assignment_json=json.dumps(doc, separators=(",", ":")),
        created_at=dt.datetime.now(dt.UTC), prolific_pid=body.prolific_pid, study_id=body.study_id,
        session_id=body.session_id, client_key=body.client_key, starts=1,
        duplicate_of=_duplicate_of(session, survey_id, body.prolific_pid))
    session.add(participant)
    session.commit()
    return reply(ParticipantCreated(participant_id=participant.participant_id, token=token, resumed=False,
                                    assignment=Assignment.model_validate(
                                        assignment.public_assignment(doc, participant.participant_id))), 201)
