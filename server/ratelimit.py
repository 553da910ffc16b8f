"""Rate limits (Flask-Limiter): logins per account and address with growing delays, participant starts and
screen-outs per address and survey (the survey's config may set its own, or lab mode); a refused request is 429
with ``Retry-After``.

Counters live in the database by default (table ``rate_limits``), so every gunicorn worker sees the same counts;
``JITTERLAB_RATE_LIMIT_STORAGE`` names another `limits` storage (``memory://`` for one process, ``redis://...``).
Only failed logins count toward the login limits, and their tiers (per minute, hour, day) make each further
wait longer. Behind a reverse proxy, set ``JITTERLAB_PROXY_HOPS`` so the client's address comes from
``X-Forwarded-For`` (werkzeug's ProxyFix); otherwise every participant shares the proxy's address.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable
from typing import Any

from flask import Flask, current_app, request
from flask_limiter import Limiter
from flask_limiter.util import get_remote_address
from limits.storage import Storage
from sqlalchemy import Engine, case, delete, select
from sqlalchemy.dialects import postgresql, sqlite

from server.db import deferred, end_request_transaction
from server.models import RateLimit

DEFAULTS = {
    # failed logins from one address for one account: 5 a minute, 20 an hour, 50 a day
    "LIMIT_LOGIN_ACCOUNT": "5 per minute;20 per hour;50 per day",
    # failed logins from one address, whatever the account
    "LIMIT_LOGIN_ADDRESS": "20 per minute;100 per hour",
    # participant starts, and screen-outs, from one address per survey, unless the survey's config sets its own
    # (study.limits, or study.lab_mode for many participants behind one address: docs/running-a-study.md)
    "LIMIT_PARTICIPANTS": "30 per minute;300 per hour",
}
# The views limited per survey, and the name of their limit in the config's study.limits.
SURVEY_LIMITS = {"api.create_participant": "starts", "api.record_screenout": "screenouts"}


class SqlStorage(Storage):
    """Fixed-window counters in the jitterlab database: ``jitterlab-sql://`` with the engine as storage option."""

    STORAGE_SCHEME = ["jitterlab-sql"]

    def __init__(self, uri: str | None = None, wrap_exceptions: bool = False, engine: Engine | None = None,
                 **options: float | str | bool) -> None:
        if engine is None:
            raise ValueError("jitterlab-sql:// rate-limit storage needs the engine as a storage option")
        self.engine = engine
        super().__init__(uri, wrap_exceptions=wrap_exceptions, **options)

    @property
    def base_exceptions(self) -> type[Exception] | tuple[type[Exception], ...]:
        from sqlalchemy.exc import SQLAlchemyError

        return SQLAlchemyError

    def incr(self, key: str, expiry: int, amount: int = 1) -> int:
        now = time.time()
        insert = postgresql.insert if self.engine.dialect.name == "postgresql" else sqlite.insert
        values = insert(RateLimit).values(key=key, count=amount, expires_at=now + expiry)
        expired = RateLimit.expires_at <= now
        stmt = values.on_conflict_do_update(index_elements=["key"], set_={
            "count": case((expired, amount), else_=RateLimit.count + amount),
            "expires_at": case((expired, now + expiry), else_=RateLimit.expires_at)}).returning(RateLimit.count)
        with self.engine.begin() as conn:
            return int(conn.execute(stmt).scalar_one())

    def get(self, key: str) -> int:
        with deferred(), self.engine.connect() as conn:
            count = conn.execute(select(RateLimit.count).where(RateLimit.key == key,
                                                               RateLimit.expires_at > time.time())).scalar()
            conn.rollback()
        return int(count or 0)

    def get_expiry(self, key: str) -> float:
        with deferred(), self.engine.connect() as conn:
            expires = conn.execute(select(RateLimit.expires_at).where(RateLimit.key == key)).scalar()
            conn.rollback()
        return float(expires) if expires is not None else time.time()

    def check(self) -> bool:
        return True

    def reset(self) -> int | None:
        with self.engine.begin() as conn:
            return conn.execute(delete(RateLimit)).rowcount

    def clear(self, key: str) -> None:
        with self.engine.begin() as conn:
            conn.execute(delete(RateLimit).where(RateLimit.key == key))


def _login_account_key() -> str:
    return f"{get_remote_address()}|{(request.form.get('username') or '')[:80].lower()}"


def _failed_login(response) -> bool:
    return response.status_code == 401


def _setting(name: str) -> str:
    return current_app.config[name]


def _survey_limit(kind: str) -> Callable[[], str]:
    """The limit of ``kind`` for the survey the request names: its config's, else ``LIMIT_PARTICIPANTS``."""
    def value() -> str:
        from server import study
        from server import surveys as survey_store
        from server.db import reading

        survey_id = (request.view_args or {}).get("survey_id", "")
        docs = None
        if survey_id:
            # A read that ends at once: the counter's own write (another connection) must not wait behind it.
            with reading() as session:
                docs = survey_store.docs(session, survey_id)
        own = study.settings(docs.manifest).limits.get(kind) if docs is not None else None
        return own or _setting("LIMIT_PARTICIPANTS")
    return value


def _survey_key() -> str:
    return f"{get_remote_address()}|{(request.view_args or {}).get('survey_id', '')}"


def _hooks_only_for(app: Flask, limiter: Limiter, endpoints: set[str]) -> None:
    """Run the limiter's before/after/teardown request hooks for ``endpoints`` only (its request filter alone still
    resolves the limits and sets up its context on every request)."""
    def its(f: Any) -> bool:
        bound = getattr(f, "__self__", None) is limiter
        return bound or (isinstance(f, functools.partial) and f.args[:1] == (limiter,))

    def gate(f: Any, otherwise: Callable[..., Any]) -> Callable[..., Any]:
        return lambda *a: f(*a) if request.endpoint in endpoints else otherwise(*a)

    for hooks, otherwise in ((app.before_request_funcs, lambda: None), (app.after_request_funcs, lambda resp: resp),
                             (app.teardown_request_funcs, lambda exc: None)):
        funcs: list[Any] = hooks.setdefault(None, [])
        funcs[:] = [gate(f, otherwise) if its(f) else f for f in funcs]


def init_app(app: Flask, engine: Engine) -> Limiter:
    """Configure the limits from the environment (unless ``test_config`` set them) and wrap the limited views."""
    cfg = app.config
    cfg.setdefault("RATELIMIT_ENABLED", os.environ.get("JITTERLAB_RATE_LIMITS", "on").lower() not in ("off", "0"))
    storage = os.environ.get("JITTERLAB_RATE_LIMIT_STORAGE", "database")
    if storage == "database":
        cfg.setdefault("RATELIMIT_STORAGE_URI", "jitterlab-sql://")
        cfg.setdefault("RATELIMIT_STORAGE_OPTIONS", {"engine": engine})
    else:
        cfg.setdefault("RATELIMIT_STORAGE_URI", storage)
    cfg.setdefault("RATELIMIT_HEADERS_ENABLED", True)
    # A counter store that fails lets the request through; the view then answers 503 itself if the database is down.
    cfg.setdefault("RATELIMIT_SWALLOW_ERRORS", True)
    for name, value in DEFAULTS.items():
        cfg.setdefault(name, os.environ.get(f"JITTERLAB_{name}", value))
    limiter = Limiter(get_remote_address, app=app)
    app.extensions["jitterlab_limiter"] = limiter  # the wrapped views hold it by weak reference only
    # Registered after the limiter's own after_request, so it runs before it (Flask runs them in reverse).
    app.after_request(end_request_transaction)
    limited = {"admin.login", "api.create_participant", "api.record_screenout"}
    # Every other request skips the limiter's per-request bookkeeping (a fifth of a ranking PUT's CPU time in the app)
    limiter.request_filter(lambda: request.endpoint not in limited)
    _hooks_only_for(app, limiter, limited)
    views: dict[str, Any] = app.view_functions
    views["admin.login"] = limiter.limit(lambda: _setting("LIMIT_LOGIN_ACCOUNT"), key_func=_login_account_key,
                                         methods=["POST"], deduct_when=_failed_login)(
        limiter.limit(lambda: _setting("LIMIT_LOGIN_ADDRESS"), methods=["POST"], deduct_when=_failed_login)(
            views["admin.login"]))
    for endpoint, kind in SURVEY_LIMITS.items():
        views[endpoint] = limiter.limit(_survey_limit(kind), key_func=_survey_key)(views[endpoint])
    return limiter
