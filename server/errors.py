"""JSON errors for the API, HTML errors elsewhere, and 503 for a database that cannot be reached or written."""

from __future__ import annotations

from flask import Flask, Response, g, jsonify, request
from sqlalchemy.exc import DBAPIError, OperationalError
from werkzeug.exceptions import HTTPException, MethodNotAllowed


class ApiError(Exception):
    """An error a client should see: ``{"error": {"status", "code", "message"}}`` plus optional extra keys."""

    def __init__(self, status: int, code: str, message: str, **extra: object) -> None:
        super().__init__(message)
        self.status, self.code, self.message, self.extra = status, code, message, extra


def json_error(status: int, code: str, message: str, **extra: object) -> Response:
    resp = jsonify({"error": {"status": status, "code": code, "message": message}, **extra})
    resp.status_code = status
    return resp


def _wants_json() -> bool:
    return request.path.startswith(("/api/", "/admin/api/"))


_HTTP_CODES = {400: "bad_request", 401: "unauthorized", 403: "forbidden", 404: "not_found",
               405: "method_not_allowed", 409: "conflict", 413: "body_too_large", 415: "unsupported_media_type",
               429: "rate_limited"}


def _rollback() -> None:
    session = g.get("db_session")
    if session is not None:
        try:
            session.rollback()
        except DBAPIError:
            session.invalidate()


def init_app(app: Flask) -> None:
    @app.errorhandler(ApiError)
    def _api_error(exc: ApiError) -> Response:
        _rollback()
        return json_error(exc.status, exc.code, exc.message, **exc.extra)

    @app.errorhandler(HTTPException)
    def _http_error(exc: HTTPException):
        if not _wants_json():
            return exc
        status = exc.code or 500
        message = {413: f"the request body is larger than {app.config['MAX_CONTENT_LENGTH']} bytes",
                   404: "no such resource",
                   429: f"too many requests ({exc.description}); retry after the time in Retry-After"}.get(
            status, exc.description or exc.name)
        resp = json_error(status, _HTTP_CODES.get(status, "http_error"), message)
        if isinstance(exc, MethodNotAllowed) and exc.valid_methods:
            resp.headers["Allow"] = ", ".join(sorted(exc.valid_methods))
        return resp

    @app.errorhandler(OperationalError)
    @app.errorhandler(DBAPIError)
    def _database_error(exc: DBAPIError):
        # A read-only directory, a full disk, a lock held too long or a database restart: the client should
        # keep its answer and retry; the next request gets a fresh connection (pool_pre_ping / rollback).
        app.logger.error("database error on %s %s: %s", request.method, request.path, exc.orig)
        # Throw the connection away rather than return it to the pool: after a read-only directory, a full
        # disk or a restarted server, a fresh connection is what recovers.
        session = g.get("db_session")
        if session is not None:
            session.invalidate()
        resp = json_error(503, "database_unavailable",
                          "the database cannot store or read answers right now; retry later")
        resp.headers["Retry-After"] = "5"
        return resp

    @app.errorhandler(Exception)
    def _unexpected(exc: Exception):
        app.logger.exception("unhandled error on %s %s", request.method, request.path)
        _rollback()
        if _wants_json():
            return json_error(500, "internal_error", "unexpected server error; it has been logged")
        return "Internal server error; it has been logged.", 500
