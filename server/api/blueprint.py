"""The participant API's blueprint (its routes are in the modules of :mod:`server.api`)."""

from __future__ import annotations

from flask import Blueprint

bp = Blueprint("api", __name__, url_prefix="/api/v1")
