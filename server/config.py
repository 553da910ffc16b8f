"""Configuration defaults; every value can be overridden by ``create_app(test_config)`` or the environment."""

from __future__ import annotations

import os
import secrets
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]

# A ranking body is a few hundred bytes; anything near this size is a mistake or an attack.
MAX_CONTENT_LENGTH = 64 * 1024


def default_database_url() -> str:
    """``DATABASE_URL`` from the environment, else a SQLite file ``instance/jitterlab.sqlite3`` in the current dir."""
    url = os.environ.get("DATABASE_URL")
    if url:
        # Heroku-style URLs name the driver-less scheme; SQLAlchemy needs the psycopg 3 driver spelled out.
        if url.startswith("postgres://"):
            url = "postgresql+psycopg://" + url[len("postgres://"):]
        elif url.startswith("postgresql://"):
            url = "postgresql+psycopg://" + url[len("postgresql://"):]
        return url
    return f"sqlite:///{Path.cwd() / 'instance' / 'jitterlab.sqlite3'}"


def load_secret_key(instance_dir: Path) -> str:
    """The session signing key shared by every worker process.

    ``JITTERLAB_SECRET_KEY`` wins; otherwise a random key is created once in ``instance/secret_key`` (exclusive
    create, so that several gunicorn workers starting together agree on one key).
    """
    env = os.environ.get("JITTERLAB_SECRET_KEY")
    if env:
        return env
    path = instance_dir / "secret_key"
    instance_dir.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        key = path.read_text().strip()
        if key:
            return key
        raise RuntimeError(f"{path} is empty; delete it or set JITTERLAB_SECRET_KEY") from None
    key = secrets.token_hex(32)
    with os.fdopen(fd, "w") as fh:
        fh.write(key)
    return key


def defaults() -> dict:
    return {
        "DATABASE_URL": default_database_url(),
        "MAX_CONTENT_LENGTH": MAX_CONTENT_LENGTH,
        "WEB_DIST": str(REPO_ROOT / "web" / "dist"),
        "AUTO_MIGRATE": True,
        "SESSION_COOKIE_HTTPONLY": True,
        "SESSION_COOKIE_SAMESITE": "Lax",
        "SESSION_COOKIE_SECURE": os.environ.get("JITTERLAB_SECURE_COOKIES") == "1",
        "WTF_CSRF_TIME_LIMIT": None,
        "SQLITE_BUSY_TIMEOUT_MS": 15000,
        "REPORT_BOOTSTRAP": 2000,
        "REPORT_SEED": 0,
    }
