"""What the report leaves out (attention checks, slow playback, flagged participants), said in numbers; the
frame-rate record in the CSV; CSV cells that a spreadsheet would run as formulas neutralised."""

from __future__ import annotations

import csv
import io
import zipfile

import pytest
from server_helpers import SQLITE_ONLY

from server import synthetic
from server.bundle import publish, read_bundle
from server.db import get_session
from server.report import build
from server.report.tidy import design_from_db, from_csv, rows_from_db, to_csv


def _publish(app, make_bundle, survey_id, analysis=None, **kwargs):
    path, manifest, key = make_bundle(survey_id=survey_id, **kwargs)
    if analysis is not None:
        manifest["analysis"] = analysis
        synthetic.write_bundle(path, manifest, key, {})
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()
    return key


def _report(app, survey_id, rows=None, **kwargs):
    with app.app_context():
        found = design_from_db(get_session(), survey_id)
        rows = rows_from_db(get_session(), survey_id) if rows is None else rows
    return build.compute(survey_id, rows, design=found, n_boot=50, with_figures=False, **kwargs), rows


def _ranker():
    return synthetic.thurstone_ranker(synthetic.THESIS_LIKE)


@SQLITE_ONLY
def test_sets_below_min_fps_are_left_out_and_the_record_is_in_the_csv(app, client, admin_client, make_bundle):
    analysis = {"alpha": 0.05, "power": 0.8, "effect": 0.5, "min_fps": 30, "exclude_flagged": False}
    key = _publish(app, make_bundle, "fps", analysis)

    def playback(rng, i, set_id):
        if i == 0:
            return None                                   # an old client: no record
        slow = i == 1 or (i == 2 and set_id == "jitter-aae-1")
        return {"fps": 12.5 if slow else 59.9, "hidden": i == 3 and set_id == "jitter-mpjpe-1", "frames": 300}

    synthetic.run_participants(client, "fps", key, 5, _ranker(), seed=1, playback=playback)
    rep, rows = _report(app, "fps")
    # Participant 1 played every set slowly, participant 2 one set: 9 answers of 8 + 1 left out.
    assert len(rep.excluded.low_fps) == 9 and {fps for _, _, fps in rep.excluded.low_fps} == {12.5}
    assert rep.n_rows == (5 * 8 - 9) * 6 and rep.n_participants == 4
    assert "9 answers played below 30 frames per second (analysis.min_fps) are left out." in rep.notes
    assert "8 answers carry no frame-rate record and are kept." in rep.notes
    assert "1 answers had the browser tab hidden during the set (kept)." in rep.notes
    # Participant 2 keeps the panel's other set: still in it, with one judgement fewer.
    assert rep.panels["jitter/aae"].n_participants == rep.panels["jitter/mpjpe"].n_participants == 4
    assert len(rep.panels["jitter/aae"].ranks["noisy"]) == 7 and len(rep.panels["jitter/mpjpe"].ranks["noisy"]) == 8
    assert sum(r["reason"] == "below_min_fps" for r in rep.tables["exclusions"]) == 9
    exported = admin_client.get("/admin/surveys/fps/export.csv").get_data(as_text=True)
    table = list(csv.DictReader(io.StringIO(exported)))
    seen = {(r["prolific_pid"], r["playback_fps"], r["tab_hidden"], r["playback_frames"]) for r in table}
    assert ("P0000", "", "", "") in seen and ("P0001", "12.5", "False", "300") in seen
    assert ("P0003", "59.9", "True", "300") in seen
    assert from_csv(exported) == rows
    html = admin_client.get("/admin/surveys/fps/report").get_data(as_text=True)
    assert "below 30 frames per second" in html and "below_min_fps" in html


@SQLITE_ONLY
def test_attention_check_answers_are_not_counted_as_judgements(app, client, admin_client, make_bundle):
    key = _publish(app, make_bundle, "checks", attention_check=True)
    synthetic.run_participants(client, "checks", key, 4, _ranker(), seed=2)
    rep, rows = _report(app, "checks")
    assert len(rows) == 4 * 9 * 6                       # the export keeps every answer, checks included
    assert rep.n_rows == 4 * 8 * 6 and rep.n_participants == 4
    assert rep.excluded.attention_answers == 4
    assert rep.notes[0].startswith("4 answers to attention-check sets are left out")
    html = admin_client.get("/admin/surveys/checks/report").get_data(as_text=True)
    assert f"{4 * 8 * 6} judgements in the statistics" in html


@SQLITE_ONLY
@pytest.mark.parametrize("exclude", [True, False])
def test_flagged_participants_are_left_out_only_when_the_analysis_says_so(app, client, make_bundle, exclude):
    analysis = {"alpha": 0.05, "power": 0.8, "effect": 0.5, "min_fps": 0, "exclude_flagged": exclude}
    key = _publish(app, make_bundle, "flags", analysis)
    created = synthetic.run_participants(client, "flags", key, 6, _ranker(), seed=3)
    _, rows = _report(app, "flags")
    # The server's quality checks fill quality_flags; here two participants carry flags as it would write them.
    marked = {created[0]["participant_id"]: "too_fast", created[1]["participant_id"]: "stimuli_not_fetched;too_fast"}
    rows = [{**r, "quality_flags": marked.get(r["participant_id"], "")} for r in rows]
    rep, _ = _report(app, "flags", rows=rows)
    assert set(rep.excluded.flagged) == set(marked) and rep.excluded.flag_counts == {"too_fast": 2,
                                                                                       "stimuli_not_fetched": 1}
    if exclude:
        assert rep.n_participants == 4 and rep.n_rows == 4 * 8 * 6
        assert "2 participants carry a quality flag and are left out: stimuli_not_fetched (1), too_fast (2)." \
            in rep.notes
    else:
        assert rep.n_participants == 6
        assert any(n.startswith("2 participants carry a quality flag and are kept") for n in rep.notes)
    assert from_csv(to_csv(rows)) == rows


@SQLITE_ONLY
def test_formula_cells_are_neutralised_in_every_csv(app, client, admin_client, make_bundle):
    key = _publish(app, make_bundle, "inject", attention_check=True)
    nasty = ["=HYPERLINK(\"http://x\")", "+1+1", "-2", "@SUM(A1)", "'=already quoted", "plain"]
    synthetic.run_participants(client, "inject", key, len(nasty), _ranker(), seed=4, prolific_pids=nasty)
    exported = admin_client.get("/admin/surveys/inject/export.csv").get_data(as_text=True)
    cells = {r["prolific_pid"] for r in csv.DictReader(io.StringIO(exported))}
    assert cells == {"'=HYPERLINK(\"http://x\")", "'+1+1", "'-2", "'@SUM(A1)", "''=already quoted", "plain"}
    assert {r["prolific_pid"] for r in from_csv(exported)} == set(nasty)   # read back exactly
    archive = zipfile.ZipFile(io.BytesIO(admin_client.get("/admin/surveys/inject/report.zip").data))
    for name in archive.namelist():
        if name.endswith(".csv"):
            for row in csv.reader(io.StringIO(archive.read(name).decode())):
                assert not any(cell[:1] in ("=", "+", "-", "@", "\t", "\r") for cell in row), (name, row)
    checks = archive.read("inject-report/tables/attention_checks.csv").decode()
    assert "'=HYPERLINK" in checks
