"""The participant JSON API under /api/v1 (docs/contracts.md section 4; described by server/openapi.json)."""

from __future__ import annotations

from flask import Blueprint

bp = Blueprint("api", __name__, url_prefix="/api/v1")

from server.api import participants, stimuli, surveys  # noqa: E402,F401  (routes register on bp)
