"""The participant API's routes and their OpenAPI 3.1 document, generated from the pydantic models.

Each view is registered with :func:`route`, which adds the Flask rule and records the operation (body model,
response model, error statuses); ``/api/v1/openapi.json`` is built from these records and the models' JSON schemas,
so the document cannot drift from the code.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

from pydantic import BaseModel
from pydantic.json_schema import models_json_schema

from server.api.blueprint import bp
from server.api.schemas import Error

# Path parameters: their longest accepted value (longer ones cannot exist in the database).
PARAM_MAX = {"survey_id": 64, "participant_id": 64, "set_id": 128, "stimulus_file": 80}
_RULE_PARAM = re.compile(r"<(?:[a-z]+:)?([a-z_]+)>")
DESCRIPTION = (
    "The JSON API the participant web app uses (docs/contracts.md section 4), generated from the server's pydantic "
    'models. Errors are {"error": {"status", "code", "message"}} with the HTTP status. Every write is idempotent; '
    "a database outage answers 503 and a rate limit 429, both with Retry-After, and the client retries.")


@dataclass(frozen=True)
class Operation:
    method: str
    path: str
    operation_id: str
    summary: str
    body: type[BaseModel] | None
    ok: type[BaseModel] | None
    status: int
    also: tuple[int, ...]  # other success statuses with the same body
    errors: tuple[int, ...]
    auth: bool
    media_type: str


OPERATIONS: list[Operation] = []


def route(method: str, rule: str, *, operation_id: str, summary: str, ok: type[BaseModel] | None = None,
          status: int = 200, also: tuple[int, ...] = (), body: type[BaseModel] | None = None,
          errors: tuple[int, ...] = (), auth: bool = False, media_type: str = "application/json") -> Callable:
    """Register ``rule`` (relative to /api/v1) on the API blueprint and describe it in the OpenAPI document."""
    implied = {503}
    if body is not None:
        implied |= {400, 413}
    if auth:
        implied |= {401, 403, 404}
    op = Operation(method.upper(), _RULE_PARAM.sub(r"{\1}", rule), operation_id, summary, body, ok, status, also,
                   tuple(sorted(implied | set(errors))), auth, media_type)

    def register(view: Callable) -> Callable:
        OPERATIONS.append(op)
        bp.add_url_rule(rule, endpoint=view.__name__, view_func=view, methods=[op.method])
        return view

    return register


def _content(schema: dict, media_type: str = "application/json") -> dict:
    return {"content": {media_type: {"schema": schema}}}


def _operation(op: Operation) -> dict:
    out: dict = {"operationId": op.operation_id, "summary": op.summary}
    names = _RULE_PARAM.findall(op.path.replace("{", "<").replace("}", ">"))
    if names:
        out["parameters"] = [{"name": n, "in": "path", "required": True,
                              "schema": {"type": "string", "minLength": 1, "maxLength": PARAM_MAX[n]}} for n in names]
    if op.auth:
        out["security"] = [{"participantToken": []}]
    if op.body is not None:
        out["requestBody"] = {"required": True, **_content({"$ref": f"#/components/schemas/{op.body.__name__}"})}
    if op.ok is not None:
        ok = {"description": "OK", **_content({"$ref": f"#/components/schemas/{op.ok.__name__}"})}
    elif op.media_type != "application/json":
        ok = {"description": "The file", **_content({"type": "string", "format": "binary"}, op.media_type)}
    else:
        ok = {"description": "OK", **_content({"type": "object"})}
    responses: dict = {str(status): ok for status in sorted((op.status, *op.also))}
    if op.media_type != "application/json":
        responses["206"] = {"description": "Part of the file (Range request)",
                            **_content({"type": "string", "format": "binary"}, op.media_type)}
        responses["304"] = {"description": "Not modified (If-None-Match)"}
    for status in op.errors:
        responses[str(status)] = {"$ref": "#/components/responses/Error"}
    out["responses"] = responses
    return out


@lru_cache(maxsize=1)
def openapi_document() -> dict:
    """The OpenAPI 3.1 document of every registered operation."""
    models = {Error} | {m for op in OPERATIONS for m in (op.body, op.ok) if m is not None}
    pairs: list[tuple[type[BaseModel], Literal["validation", "serialization"]]] = [
        (m, "validation" if any(op.body is m for op in OPERATIONS) else "serialization")
        for m in sorted(models, key=lambda m: m.__name__)]
    _, defs = models_json_schema(pairs, ref_template="#/components/schemas/{model}")
    paths: dict[str, dict] = {}
    for op in OPERATIONS:
        paths.setdefault(op.path, {})[op.method.lower()] = _operation(op)
    return {
        "openapi": "3.1.0",
        "info": {"title": "jitterlab participant API", "version": "1.1.0", "description": DESCRIPTION},
        "servers": [{"url": "/api/v1"}],
        "paths": paths,
        "components": {
            "securitySchemes": {"participantToken": {
                "type": "http", "scheme": "bearer",
                "description": "The token returned when the participant was created"}},
            "responses": {"Error": {"description": "An error",
                                    **_content({"$ref": "#/components/schemas/Error"})}},
            "schemas": defs.get("$defs", {}),
        },
    }
