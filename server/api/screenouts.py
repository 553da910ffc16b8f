"""Screen-outs: why someone stopped before consent (no WebGL, a machine too slow, a small screen, declined)."""

from __future__ import annotations

import datetime as dt

from server.api.body import parse_body
from server.api.reply import reply
from server.api.schemas import ScreenoutBody, ScreenoutStored
from server.api.spec import route
from server.api.surveys import survey_or_404
from server.db import get_session
from server.models import Screenout


@route("POST", "/surveys/<survey_id>/screenouts", operation_id="recordScreenout",
       summary="Record that someone stopped before consent, and why", ok=ScreenoutStored, status=201,
       body=ScreenoutBody, errors=(404, 429))
def record_screenout(survey_id: str):
    body = parse_body(ScreenoutBody)
    session = get_session()
    survey_or_404(survey_id)
    session.add(Screenout(survey_id=survey_id, reason=body.reason, fps=body.fps,
                          screen_width=body.screen.width if body.screen else None,
                          screen_height=body.screen.height if body.screen else None,
                          prolific_pid=body.prolific_pid, created_at=dt.datetime.now(dt.UTC)))
    session.commit()
    return reply(ScreenoutStored(stored=True), 201)
