"""Survey information and participant creation."""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import secrets

from flask import current_app, jsonify, send_file
from sqlalchemy import update

from server import assignment
from server import surveys as survey_store
from server.api import bp
from server.api.body import json_object, optional_string
from server.db import get_session
from server.errors import ApiError
from server.models import Participant, Survey


def _survey_or_404(survey_id: str):  # type: ignore[no-untyped-def]
    found = survey_store.load(get_session(), survey_id)
    if found is None:
        raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
    return found


@bp.get("/openapi.json")
def openapi():  # type: ignore[no-untyped-def]
    return send_file(current_app.root_path + "/openapi.json", mimetype="application/json", max_age=60)


@bp.get("/surveys/<survey_id>")
def get_survey(survey_id: str):  # type: ignore[no-untyped-def]
    _, docs = _survey_or_404(survey_id)
    m = docs.manifest
    training = m.get("training")
    if training:
        training = {"set_id": training["set_id"], "stimuli": [
            {"label": label, "url": assignment.stimulus_url(s["stimulus_id"])}
            for label, s in zip(m["labels"], training["stimuli"], strict=True)]}
    return jsonify({"survey_id": docs.survey_id, "title": m["title"], "texts": m.get("texts") or {},
                    "feedback": m.get("feedback") or [], "labels": m["labels"], "training": training,
                    "n_sets": sum(len(sec["sets"]) for sec in m["sections"])})


@bp.post("/surveys/<survey_id>/participants")
def create_participant(survey_id: str):  # type: ignore[no-untyped-def]
    session = get_session()
    _, docs = _survey_or_404(survey_id)
    body = json_object({"prolific_pid", "study_id", "session_id"}, allow_empty=True)
    ids = {name: optional_string(body, name) for name in ("prolific_pid", "study_id", "session_id")}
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
        assignment_json=json.dumps(doc, separators=(",", ":")), created_at=dt.datetime.now(dt.UTC), **ids)
    session.add(participant)
    session.commit()
    resp = jsonify({"participant_id": participant.participant_id, "token": token,
                    "assignment": assignment.public_assignment(doc)})
    resp.status_code = 201
    return resp
