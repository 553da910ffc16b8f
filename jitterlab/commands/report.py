"""jitterlab report SURVEY_ID --out DIR: the researcher's report offline (figures and CSV tables)."""

from __future__ import annotations

import argparse

HELP = "Write a survey's report (PNG/SVG figures, CSV tables, tidy responses) from the database to a folder."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("survey_id", metavar="SURVEY_ID")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    parser.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")


def run(args: argparse.Namespace) -> int:
    if args.bootstrap < 1:
        raise ValueError(f"--bootstrap must be at least 1, got {args.bootstrap}")
    from jitterlab.commands._server_db import migrated_session
    from server.report import build
    from server.report.tidy import design_from_db, rows_from_db

    with migrated_session() as session:
        rows = rows_from_db(session, args.survey_id)
        design = design_from_db(session, args.survey_id)
    rep = build.compute(args.survey_id, rows, n_boot=args.bootstrap, seed=args.seed, design=design)
    written = build.write_dir(rep, args.out)
    print(f"report for {args.survey_id!r}: {rep.n_participants} participants, {len(written)} files in {args.out}")
    for row in rep.tables["friedman"]:
        print(f"  {row['panel']:<20} n={row['n_participants']:<4} Friedman p={row['p'] or '-':<10} "
              f"W={row['kendall_w']}")
    for note in rep.notes:
        print(f"  note: {note}")
    return 0
