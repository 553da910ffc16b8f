"""Stimulus files by opaque id: the id says nothing about the method, and nothing else is reachable."""

from __future__ import annotations

import re

from flask import Response, request
from sqlalchemy import select

from server.api.spec import route
from server.db import get_session
from server.errors import ApiError
from server.models import Stimulus

_NAME = re.compile(r"^([0-9a-f]{16})\.glb$")


@route("GET", "/stimuli/<path:stimulus_file>", operation_id="getStimulus", summary="A stimulus file (.glb)",
       errors=(404,), media_type="model/gltf-binary")
def stimulus(stimulus_file: str):  # type: ignore[no-untyped-def]
    match = _NAME.match(stimulus_file)
    if match is None:
        raise ApiError(404, "unknown_stimulus", "no such stimulus")
    row = get_session().execute(select(Stimulus.data, Stimulus.sha256)
                                .where(Stimulus.stimulus_id == match.group(1))).first()
    if row is None:
        raise ApiError(404, "unknown_stimulus", "no such stimulus")
    resp = Response(row.data, mimetype="model/gltf-binary")
    resp.set_etag(row.sha256)
    # Content never changes under an id (a changed bundle is refused or replaces the whole survey).
    resp.headers["Cache-Control"] = "public, max-age=86400"
    return resp.make_conditional(request)
