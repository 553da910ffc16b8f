"""CSV formula injection (OWASP): every text cell a spreadsheet would run is neutralised, reversibly; the feedback
answers are exported as their own tidy CSV, joined to the responses by participant id."""

from __future__ import annotations

import csv
import io

import pytest
from server_helpers import start

from server.assignment import set_ids_in_order
from server.csvsafe import neutralise, restore, write_csv

HOSTILE = ["=HYPERLINK(\"http://evil.example\",\"x\")", "+1+1", "-2+3", "@SUM(A1)", "\t=1", "\r=1", "'=1", "'",
           "plain", "", "a=b"]


@pytest.mark.parametrize("text", HOSTILE)
def test_neutralise_is_owasp_and_reversible(text):
    cell = neutralise(text)
    assert not str(cell).startswith(("=", "+", "-", "@", "\t", "\r")), cell
    assert restore(cell) == text
    assert neutralise(-1.5) == -1.5 and neutralise(3) == 3 and neutralise(True) is True and neutralise(None) is None


def test_write_csv_neutralises_every_text_cell_and_reads_back():
    rows = [{"a": t, "b": i, "c": None} for i, t in enumerate(HOSTILE)]
    text = write_csv(["a", "b", "c"], rows)
    read = list(csv.DictReader(io.StringIO(text)))
    assert [r["a"][:1] for r in read if r["a"]] == [("'" if t[:1] in "=+-@\t\r'" else t[:1]) for t in HOSTILE if t]
    assert [restore(r["a"]) for r in read] == HOSTILE and [r["b"] for r in read] == [str(i) for i in range(11)]
    assert all(r["c"] == "" for r in read)


def test_feedback_export_is_tidy_and_neutralised(admin_client, client, published):
    manifest, _ = published
    body, headers = start(client, prolific_pid="@SUM(1+1)")
    pid = body["participant_id"]
    for set_id in set_ids_in_order(body["assignment"]):
        client.put(f"/api/v1/participants/{pid}/rankings/{set_id}", json={"ranking": list("ABCDEF")},
                   headers=headers)
    answers = {"difficulty": 4, "comments": "=cmd|' /C calc'!A0"}
    assert client.put(f"/api/v1/participants/{pid}/feedback", json={"answers": answers},
                      headers=headers).status_code == 200
    other, _ = start(client)  # no feedback: no rows
    resp = admin_client.get("/admin/surveys/synthetic/feedback.csv")
    assert resp.status_code == 200 and resp.mimetype == "text/csv"
    assert 'filename="synthetic-feedback.csv"' in resp.headers["Content-Disposition"]
    rows = list(csv.DictReader(io.StringIO(resp.get_data(as_text=True))))
    questions = [q["id"] for q in manifest["feedback"]]
    assert [r["question_id"] for r in rows] == questions
    assert {r["participant_id"] for r in rows} == {pid} and other["participant_id"] not in resp.get_data(as_text=True)
    by_q = {r["question_id"]: r for r in rows}
    assert by_q["difficulty"]["answer"] == "4" and by_q["difficulty"]["kind"] == "scale"
    assert by_q["comments"]["answer"] == "'=cmd|' /C calc'!A0" and restore(by_q["comments"]["answer"]) == answers[
        "comments"]
    assert all(r["prolific_pid"] == "'@SUM(1+1)" for r in rows)
    assert admin_client.get("/admin/surveys/nope/feedback.csv").status_code == 404
    assert client.get("/admin/surveys/synthetic/feedback.csv").status_code == 302  # researchers only
