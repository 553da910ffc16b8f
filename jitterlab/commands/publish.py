"""jitterlab publish BUNDLE: import a built stimulus bundle into the survey database."""

from __future__ import annotations

import argparse

HELP = "Import a built bundle (manifest.json, key.json, stimuli/) into the survey database (DATABASE_URL)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bundle", metavar="BUNDLE", help="bundle directory written by `jitterlab build`")
    parser.add_argument("--replace", action="store_true",
                        help="replace a published survey of the same id whose bundle changed "
                             "(refused once participants have started it)")


def run(args: argparse.Namespace) -> int:
    from jitterlab.commands._server_db import migrated_session
    from server.bundle import publish, read_bundle
    from server.stimuli_files import ENV_DIR, export, stimuli_dir

    bundle = read_bundle(args.bundle)
    directory = stimuli_dir()
    new_files = export(bundle, directory) if directory is not None else 0  # before the database: may refuse
    with migrated_session() as session:
        outcome = publish(session, bundle, replace=args.replace)
        session.commit()
    messages = {"created": "published", "unchanged": "already published, unchanged", "replaced": "replaced"}
    files = f"; {new_files} new files in {ENV_DIR}={directory}" if directory is not None else ""
    print(f"survey {bundle.survey_id!r}: {messages[outcome]} ({len(bundle.stimuli)} stimuli, "
          f"bundle sha256 {bundle.sha256[:12]}{files}); participant link: /s/{bundle.survey_id}")
    return 0
