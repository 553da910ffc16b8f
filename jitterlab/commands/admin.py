"""jitterlab admin create / passwd: researcher accounts for /admin.

A server refuses weak passwords (zxcvbn score below 3, the demo's ``jitterlab`` among them) unless the demo setting
``JITTERLAB_DEMO=1`` is on; the error says why and how to choose a strong one.
"""

from __future__ import annotations

import argparse

HELP = "Manage researcher accounts (admin create / passwd --username U --password P)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="admin_command", metavar="ACTION", required=True)
    create = sub.add_parser("create", help="create a researcher account (password stored as a werkzeug hash)")
    create.add_argument("--username", required=True)
    create.add_argument("--password", help="a strong password (zxcvbn score >= 3; weak ones only with "
                                           "JITTERLAB_DEMO=1); asked for when left out")
    create.add_argument("--exist-ok", action="store_true",
                        help="succeed without change when the account exists (its password is kept)")
    passwd = sub.add_parser("passwd", help="set a new password (ends every session of that researcher)")
    passwd.add_argument("--username", required=True)
    passwd.add_argument("--password", help="the new password; asked for when left out")


def run(args: argparse.Namespace) -> int:
    import getpass

    from jitterlab.commands._server_db import migrated_session
    from server.admin.auth import create_researcher, set_password

    password = args.password if args.password is not None else getpass.getpass("Password: ")
    with migrated_session() as session:
        if args.admin_command == "passwd":
            set_password(session, args.username, password)
            print(f"researcher {args.username!r}: new password set; every session of the account has ended")
            return 0
        created = create_researcher(session, args.username, password, exist_ok=args.exist_ok)
    print(f"researcher {args.username!r}: {'created' if created else 'exists already (unchanged)'}")
    return 0
