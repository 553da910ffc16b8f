"""Stimulus files by opaque id: the id says nothing about the method, and nothing else is reachable.

A url with ``?p=<participant_id>`` (as the assignment gives them) also notes when that participant first fetched a
file of the set: the quality signals compare it with the time of the set's answer.
"""

from __future__ import annotations

import datetime as dt
import os
import re
import threading
from typing import Any

from flask import Response, current_app, g, request, send_file
from sqlalchemy import select
from sqlalchemy.dialects import postgresql, sqlite
from werkzeug.wrappers import Response as WerkzeugResponse

from server.api.spec import route
from server.db import get_session, writing
from server.errors import ApiError
from server.models import Participant, Stimulus, StimulusFetch
from server.stimuli_files import ENV_ACCEL, stimuli_dir

IMMUTABLE = "public, max-age=31536000, immutable"

_NAME = re.compile(r"^([0-9a-f]{16})\.glb$")
_PARTICIPANT = re.compile(r"^[0-9a-f]{32}$")
# (participant_id, set_id) already noted by this process: the other files of a set need no database write.
_NOTED: dict[tuple[str, str], None] = {}
_NOTED_MAX = 50_000
_META: dict[str, Any] = {}  # stimulus id -> (sha256, survey_id, set_id) of a stimulus served from a file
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
def stimulus(stimulus_file: str):
    match = _NAME.match(stimulus_file)
    if match is None:
        raise ApiError(404, "unknown_stimulus", "no such stimulus")
    sid = match.group(1)
    directory = stimuli_dir(current_app.config)
    path = directory / f"{sid}.glb" if directory is not None else None
    on_disk = path is not None and path.is_file()
    # From a file only the metadata is read (once per process: a stimulus id names one content for good); the bytes
    # come from the database only without one.
    row = _META.get(sid) if on_disk else None
    if row is None:
        columns = (Stimulus.sha256, Stimulus.survey_id, Stimulus.set_id) + (() if on_disk else (Stimulus.data,))
        row = get_session().execute(select(*columns).where(Stimulus.stimulus_id == sid)).first()
        if row is None:
            raise ApiError(404, "unknown_stimulus", "no such stimulus")
        if on_disk:
            with _LOCK:
                if len(_META) >= _NOTED_MAX:
                    _META.clear()
                _META[sid] = row
    participant_id = request.args.get("p", "")
    if _PARTICIPANT.match(participant_id):
        _note_fetch(participant_id, row.survey_id, row.set_id)
    if "db_session" in g:
        get_session().rollback()  # nothing more to read: no transaction stays open while the bytes go out
    accel = current_app.config.get("STIMULI_ACCEL") or os.environ.get(ENV_ACCEL)
    resp: WerkzeugResponse
    if on_disk and accel:
        resp = Response(mimetype="model/gltf-binary")
        resp.headers["X-Accel-Redirect"] = accel.rstrip("/") + f"/{sid}.glb"  # the proxy sends the file
    elif on_disk and request.if_none_match.contains(row.sha256):
        resp = Response(status=304)  # answered before the file is opened
        resp.set_etag(row.sha256)
    elif on_disk:
        assert path is not None
        resp = send_file(path, mimetype="model/gltf-binary", etag=row.sha256, conditional=True)
    else:
        resp = Response(row.data, mimetype="model/gltf-binary")
        resp.set_etag(row.sha256)
        resp = resp.make_conditional(request, accept_ranges=True, complete_length=len(row.data))
    # The name is content-stable (publish refuses other bytes under a stimulus id): cache it for good.
    resp.headers["Cache-Control"] = IMMUTABLE
    return resp
