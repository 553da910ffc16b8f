"""The built participant web app (web/dist, made by ``make web``): the participant link and its assets."""

from __future__ import annotations

from pathlib import Path

from flask import Blueprint, Response, current_app, send_from_directory
from markupsafe import escape

bp = Blueprint("web", __name__)

_MISSING = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>jitterlab: web app not built</title></head>
<body><h1>The web app is not built</h1>
<p>The server looks for it in <code>{dist}</code>. Run <code>make web</code> in the repository, then reload.</p>
</body></html>"""


def _dist() -> Path:
    return Path(current_app.config["WEB_DIST"])


def index_response() -> Response:
    """web/dist/index.html, or a page saying how to build it (503: the server works, the app is missing)."""
    dist = _dist()
    if not (dist / "index.html").is_file():
        return Response(_MISSING.format(dist=escape(str(dist))), status=503, mimetype="text/html")
    resp = send_from_directory(dist, "index.html", max_age=0)
    resp.headers["Cache-Control"] = "no-cache"
    return resp


@bp.get("/s/<survey_id>")
@bp.get("/s/<survey_id>/")
def participant_app(survey_id: str) -> Response:
    # The app itself reads the survey id from the path and asks the API; unknown ids are reported there.
    return index_response()


@bp.get("/assets/<path:filename>")
def assets(filename: str) -> Response:
    # send_from_directory refuses paths that leave the folder (safe_join), answering 404.
    return send_from_directory(_dist() / "assets", filename, max_age=31536000)
