"""A bare Flask app with one JSON PUT route: the floor a jitterlab request's cost is compared against."""

from __future__ import annotations

from flask import Flask, request


def create_app() -> Flask:
    app = Flask(__name__)

    @app.put("/bare")
    def bare():  # type: ignore[no-untyped-def]
        return {"stored": bool(request.get_json(silent=True))}

    return app
