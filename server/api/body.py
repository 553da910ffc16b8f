"""Parsing request bodies with the pydantic models of ``server.api.schemas``: every rejection names the field.

The body is parsed straight from bytes by pydantic's JSON parser (nesting is limited to 200 levels, numbers must fit
the field's bounds), before any database work, so no request holds the write lock while a body is checked.
"""

from __future__ import annotations

from typing import TypeVar

from flask import request
from pydantic import BaseModel, ValidationError

from server.errors import ApiError

M = TypeVar("M", bound=BaseModel)


def _where(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _api_error(model: type[BaseModel], exc: ValidationError) -> ApiError:
    err = exc.errors(include_url=False, include_input=False)[0]
    kind, loc, msg = err["type"], tuple(err["loc"]), err["msg"]
    if kind == "json_invalid":
        return ApiError(400, "malformed_json", f"the body is not valid JSON: {err.get('ctx', {}).get('error', msg)}")
    if not loc:
        return ApiError(400, "invalid_body", "the body must be a JSON object")
    where = _where(loc)
    if kind == "extra_forbidden" and len(loc) == 1:
        allowed = ", ".join(model.model_fields)
        return ApiError(400, "unknown_field", f"unknown field {where!r}; allowed: {allowed}")
    if kind == "missing":
        return ApiError(400, "missing_field", f"{where!r} is required")
    return ApiError(400, "invalid_field", f"{where!r}: {msg}")


def parse_body(model: type[M], allow_empty: bool = False) -> M:
    """The request body as ``model`` (400 naming the field otherwise; 413 comes from Flask's size limit)."""
    raw = request.get_data(cache=True)
    if not raw.strip():
        if allow_empty:
            return model()
        raise ApiError(400, "missing_body", "the request needs a JSON object body")
    try:
        return model.model_validate_json(raw)
    except ValidationError as exc:
        raise _api_error(model, exc) from None
