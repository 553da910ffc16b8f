"""Back up and restore the survey database: SQLite through its online backup API (a consistent copy while the
server runs), PostgreSQL through ``pg_dump`` / ``pg_restore`` (custom format). ``jitterlab backup`` and
``jitterlab restore`` call these; server/deploy/README.md has the schedule and the restore drill."""

from __future__ import annotations

import contextlib
import glob
import shutil
import sqlite3
import subprocess
from pathlib import Path

from sqlalchemy.engine import make_url

SQLITE_MAGIC = b"SQLite format 3\x00"
PG_MAGIC = b"PGDMP"


def _sqlite_path(url: str) -> Path | None:
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite":
        return None
    if not parsed.database or parsed.database == ":memory:":
        raise ValueError(f"DATABASE_URL={url}: an in-memory database cannot be backed up")
    return Path(parsed.database)


def _libpq(url: str) -> str:
    # pg_dump speaks libpq's URL, without SQLAlchemy's "+driver".
    return make_url(url).set(drivername="postgresql").render_as_string(hide_password=False)


def _tool(name: str) -> str:
    found = shutil.which(name) or next(iter(sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"), reverse=True)),
                                       None)
    if found is None:
        raise ValueError(f"{name} is not installed (Debian: apt-get install postgresql-client)")
    return found


def _run(cmd: list[str]) -> None:
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise ValueError(f"{Path(cmd[0]).name} failed (exit {done.returncode}): {last}")


def _copy(source: Path, target: Path) -> None:
    with contextlib.closing(sqlite3.connect(source)) as src, contextlib.closing(sqlite3.connect(target)) as dst:
        src.backup(dst)


def backup(url: str, out: str | Path) -> Path:
    """Write a backup of the database at ``url`` to ``out`` (refused when ``out`` exists)."""
    out = Path(out)
    if out.exists():
        raise ValueError(f"--out {out}: the file exists; choose a new name (a backup never overwrites one)")
    out.parent.mkdir(parents=True, exist_ok=True)
    path = _sqlite_path(url)
    if path is not None:
        if not path.is_file():
            raise ValueError(f"DATABASE_URL: {path} does not exist")
        _copy(path, out)  # page by page, consistent even while the server writes
        return out
    _run([_tool("pg_dump"), "--format=custom", "--no-owner", f"--file={out}", _libpq(url)])
    return out


def restore(url: str, file: str | Path) -> None:
    """Replace the contents of the database at ``url`` by the backup ``file`` (of the same kind of database)."""
    file = Path(file)
    if not file.is_file():
        raise ValueError(f"{file}: file not found")
    head = file.read_bytes()[:16]
    path = _sqlite_path(url)
    if path is not None:
        if head != SQLITE_MAGIC:
            raise ValueError(f"{file}: not a SQLite backup, and DATABASE_URL is a SQLite database")
        path.parent.mkdir(parents=True, exist_ok=True)
        _copy(file, path)  # the live file is rewritten under SQLite's own locks
        return
    if not head.startswith(PG_MAGIC):
        raise ValueError(f"{file}: not a pg_dump custom-format backup, and DATABASE_URL is a PostgreSQL database")
    _run([_tool("pg_restore"), "--clean", "--if-exists", "--no-owner", "--single-transaction",
          f"--dbname={_libpq(url)}", str(file)])
