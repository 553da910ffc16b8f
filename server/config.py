"""Configuration defaults; every value can be overridden by ``create_app(test_config)`` or the environment."""

from __future__ import annotations

import os
import secrets
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]

# A ranking body is a few hundred bytes; anything near this size is a mistake or an attack.
MAX_CONTENT_LENGTH = 64 * 1024


def _in_checkout() -> bool:
    # An editable install or a clone: the package sits in the project folder next to pyproject.toml.
    return (REPO_ROOT / "pyproject.toml").is_file()


def instance_dir() -> Path:
    """Where the server keeps its state (SQLite database, session key), whatever folder a command runs in.

    ``JITTERLAB_INSTANCE`` wins; else ``instance/`` in the project folder when running from a checkout, else
    ``$XDG_DATA_HOME/jitterlab`` (``~/.local/share/jitterlab``) for an installed package.
    """
    env = os.environ.get("JITTERLAB_INSTANCE")
    if env:
        return Path(env).expanduser().resolve()
    if _in_checkout():
        return REPO_ROOT / "instance"
    data_home = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(data_home) / "jitterlab"


def web_dist() -> Path:
    """The built participant app: ``JITTERLAB_WEB_DIST``, else ``web/dist`` of the project (``make web``)."""
    env = os.environ.get("JITTERLAB_WEB_DIST")
    return Path(env).expanduser().resolve() if env else REPO_ROOT / "web" / "dist"


def default_database_url() -> str:
    """``DATABASE_URL`` from the environment, else the SQLite file ``jitterlab.sqlite3`` in :func:`instance_dir`."""
    url = os.environ.get("DATABASE_URL")
    if url:
        # Heroku-style URLs name the driver-less scheme; SQLAlchemy needs the psycopg 3 driver spelled out.
        if url.startswith("postgres://"):
            url = "postgresql+psycopg://" + url[len("postgres://"):]
        elif url.startswith("postgresql://"):
            url = "postgresql+psycopg://" + url[len("postgresql://"):]
        return url
    return f"sqlite:///{instance_dir() / 'jitterlab.sqlite3'}"


def load_secret_key(instance_dir: Path) -> str:
    """The session signing key shared by every worker process.

    ``JITTERLAB_SECRET_KEY`` wins; otherwise a random key is created once in ``instance/secret_key`` (exclusive
    create, so that several gunicorn workers starting together agree on one key).
    """
    env = os.environ.get("JITTERLAB_SECRET_KEY")
    if env:
        return env
    return load_secret_file(instance_dir / "secret_key", "JITTERLAB_SECRET_KEY")


def load_secret_file(path: Path, env_name: str) -> str:
    """A random key kept in ``path``, created there once (exclusive create: workers starting together agree)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        key = path.read_text().strip()
        if key:
            return key
        raise RuntimeError(f"{path} is empty; delete it or set {env_name}") from None
    key = secrets.token_hex(32)
    with os.fdopen(fd, "w") as fh:
        fh.write(key)
    return key


def defaults() -> dict:
    return {
        "DATABASE_URL": default_database_url(),
        "MAX_CONTENT_LENGTH": MAX_CONTENT_LENGTH,
        "WEB_DIST": str(web_dist()),
        "AUTO_MIGRATE": True,
        "SESSION_COOKIE_HTTPONLY": True,
        "SESSION_COOKIE_SAMESITE": "Lax",
        "SESSION_COOKIE_SECURE": os.environ.get("JITTERLAB_SECURE_COOKIES") == "1",
        "WTF_CSRF_TIME_LIMIT": None,
        "SQLITE_BUSY_TIMEOUT_MS": 15000,
        "REPORT_BOOTSTRAP": 2000,
        "REPORT_SEED": 0,
        # How long a researcher's report view waits for the report process before it answers "being computed".
        "REPORT_WAIT_S": float(os.environ.get("JITTERLAB_REPORT_WAIT_S", "60")),
    }
