"""Stimulus files by opaque id: the id says nothing about the method, and nothing else is reachable.

A url with ``?p=<participant_id>`` (as the assignment gives them) also notes when that participant first fetched a
file of the set: the quality signals compare it with the time of the set's answer.
"""

from __future__ import annotations

import datetime as dt
import re
import threading

from flask import Response, request
from sqlalchemy import select
from sqlalchemy.dialects import postgresql, sqlite

from server.api.spec import route
from server.db import get_session, writing
from server.errors import ApiError
from server.models import Participant, Stimulus, StimulusFetch

_NAME = re.compile(r"^([0-9a-f]{16})\.glb$")
_PARTICIPANT = re.compile(r"^[0-9a-f]{32}$")
# (participant_id, set_id) already noted by this process: the other files of a set need no database write.
_NOTED: dict[tuple[str, str], None] = {}
_NOTED_MAX = 50_000
_LOCK = threading.Lock()


def _note_fetch(participant_id: str, survey_id: str, set_id: str) -> None:
    if (participant_id, set_id) in _NOTED:
        return
    session = get_session()
    session.rollback()  # end the read; the note is its own short write
    with writing():
        pk = session.scalar(select(Participant.id).where(Participant.participant_id == participant_id,
                                                         Participant.survey_id == survey_id))
        if pk is not None:
            insert = postgresql.insert if session.get_bind().dialect.name == "postgresql" else sqlite.insert
            session.execute(insert(StimulusFetch).values(participant_pk=pk, set_id=set_id,
                                                         first_at=dt.datetime.now(dt.UTC))
                            .on_conflict_do_nothing(index_elements=["participant_pk", "set_id"]))
        session.commit()
    with _LOCK:
        if len(_NOTED) >= _NOTED_MAX:
            _NOTED.clear()
        _NOTED[(participant_id, set_id)] = None


@route("GET", "/stimuli/<path:stimulus_file>", operation_id="getStimulus", summary="A stimulus file (.glb)",
       errors=(404,), media_type="model/gltf-binary")
def stimulus(stimulus_file: str):  # type: ignore[no-untyped-def]
    match = _NAME.match(stimulus_file)
    if match is None:
        raise ApiError(404, "unknown_stimulus", "no such stimulus")
    row = get_session().execute(select(Stimulus.data, Stimulus.sha256, Stimulus.survey_id, Stimulus.set_id)
                                .where(Stimulus.stimulus_id == match.group(1))).first()
    if row is None:
        raise ApiError(404, "unknown_stimulus", "no such stimulus")
    participant_id = request.args.get("p", "")
    if _PARTICIPANT.match(participant_id):
        _note_fetch(participant_id, row.survey_id, row.set_id)
    resp = Response(row.data, mimetype="model/gltf-binary")
    resp.set_etag(row.sha256)
    # Content never changes under an id (a changed bundle is refused or replaces the whole survey).
    resp.headers["Cache-Control"] = "public, max-age=86400"
    return resp.make_conditional(request)
