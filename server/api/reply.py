"""Responses built through the pydantic response models, so every body the API sends has its documented shape."""

from __future__ import annotations

from flask import Response, jsonify
from pydantic import BaseModel


def reply(body: BaseModel, status: int = 200) -> Response:
    resp = jsonify(body.model_dump(mode="json"))
    resp.status_code = status
    return resp
