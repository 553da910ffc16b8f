"""Survey information, participant creation and the generated OpenAPI document."""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import secrets

from flask import jsonify
from sqlalchemy import update

from server import assignment
from server import surveys as survey_store
from server.api.body import parse_body
from server.api.reply import reply
from server.api.schemas import ParticipantCreate, ParticipantCreated, SurveyInfo
from server.api.spec import openapi_document, route
from server.db import get_session
from server.errors import ApiError
from server.models import Participant, Survey


def survey_or_404(survey_id: str) -> survey_store.SurveyDocs:
    found = survey_store.load(get_session(), survey_id)
    if found is None:
        raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
    return found[1]


@route("GET", "/openapi.json", operation_id="getOpenApi", summary="This document")
def openapi():  # type: ignore[no-untyped-def]
    resp = jsonify(openapi_document())
    resp.cache_control.max_age = 60
    return resp


@route("GET", "/surveys/<survey_id>", operation_id="getSurvey", summary="Public survey information",
       ok=SurveyInfo, errors=(404,))
def get_survey(survey_id: str):  # type: ignore[no-untyped-def]
    docs = survey_or_404(survey_id)
    m = docs.manifest
    training = m.get("training")
    if training:
        training = {"set_id": training["set_id"], "stimuli": [
            {"label": label, "url": assignment.stimulus_url(s["stimulus_id"])}
            for label, s in zip(m["labels"], training["stimuli"], strict=True)]}
    return reply(SurveyInfo(survey_id=docs.survey_id, title=m["title"], texts=m.get("texts") or {},
                            feedback=m.get("feedback") or [], labels=m["labels"], training=training,
                            n_sets=sum(len(sec["sets"]) for sec in m["sections"]),
                            bounds={st["set_id"]: st["bounds"] for st in _all_sets(m) if "bounds" in st}))


def _all_sets(manifest: dict) -> list[dict]:
    training = [manifest["training"]] if manifest.get("training") else []
    return [st for sec in manifest["sections"] for st in sec["sets"]] + training


@route("POST", "/surveys/<survey_id>/participants", operation_id="createParticipant",
       summary="Start a participant: a token and a randomised assignment", ok=ParticipantCreated, status=201,
       body=ParticipantCreate, errors=(404,))
def create_participant(survey_id: str):  # type: ignore[no-untyped-def]
    body = parse_body(ParticipantCreate, allow_empty=True)
    session = get_session()
    docs = survey_or_404(survey_id)
    # The counter row is locked by the UPDATE, so concurrent starts get distinct sequence numbers: the Latin
    # square stays balanced with several workers.
    n = session.execute(update(Survey).where(Survey.survey_id == survey_id)
                        .values(n_participants=Survey.n_participants + 1)
                        .returning(Survey.n_participants)).scalar_one()
    sequence = n - 1
    seed = assignment.participant_seed(int(docs.key.get("seed", 0)), survey_id, sequence)
    doc = assignment.build_assignment(docs.manifest, sequence, seed)
    token = secrets.token_urlsafe(32)
    participant = Participant(
        participant_id=secrets.token_hex(16), survey_id=survey_id,
        token_sha256=hashlib.sha256(token.encode()).hexdigest(), sequence=sequence, seed=seed,
        assignment_json=json.dumps(doc, separators=(",", ":")), created_at=dt.datetime.now(dt.UTC),
        prolific_pid=body.prolific_pid, study_id=body.study_id, session_id=body.session_id)
    session.add(participant)
    session.commit()
    return reply(ParticipantCreated(participant_id=participant.participant_id, token=token,
                                    assignment=assignment.public_assignment(doc)), 201)
