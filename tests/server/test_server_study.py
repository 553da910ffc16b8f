"""Running a real study (issue 26): open, pause and close with a cap and a close time; a participant's place kept
by token or Prolific id + session; required Prolific ids; withdrawal; pseudonymised exports; the shown time and
speed in the quality flags; per-survey limits and lab mode. Real requests and the real CLI, SQLite and PostgreSQL."""

from __future__ import annotations

import csv
import datetime as dt
import hashlib
import hmac
import io

import pytest
from server_helpers import csrf_token, start
from sqlalchemy import func, select

from jitterlab.cli import main as cli
from server.assignment import set_ids_in_order
from server.bundle import publish, read_bundle
from server.db import get_session
from server.models import Participant, Ranking, Screenout, StimulusFetch, Survey

URL = "/api/v1/surveys/{}/participants"


@pytest.fixture
def db_env(monkeypatch, database_url):
    monkeypatch.setenv("DATABASE_URL", database_url)
    return database_url


def _publish(app, make_bundle, **kwargs) -> str:
    path, manifest, _ = make_bundle(**kwargs)
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()
    return manifest["survey_id"]


def _answer(client, body, headers, set_id, **extra):  # type: ignore[no-untyped-def]
    return client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{set_id}",
                      json={"ranking": list("ABCDEF"), **extra}, headers=headers)


def _csv(admin_client, path: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO(admin_client.get(path).get_data(as_text=True))))


def test_pause_close_cap_and_close_time_from_the_cli(app, client, published, db_env, capsys):
    inside, headers = start(client, prolific_pid="IN", session_id="S-IN")
    sets = set_ids_in_order(inside["assignment"])
    assert cli(["survey", "pause", "synthetic"]) == 0
    refused = client.post(URL.format("synthetic"), json={"prolific_pid": "NEW", "session_id": "S"})
    assert refused.status_code == 410 and refused.get_json()["error"]["code"] == "survey_paused"
    assert client.get("/api/v1/surveys/synthetic").get_json()["status"] == "paused"
    # whoever is in goes on and finishes, and the answers count
    assert all(_answer(client, inside, headers, s).status_code == 200 for s in sets)
    assert cli(["survey", "close", "synthetic"]) == 0
    assert client.post(f"/api/v1/participants/{inside['participant_id']}/complete",
                       headers=headers).status_code == 200
    assert client.post(URL.format("synthetic"), json={}).get_json()["error"]["code"] == "survey_closed"
    assert cli(["survey", "open", "synthetic", "--max-participants", "2"]) == 0
    assert client.post(URL.format("synthetic"), json={}).status_code == 201
    full = client.post(URL.format("synthetic"), json={})
    assert full.status_code == 410 and full.get_json()["error"]["code"] == "survey_full"
    past = (dt.datetime.now(dt.UTC) - dt.timedelta(minutes=1)).isoformat()
    assert cli(["survey", "open", "synthetic", "--no-caps", "--closes-at", past]) == 0
    assert client.post(URL.format("synthetic"), json={}).get_json()["error"]["code"] == "survey_closed"
    assert cli(["survey", "open", "synthetic", "--no-caps"]) == 0
    assert client.post(URL.format("synthetic"), json={}).status_code == 201
    capsys.readouterr()
    assert cli(["survey", "pause", "nope"]) == 2
    assert "no published survey 'nope'" in capsys.readouterr().err
    with app.app_context():
        assert get_session().scalar(select(func.count()).select_from(Participant)) == 3


def test_the_dashboard_opens_pauses_and_closes(admin_client, client, published):
    page = admin_client.get("/admin/surveys/synthetic").get_data(as_text=True)
    assert 'data-testid="survey-status">This survey is <strong>open</strong>' in page
    for action, code in (("pause", "survey_paused"), ("close", "survey_closed")):
        resp = admin_client.post("/admin/surveys/synthetic/state", data={"action": action,
                                                                         "csrf_token": csrf_token(page)})
        assert resp.status_code == 302
        assert client.post(URL.format("synthetic"), json={}).get_json()["error"]["code"] == code
    assert admin_client.post("/admin/surveys/synthetic/state", data={"action": "open"}).status_code == 400  # CSRF
    admin_client.post("/admin/surveys/synthetic/state", data={"action": "open", "csrf_token": csrf_token(page)})
    assert client.post(URL.format("synthetic"), json={}).status_code == 201


def test_the_same_prolific_id_from_another_session_takes_over_nothing(app, admin_client, client, published):
    first, first_h = start(client, prolific_pid="P1", session_id="S1")
    other = client.post(URL.format("synthetic"), json={"prolific_pid": "P1", "session_id": "S2"})
    assert other.status_code == 201 and other.get_json()["participant_id"] != first["participant_id"]
    # the first participant's token still works: nobody locked them out
    assert client.get(f"/api/v1/participants/{first['participant_id']}", headers=first_h).status_code == 200
    again = client.post(URL.format("synthetic"), json={"prolific_pid": "P1", "session_id": "S1"})
    assert again.status_code == 200 and again.get_json()["participant_id"] == first["participant_id"]
    rows = {r["participant_id"]: r for r in _csv(admin_client, "/admin/surveys/synthetic/participants.csv")}
    dup = rows[other.get_json()["participant_id"]]
    assert dup["duplicate_of"] == first["participant_id"] and "duplicate_prolific_id" in dup["quality_flags"]
    assert "duplicate_prolific_id" not in rows[first["participant_id"]]["quality_flags"]


def test_starts_without_a_prolific_id(app, admin_client, client, make_bundle):
    required = _publish(app, make_bundle, survey_id="required", study={})  # default: a completion code is set
    resp = client.post(URL.format(required), json={"session_id": "S"})
    assert resp.status_code == 403 and resp.get_json()["error"]["code"] == "prolific_id_required"
    assert client.post(URL.format(required), json={"prolific_pid": "P", "session_id": "S"}).status_code == 201
    optional = _publish(app, make_bundle, survey_id="optional", study={"require_prolific": False})
    body, _ = start(client, optional)
    rows = _csv(admin_client, f"/admin/surveys/{optional}/participants.csv")
    assert rows[0]["participant_id"] == body["participant_id"] and rows[0]["quality_flags"] == "no_prolific_id"


def _withdrawing(client, headers_of=None):  # type: ignore[no-untyped-def]
    body, headers = start(client, prolific_pid="LEAVER", session_id="S-L")
    sets = [st for sec in body["assignment"]["sections"] for st in sec["sets"]]
    client.get(sets[0]["stimuli"][0]["url"])
    assert _answer(client, body, headers, sets[0]["set_id"]).status_code == 200
    client.put(f"/api/v1/participants/{body['participant_id']}/feedback", json={"answers": {"comments": "bye"}},
               headers=headers)
    client.post("/api/v1/surveys/synthetic/screenouts", json={"reason": "declined", "prolific_pid": "LEAVER"})
    stay, stay_h = start(client, prolific_pid="STAYS", session_id="S-S")
    assert _answer(client, stay, stay_h, set_ids_in_order(stay["assignment"])[0]).status_code == 200
    return body


def _leaver_rows(app) -> list[int]:
    with app.app_context():
        s = get_session()
        return [s.scalar(select(func.count()).select_from(t).where(c)) for t, c in (
            (Participant, Participant.prolific_pid == "LEAVER"), (Screenout, Screenout.prolific_pid == "LEAVER"),
            (Ranking, Ranking.participant_pk.not_in(select(Participant.id))),
            (StimulusFetch, StimulusFetch.participant_pk.not_in(select(Participant.id))))]


def test_withdrawal_from_the_cli_leaves_no_trace(app, admin_client, client, published, db_env, capsys):
    _withdrawing(client)
    exports = ("export.csv", "participants.csv", "feedback.csv")
    assert all("LEAVER" in admin_client.get(f"/admin/surveys/synthetic/{e}").get_data(as_text=True) for e in exports)
    assert cli(["participant", "delete", "synthetic", "LEAVER"]) == 0
    assert "deleted 1 participant" in capsys.readouterr().out
    assert _leaver_rows(app) == [0, 0, 0, 0]
    for e in exports:
        text = admin_client.get(f"/admin/surveys/synthetic/{e}").get_data(as_text=True)
        assert "LEAVER" not in text and ("STAYS" in text or e == "feedback.csv")
    with app.app_context():
        assert get_session().get(Survey, "synthetic").deletions == 1
    assert "Deleted on withdrawal so far: <strong data-testid=\"deletions\">1</strong>" in admin_client.get(
        "/admin/surveys/synthetic").get_data(as_text=True)
    assert cli(["participant", "delete", "synthetic", "LEAVER"]) == 2
    assert "no participant of survey 'synthetic' has this Prolific id" in capsys.readouterr().err


def test_withdrawal_from_the_dashboard_asks_first(app, admin_client, client, published):
    _withdrawing(client)
    token = csrf_token(admin_client.get("/admin/surveys/synthetic").get_data(as_text=True))
    ask = admin_client.post("/admin/surveys/synthetic/withdraw", data={"prolific_pid": "LEAVER", "csrf_token": token})
    assert ask.status_code == 200 and "This deletes <strong>1</strong> participant" in ask.get_data(as_text=True)
    assert _leaver_rows(app)[0] == 1  # nothing deleted before the confirmation
    done = admin_client.post("/admin/surveys/synthetic/withdraw",
                             data={"prolific_pid": "LEAVER", "confirm": "yes", "csrf_token": token})
    assert done.status_code == 302 and "deleted=1" in done.headers["Location"]
    assert _leaver_rows(app) == [0, 0, 0, 0]


def test_pseudonymised_export_hashes_prolific_ids_with_the_key(admin_client, client, published, monkeypatch):
    monkeypatch.setenv("JITTERLAB_PSEUDONYM_KEY", "a key kept apart from the data")
    start(client, prolific_pid="PID-A", session_id="SES-A")
    start(client, prolific_pid="PID-B", session_id="SES-B")
    expect = {pid: "psn-" + hmac.new(b"a key kept apart from the data", pid.encode(), hashlib.sha256).hexdigest()[:20]
              for pid in ("PID-A", "PID-B", "SES-A", "SES-B")}
    text = admin_client.get("/admin/surveys/synthetic/participants.csv?pseudonymise=1").get_data(as_text=True)
    assert "PID-A" not in text and "SES-A" not in text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert {(r["prolific_pid"], r["session_id"]) for r in rows} == {(expect["PID-A"], expect["SES-A"]),
                                                                   (expect["PID-B"], expect["SES-B"])}


def test_the_speed_flag_uses_the_time_the_set_was_shown(app, admin_client, client, make_bundle, published):
    fast_ok = _publish(app, make_bundle, survey_id="speedy", study={"require_prolific": False, "allow_speed": True})
    body, h = start(client, fast_ok)
    sets = [st for sec in body["assignment"]["sections"] for st in sec["sets"]]
    for st in sets:  # preloaded long ago: the fetch time says nothing about when the set was watched
        client.get(st["stimuli"][0]["url"])
    # 5 s sets: shown 2 s at 4x (8 s of animation) is one loop; shown 2 s at 1x with no loop is too fast
    assert _answer(client, body, h, sets[0]["set_id"], seconds_shown=2.0, loops_watched=1, speed=4).status_code == 200
    quick, qh = start(client, fast_ok)
    assert _answer(client, quick, qh, sets[0]["set_id"], seconds_shown=2.0, loops_watched=0).status_code == 200
    rows = {r["participant_id"]: r for r in _csv(admin_client, f"/admin/surveys/{fast_ok}/participants.csv")}
    assert "ranked_before_one_loop" not in rows[body["participant_id"]]["quality_flags"]
    assert "ranked_before_one_loop" in rows[quick["participant_id"]]["quality_flags"]
    speeds = {(r["participant_id"], r["speed"]) for r in _csv(admin_client, f"/admin/surveys/{fast_ok}/export.csv")}
    assert speeds == {(body["participant_id"], "4.0"), (quick["participant_id"], "1.0")}
    plain, ph = start(client)  # the default synthetic survey does not allow jl_speed
    refused = _answer(client, plain, ph, set_ids_in_order(plain["assignment"])[0], speed=4)
    assert refused.status_code == 422 and refused.get_json()["error"]["code"] == "speed_not_allowed"


def test_limits_per_survey_and_lab_mode(database_url, web_dist, make_bundle):
    from server import create_app

    app = create_app({"TESTING": True, "DATABASE_URL": database_url, "SECRET_KEY": "s", "WEB_DIST": str(web_dist),
                      "RATELIMIT_STORAGE_URI": "memory://"})
    try:
        tight = _publish(app, make_bundle, survey_id="tight", study={"require_prolific": False,
                                                                     "limits": {"starts": "3 per minute"}})
        lab = _publish(app, make_bundle, survey_id="lab", study={"require_prolific": False, "lab_mode": True})
        default = _publish(app, make_bundle, survey_id="default")
        client = app.test_client()
        codes = [client.post(URL.format(tight), json={}).status_code for _ in range(4)]
        assert codes == [201, 201, 201, 429]
        # today's default: 30 a minute from one address; a lab behind one address gets 600
        assert [client.post(URL.format(default), json={}).status_code for _ in range(31)][-2:] == [201, 429]
        assert all(client.post(URL.format(lab), json={}).status_code == 201 for _ in range(40))
    finally:
        app.extensions["jitterlab_engine"].dispose()
