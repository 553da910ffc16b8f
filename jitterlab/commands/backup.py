"""jitterlab backup --out FILE: a consistent backup of the survey database (DATABASE_URL) while the server runs."""

from __future__ import annotations

import argparse

HELP = "Back up the survey database to FILE (SQLite: online backup API; PostgreSQL: pg_dump custom format)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, metavar="FILE", help="the backup file to write (must not exist)")


def run(args: argparse.Namespace) -> int:
    from server.backup import backup
    from server.config import default_database_url

    out = backup(default_database_url(), args.out)
    print(f"backed up the survey database to {out} ({out.stat().st_size} bytes)")
    return 0
