"""jitterlab survey open|pause|close SURVEY_ID: whether a published survey takes new participants."""

from __future__ import annotations

import argparse
import datetime as dt

HELP = ("Open, pause or close a published survey (only an open one takes new participants; those already in "
        "can always finish); open takes an optional --max-participants and --closes-at.")


def _when(text: str) -> dt.datetime:
    try:
        when = dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an ISO 8601 date and time") from None
    if when.tzinfo is None:
        raise argparse.ArgumentTypeError(f"{text!r} has no time zone (write e.g. 2027-01-31T18:00:00Z)")
    return when


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="survey_command", metavar="ACTION", required=True)
    opened = sub.add_parser("open", help="take new participants")
    opened.add_argument("survey_id", metavar="SURVEY_ID")
    opened.add_argument("--max-participants", type=int, metavar="N",
                        help="stop taking new ones at N participants (completed plus in progress)")
    opened.add_argument("--closes-at", type=_when, metavar="WHEN", help="close at this time (ISO 8601, with zone)")
    opened.add_argument("--no-caps", action="store_true", help="remove the cap and the close time")
    for name, what in (("pause", "take no new participants for now"), ("close", "take no new participants")):
        sub.add_parser(name, help=what).add_argument("survey_id", metavar="SURVEY_ID")


def run(args: argparse.Namespace) -> int:
    from jitterlab.commands._server_db import migrated_session
    from server import study

    state = {"open": "open", "pause": "paused", "close": "closed"}[args.survey_command]
    with migrated_session() as session:
        survey = study.set_state(session, args.survey_id, state,
                                 max_participants=getattr(args, "max_participants", None),
                                 closes_at=getattr(args, "closes_at", None),
                                 clear_caps=getattr(args, "no_caps", False))
        session.commit()
        now = study.status(session, survey)
        caps = [f"cap {survey.max_participants}" if survey.max_participants else "",
                f"closes at {survey.closes_at.isoformat()}" if survey.closes_at else ""]
    extra = ", ".join(c for c in caps if c)
    print(f"survey {args.survey_id!r}: {state}" + (f" ({extra})" if extra else "")
          + (f"; now {now}: no new participants, those already in can finish" if now != "open" else ""))
    return 0
