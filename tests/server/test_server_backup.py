"""Backup and restore (`jitterlab backup --out FILE`, `jitterlab restore FILE`) on SQLite (online backup API) and
PostgreSQL (pg_dump / pg_restore): a restore gives back exactly the exports of the original; and the report,
computed in its own process and cached by the answers' revision."""

from __future__ import annotations

from server_helpers import start

from jitterlab.cli import main as cli
from server import synthetic
from server.assignment import set_ids_in_order

EXPORTS = ("export.csv", "participants.csv", "feedback.csv")


def _exports(admin_client) -> dict[str, bytes]:
    return {e: admin_client.get(f"/admin/surveys/synthetic/{e}").data for e in EXPORTS}


def test_a_restore_gives_back_the_exports_of_the_original(app, admin_client, client, published, monkeypatch,
                                                          database_url, tmp_path, capsys):
    monkeypatch.setenv("DATABASE_URL", database_url)
    _, key = published
    synthetic.run_participants(client, "synthetic", key, 3, synthetic.thurstone_ranker(synthetic.THESIS_LIKE))
    original = _exports(admin_client)
    assert cli(["backup", "--out", str(tmp_path / "survey.backup")]) == 0
    assert cli(["backup", "--out", str(tmp_path / "survey.backup")]) == 2  # never overwrites a backup
    # the database moves on after the backup: a new participant, a withdrawal
    body, headers = start(client, prolific_pid="LATE", session_id="S")
    client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{set_ids_in_order(body['assignment'])[0]}",
               json={"ranking": list("ABCDEF")}, headers=headers)
    changed = _exports(admin_client)
    assert changed != original
    app.extensions["jitterlab_engine"].dispose()  # the server is stopped for a restore
    capsys.readouterr()
    assert cli(["restore", str(tmp_path / "survey.backup")]) == 0
    assert _exports(admin_client) == original
    assert cli(["restore", str(tmp_path / "missing.backup")]) == 2
    assert "file not found" in capsys.readouterr().err


def test_the_report_is_cached_by_the_answers_revision(app, admin_client, client, published):
    app.config["REPORT_BOOTSTRAP"] = 20  # two computations on a shared machine: the figures matter, not the CIs
    _, key = published
    synthetic.run_participants(client, "synthetic", key, 4, synthetic.thurstone_ranker(synthetic.THESIS_LIKE))
    assert "Report: not computed yet" in admin_client.get("/admin/surveys/synthetic").get_data(as_text=True)
    first = admin_client.get("/admin/surveys/synthetic/report").get_data(as_text=True)
    assert "from the current answers" in first and "Friedman" in first
    stamp = first.split('data-testid="report-computed">Computed at ')[1][:19]
    assert f"computed at\n   {stamp}" in admin_client.get("/admin/surveys/synthetic").get_data(as_text=True)
    again = admin_client.get("/admin/surveys/synthetic/report").get_data(as_text=True)
    assert again.split('data-testid="report-computed">Computed at ')[1][:19] == stamp  # served from the cache
    synthetic.run_participants(client, "synthetic", key, 1, synthetic.thurstone_ranker(synthetic.THESIS_LIKE),
                               seed=9)
    later = admin_client.get("/admin/surveys/synthetic/report").get_data(as_text=True)
    assert "from the current answers" in later and later.split("Computed at ")[1][:19] != stamp
    assert admin_client.get("/admin/surveys/synthetic/report.zip").data[:2] == b"PK"
