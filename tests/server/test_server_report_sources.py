"""The report's inputs are the same whichever database stored the answers.

The report (statistics, figures, exclusions) is computed from tidy rows and the published design; its tests run on
SQLite (``SQLITE_ONLY``). What a database does for it is shown here on both at once: the same participants, sent
through the real API to a SQLite file and to PostgreSQL, give the same rows, design, quality flags, researcher CSV
and report; and an answer added later changes the answers' revision on both (the worker's own connection to each
database is in ``test_server_report.py::test_report_page_and_zip``)."""

from __future__ import annotations

import csv
import io

from server_helpers import copy_sqlite, csrf_token, emptied_postgres

from server import create_app, synthetic
from server.admin.auth import create_researcher
from server.bundle import publish, read_bundle
from server.db import get_session
from server.report import build, cache
from server.report.tidy import design_from_db, rows_from_db

# Columns that name a participant or a moment: they differ between any two runs, on any database.
_RUN_SPECIFIC = ("participant_id", "answered_at", "started_at", "completed_at")
ANALYSIS = {"alpha": 0.05, "power": 0.8, "effect": 0.5, "min_fps": 30, "exclude_flagged": True}


def _playback(rng, i, set_id):
    if i == 0:
        return None                                          # an old client: no record
    return {"fps": 12.5 if i == 1 else 59.9, "hidden": i == 3 and set_id == "jitter-mpjpe-1", "frames": 300}


def _inputs(url: str, bundle, web_dist) -> dict:
    """Publish ``bundle``, send the participants, read back everything the report is made from."""
    app = create_app({"TESTING": True, "DATABASE_URL": url, "SECRET_KEY": "x", "WEB_DIST": str(web_dist),
                      "RATELIMIT_ENABLED": False})
    try:
        with app.app_context():
            publish(get_session(), read_bundle(bundle))
            get_session().commit()
            create_researcher(get_session(), "alice", "correct horse")
        client = app.test_client()
        key = read_bundle(bundle).key
        ranker = synthetic.thurstone_ranker(synthetic.THESIS_LIKE)
        created = synthetic.run_participants(client, "sources", key, 5, ranker, seed=1, playback=_playback)
        created += synthetic.run_participants(client, "sources", key, 1, ranker, seed=2, complete=False,
                                              prolific_pids=["LATE"])
        admin = app.test_client()
        admin.post("/admin/login", data={"username": "alice", "password": "correct horse",
                                         "csrf_token": csrf_token(admin.get("/admin/login").get_data(as_text=True))})
        with app.app_context():
            session = get_session()
            rows = rows_from_db(session, "sources")
            design = design_from_db(session, "sources")
            before = cache.revision(session, "sources", 50, 0)
        export = admin.get("/admin/surveys/sources/export.csv").get_data(as_text=True)
        synthetic.run_participants(client, "sources", key, 1, ranker, seed=3, prolific_pids=["LATER"])
        with app.app_context():
            after = cache.revision(get_session(), "sources", 50, 0)
    finally:
        app.extensions["jitterlab_engine"].dispose()
    alias = {c["participant_id"]: f"p{i}" for i, c in enumerate(created)}
    # The participants by their order of arrival; the moments blank: what remains must be equal.
    rows = [{**r, "participant_id": alias[r["participant_id"]], **dict.fromkeys(_RUN_SPECIFIC[1:], "")}
            for r in rows]
    table = [{**r, "participant_id": alias[r["participant_id"]], **dict.fromkeys(_RUN_SPECIFIC[1:], "")}
             for r in csv.DictReader(io.StringIO(export))]
    rep = build.compute("sources", rows, design=design, n_boot=50, seed=0, with_figures=False)
    return {"rows": rows, "design": design, "export": table, "revision_moved": before != after,
            "report": (rep.n_rows, rep.n_participants, rep.notes, rep.tables)}
def test_sqlite_and_postgres_give_the_report_the_same_inputs(tmp_path, migrated_sqlite, postgres_url, web_dist):
    manifest, key, blobs = synthetic.make_bundle(survey_id="sources", attention_check=True)
    manifest["analysis"] = ANALYSIS
    bundle = synthetic.write_bundle(tmp_path / "bundle", manifest, key, blobs)
    lite = _inputs(copy_sqlite(migrated_sqlite, tmp_path / "sources.sqlite3"), bundle, web_dist)
    pg = _inputs(emptied_postgres(postgres_url), bundle, web_dist)
    assert lite["rows"] and len(lite["rows"]) == len(pg["rows"])
    for i, (a, b) in enumerate(zip(lite["rows"], pg["rows"], strict=True)):
        assert a == b, f"row {i}: SQLite {a} != PostgreSQL {b}"
    # The rows exercise what the report reads from them: slow playback, a hidden tab, a check set, a flag.
    assert {r["playback_fps"] for r in lite["rows"]} == {None, 12.5, 59.9}
    assert any(r["tab_hidden"] for r in lite["rows"]) and any(r["is_attention_check"] for r in lite["rows"])
    assert any(r["quality_flags"] for r in lite["rows"]), "no participant carries a quality flag"
    assert lite["design"] == pg["design"]
    assert lite["export"] == pg["export"] and len(lite["export"]) == len(lite["rows"])
    assert lite["revision_moved"] and pg["revision_moved"]
    assert lite["report"] == pg["report"]
