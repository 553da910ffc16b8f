"""Make the report's four box-plot panels for a seeded synthetic response set (docs/report-example.png).

    python -m research.report_example --out docs/report-example.png [--participants 24] [--seed 0]

Everything goes through the real path: a synthetic bundle is published into a temporary SQLite database,
simulated participants complete the survey through the participant API (Flask test client), and the report is
computed from the stored rankings. The same arguments give a byte-identical PNG.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path


def make_example(out: Path, participants: int = 24, seed: int = 0) -> dict:
    from server import create_app, synthetic
    from server.bundle import publish, read_bundle
    from server.db import get_session
    from server.report import build
    from server.report.tidy import rows_from_db

    if participants < 2:
        raise ValueError(f"participants must be at least 2, got {participants}")
    with tempfile.TemporaryDirectory(prefix="jitterlab-example-") as tmp:
        manifest, key, blobs = synthetic.make_bundle(sets_per_panel=2, seed=seed)
        path = synthetic.write_bundle(Path(tmp) / "bundle", manifest, key, blobs)
        app = create_app({"DATABASE_URL": f"sqlite:///{tmp}/example.sqlite3", "SECRET_KEY": "example"})
        with app.app_context():
            publish(get_session(), read_bundle(path))
            get_session().commit()
        synthetic.run_participants(app.test_client(), manifest["survey_id"], key, participants,
                                   synthetic.thurstone_ranker(synthetic.THESIS_LIKE), seed=seed)
        with app.app_context():
            rows = rows_from_db(get_session(), manifest["survey_id"])
        app.extensions["jitterlab_engine"].dispose()
    from server.report.design import from_bundle

    rep = build.compute(manifest["survey_id"], rows, n_boot=2000, seed=seed, design=from_bundle(manifest, key))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(rep.figures["panels.png"])
    return {"participants": rep.n_participants, "friedman": rep.tables["friedman"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/report-example.png"))
    parser.add_argument("--participants", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        summary = make_example(args.out, args.participants, args.seed)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} ({summary['participants']} simulated participants)")
    for row in summary["friedman"]:
        print(f"  {row['panel']:<20} Friedman p={row['p']:<10} W={row['kendall_w']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
