"""jitterlab admin create: researcher accounts for /admin."""

from __future__ import annotations

import argparse

HELP = "Manage researcher accounts (admin create --username U --password P)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="admin_command", metavar="ACTION", required=True)
    create = sub.add_parser("create", help="create a researcher account (password stored as a werkzeug hash)")
    create.add_argument("--username", required=True)
    create.add_argument("--password", help="at least 8 characters; asked for when left out")
    create.add_argument("--exist-ok", action="store_true",
                        help="succeed without change when the account exists (its password is kept)")


def run(args: argparse.Namespace) -> int:
    import getpass

    from jitterlab.commands._server_db import migrated_session
    from server.admin.auth import create_researcher

    password = args.password if args.password is not None else getpass.getpass("Password: ")
    with migrated_session() as session:
        created = create_researcher(session, args.username, password, exist_ok=args.exist_ok)
    print(f"researcher {args.username!r}: {'created' if created else 'exists already (unchanged)'}")
    return 0
