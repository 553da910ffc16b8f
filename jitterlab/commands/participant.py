"""jitterlab participant delete SURVEY_ID PROLIFIC_PID: delete a participant who withdrew, with all their data."""

from __future__ import annotations

import argparse

HELP = ("Delete a participant who withdrew (participant delete SURVEY_ID PROLIFIC_PID): their rankings, feedback, "
        "fetches and screen-outs leave the database, every export and the report; only the count is kept.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="participant_command", metavar="ACTION", required=True)
    delete = sub.add_parser("delete", help="delete a participant and everything stored of them")
    delete.add_argument("survey_id", metavar="SURVEY_ID")
    delete.add_argument("prolific_pid", metavar="PROLIFIC_PID")


def run(args: argparse.Namespace) -> int:
    from jitterlab.commands._server_db import migrated_session
    from server.models import Survey
    from server.withdraw import delete_participant

    with migrated_session() as session:
        n = delete_participant(session, args.survey_id, args.prolific_pid)
        session.commit()
        total = session.get(Survey, args.survey_id).deletions  # type: ignore[union-attr]
    print(f"survey {args.survey_id!r}: deleted {n} participant{'s' if n != 1 else ''} and their answers "
          f"({total} deleted on withdrawal so far)")
    return 0
