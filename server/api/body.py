"""Parsing and checking JSON request bodies: every rejection names the field."""

from __future__ import annotations

import json
import math

from flask import request

from server.errors import ApiError


def json_object(allowed: set[str], allow_empty: bool = False) -> dict:
    """The request body as a JSON object with only ``allowed`` keys (400 otherwise; 413 comes from Flask)."""
    raw = request.get_data(cache=True)
    if not raw.strip():
        if allow_empty:
            return {}
        raise ApiError(400, "missing_body", "the request needs a JSON object body")
    try:
        body = json.loads(raw)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ApiError(400, "malformed_json", f"the body is not valid JSON: {exc}") from None
    if not isinstance(body, dict):
        raise ApiError(400, "invalid_body", "the body must be a JSON object")
    unknown = sorted(set(body) - allowed)
    if unknown:
        raise ApiError(400, "unknown_field", f"unknown field {unknown[0]!r}; allowed: {', '.join(sorted(allowed))}")
    return body


def optional_string(body: dict, name: str, max_len: int = 200) -> str | None:
    value = body.get(name)
    if value is None:
        return None
    if not isinstance(value, str) or len(value) > max_len:
        raise ApiError(400, "invalid_field", f"{name!r} must be a string of at most {max_len} characters")
    return value


def optional_number(body: dict, name: str, lo: float, hi: float, integer: bool = False) -> float | int | None:
    value = body.get(name)
    if value is None:
        return None
    ok_type = isinstance(value, int) if integer else isinstance(value, int | float)
    if isinstance(value, bool) or not ok_type or not math.isfinite(value) or not lo <= value <= hi:
        kind = "an integer" if integer else "a number"
        raise ApiError(400, "invalid_field", f"{name!r} must be {kind} from {lo:g} to {hi:g}")
    return value
