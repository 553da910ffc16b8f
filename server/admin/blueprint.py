"""The researcher blueprint and its login check: every route but the login page requires a logged-in researcher."""

from __future__ import annotations

from flask import Blueprint, g, redirect, request, session, url_for

from server.db import get_session
from server.errors import json_error
from server.models import Researcher

bp = Blueprint("admin", __name__, url_prefix="/admin")

PUBLIC_ENDPOINTS = {"admin.login"}


@bp.before_request
def require_login():
    researcher_id = session.get("researcher_id")
    researcher = get_session().get(Researcher, researcher_id) if researcher_id is not None else None
    if researcher is not None and session.get("session_version") != researcher.session_version:
        # A cookie from before a logout or a password change: the signed cookie is genuine, but revoked.
        session.clear()
        researcher = None
    g.researcher = researcher
    if g.researcher is not None or request.endpoint in PUBLIC_ENDPOINTS:
        return None
    if request.path.startswith("/admin/api/"):
        return json_error(401, "login_required", "log in as a researcher at /admin/login")
    return redirect(url_for("admin.login", next=request.full_path.rstrip("?")))
