"""jitterlab restore FILE: replace the survey database (DATABASE_URL) by a backup made with `jitterlab backup`."""

from __future__ import annotations

import argparse

HELP = "Restore the survey database from a backup FILE (replaces what it holds; stop the server first)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="a backup written by `jitterlab backup`")


def run(args: argparse.Namespace) -> int:
    from server.backup import restore
    from server.config import default_database_url
    from server.db import make_engine, upgrade

    url = default_database_url()
    restore(url, args.file)
    engine = make_engine(url)
    try:
        upgrade(engine)  # a backup from an older release is brought to this release's schema
    finally:
        engine.dispose()
    print(f"restored the survey database from {args.file}")
    return 0
