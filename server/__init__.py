"""The jitterlab survey server: ``create_app()`` is the application factory (``gunicorn 'server:create_app()'``)."""

from __future__ import annotations

import os
from pathlib import Path

from flask import Flask, Request
from flask.sessions import SecureCookieSession, SecureCookieSessionInterface
from sqlalchemy.exc import SQLAlchemyError


class _CookieSessionsOutsideTheApi(SecureCookieSessionInterface):
    """The participant API authenticates by bearer token and never reads the cookie session: its requests get
    Flask's null session, which skips building the cookie's signing serializer on every call."""

    def open_session(self, app: Flask, request: Request) -> SecureCookieSession | None:
        if request.path.startswith("/api/"):
            return self.make_null_session(app)
        return super().open_session(app, request)


def create_app(test_config: dict | None = None) -> Flask:
    """Build the app; ``test_config`` overrides the defaults of ``server.config`` (and the environment)."""
    from server import config, db, errors, headers, ratelimit
    from server.admin import bp as admin_bp
    from server.api import bp as api_bp
    from server.webapp import bp as web_bp

    app = Flask(__name__, instance_path=str(config.instance_dir()), instance_relative_config=True)
    app.config.from_mapping(config.defaults())
    if test_config:
        app.config.from_mapping(test_config)
    if not app.config.get("SECRET_KEY"):
        app.config["SECRET_KEY"] = config.load_secret_key(Path(app.instance_path))
    app.session_interface = _CookieSessionsOutsideTheApi()

    from flask_wtf import CSRFProtect

    csrf = CSRFProtect()
    csrf.init_app(app)
    db.init_app(app)
    errors.init_app(app)
    # The participant API authenticates by bearer token, not by cookie, so CSRF cannot apply to it.
    csrf.exempt(api_bp)
    app.register_blueprint(api_bp)
    app.register_blueprint(admin_bp)
    app.register_blueprint(web_bp)
    ratelimit.init_app(app, db.get_engine(app))
    headers.init_app(app)
    hops = int(app.config.get("PROXY_HOPS", os.environ.get("JITTERLAB_PROXY_HOPS", "0")) or 0)
    if hops:
        # Behind a reverse proxy the client's address (rate limits) and scheme come from X-Forwarded-*.
        from werkzeug.middleware.proxy_fix import ProxyFix

        app.wsgi_app = ProxyFix(app.wsgi_app, x_for=hops, x_proto=hops)  # type: ignore[method-assign]
    if app.config["AUTO_MIGRATE"]:
        try:
            db.upgrade(db.get_engine(app))
        except (OSError, SQLAlchemyError) as exc:
            # A read-only or full disk, or a database server that is down, must not keep the server from starting:
            # it answers 503 until the cause goes away, and the next start or publish migrates.
            app.logger.error("database not migrated at start (requests answer 503 until it is back): %s", exc)
    return app
