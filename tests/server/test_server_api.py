"""The participant API against contracts section 4: responses, the validation table, idempotency, tokens."""

from __future__ import annotations

import json

import pytest
from server_helpers import start

from server.assignment import set_ids_in_order


def first_set(body):
    return body["assignment"]["sections"][0]["sets"][0]


def test_survey_info_hides_the_key(client, published):
    manifest, _ = published
    resp = client.get("/api/v1/surveys/synthetic")
    assert resp.status_code == 200
    body = resp.get_json()
    assert body["n_sets"] == 8 and body["labels"] == list("ABCDEF")
    assert body["training"]["set_id"] == "training"
    assert [s["label"] for s in body["training"]["stimuli"]] == list("ABCDEF")
    text = resp.get_data(as_text=True)
    for word in ("variant", "bspline", "savgol", "ground_truth", "priority", "metrics"):
        assert word not in text


def test_create_participant_gives_a_full_assignment(client, published):
    manifest, key = published
    body, _ = start(client, prolific_pid="P1", study_id="S1", session_id="X1")
    sections = body["assignment"]["sections"]
    assert sorted(s["section_id"] for s in sections) == ["jitter", "naturalness"]
    for sec in sections:
        assert sec["criterion"] and sec["title"]
        for st in sec["sets"]:
            assert [s["label"] for s in st["stimuli"]] == list("ABCDEF")
            ids = {s["url"].rsplit("/", 1)[1][:16] for s in st["stimuli"]}
            assert ids == {sid for sid, k in key["stimuli"].items() if k["set_id"] == st["set_id"]}
            assert set(st["stimuli"][0]) == {"label", "url"}
    assert "bspline" not in json.dumps(body)


def test_unknown_survey_is_404_json(client, published):
    resp = client.post("/api/v1/surveys/nope/participants", json={})
    assert resp.status_code == 404
    assert resp.get_json()["error"] == {"status": 404, "code": "unknown_survey",
                                        "message": "no published survey 'nope'"}


def test_complete_session_and_resume(client, published):
    body, headers = start(client)
    pid = body["participant_id"]
    sets = [st for sec in body["assignment"]["sections"] for st in sec["sets"]]
    for i, st in enumerate(sets):
        resp = client.put(f"/api/v1/participants/{pid}/rankings/{st['set_id']}",
                          json={"ranking": list("FEDCBA"), "seconds_on_set": 12.5, "loops_watched": 2},
                          headers=headers)
        assert resp.status_code == 200 and resp.get_json() == {"set_id": st["set_id"], "ranking": list("FEDCBA"),
                                                               "stored": True}
        if i == 2:
            state = client.get(f"/api/v1/participants/{pid}", headers=headers).get_json()
            assert set(state["answered"]) == {s["set_id"] for s in sets[:3]}
            assert state["assignment"] == body["assignment"] and state["completed"] is False
    assert client.put(f"/api/v1/participants/{pid}/feedback", json={"answers": {"difficulty": 3, "comments": "ok"}},
                      headers=headers).status_code == 200
    resp = client.post(f"/api/v1/participants/{pid}/complete", headers=headers)
    assert resp.status_code == 200
    assert resp.get_json() == {"completion_code": "C0DE1234",
                               "redirect_url": "https://app.prolific.com/submissions/complete?cc=C0DE1234"}
    state = client.get(f"/api/v1/participants/{pid}", headers=headers).get_json()
    assert state["completed"] is True and state["feedback"] == {"comments": "ok", "difficulty": 3}
    # Completing again is harmless and gives the same code.
    assert client.post(f"/api/v1/participants/{pid}/complete", headers=headers).status_code == 200


def test_complete_lists_missing_sets(client, published):
    body, headers = start(client)
    pid = body["participant_id"]
    order = set_ids_in_order(body["assignment"])
    client.put(f"/api/v1/participants/{pid}/rankings/{order[0]}", json={"ranking": list("ABCDEF")}, headers=headers)
    resp = client.post(f"/api/v1/participants/{pid}/complete", headers=headers)
    assert resp.status_code == 409
    assert resp.get_json()["missing_sets"] == order[1:]
    assert resp.get_json()["error"]["code"] == "sets_missing"


def test_put_is_idempotent_and_stores_once(app, client, published):
    body, headers = start(client)
    pid, set_id = body["participant_id"], first_set(body)["set_id"]
    url = f"/api/v1/participants/{pid}/rankings/{set_id}"
    first = client.put(url, json={"ranking": list("CAFBED")}, headers=headers)
    again = client.put(url, json={"ranking": list("CAFBED")}, headers=headers)
    assert first.get_json()["stored"] is True and again.status_code == 200 and again.get_json()["stored"] is False
    # Before completion a participant may revise a set: stored again, still one row.
    changed = client.put(url, json={"ranking": list("ABCDEF")}, headers=headers)
    assert changed.status_code == 200 and changed.get_json()["stored"] is True
    from sqlalchemy import func, select

    from server.db import get_session
    from server.models import Ranking
    with app.app_context():
        rows = get_session().scalars(select(Ranking.ranking_json)).all()
        assert rows == ['["A","B","C","D","E","F"]']
        assert get_session().scalar(select(func.count()).select_from(Ranking)) == 1


def _finished(client, published):
    body, headers = start(client)
    pid = body["participant_id"]
    for set_id in set_ids_in_order(body["assignment"]):
        client.put(f"/api/v1/participants/{pid}/rankings/{set_id}", json={"ranking": list("ABCDEF")},
                   headers=headers)
    assert client.post(f"/api/v1/participants/{pid}/complete", headers=headers).status_code == 200
    return body, headers


def test_finished_participant_cannot_change_answers(client, published):
    body, headers = _finished(client, published)
    pid, set_id = body["participant_id"], first_set(body)["set_id"]
    url = f"/api/v1/participants/{pid}/rankings/{set_id}"
    same = client.put(url, json={"ranking": list("ABCDEF")}, headers=headers)
    assert same.status_code == 200 and same.get_json()["stored"] is False
    changed = client.put(url, json={"ranking": list("FEDCBA")}, headers=headers)
    assert changed.status_code == 409 and changed.get_json()["error"]["code"] == "already_completed"
    fb = client.put(f"/api/v1/participants/{pid}/feedback", json={"answers": {"difficulty": 2}}, headers=headers)
    assert fb.status_code == 409


# The validation table: (case, request changes, status, error code).
RANKING_CASES = [
    ("not a permutation (repeat)", {"json": {"ranking": list("AABCDE")}}, 422, "invalid_ranking"),
    ("not a permutation (short)", {"json": {"ranking": list("ABCDE")}}, 422, "invalid_ranking"),
    ("unknown label", {"json": {"ranking": list("ABCDEG")}}, 422, "invalid_ranking"),
    ("seven labels", {"json": {"ranking": list("ABCDEFA")}}, 422, "invalid_ranking"),
    ("ranking not a list", {"json": {"ranking": "ABCDEF"}}, 400, "invalid_field"),
    ("labels not strings", {"json": {"ranking": [1, 2, 3, 4, 5, 6]}}, 400, "invalid_field"),
    ("ranking missing", {"json": {"seconds_on_set": 3}}, 400, "missing_field"),
    ("unknown field", {"json": {"ranking": list("ABCDEF"), "cheat": 1}}, 400, "unknown_field"),
    ("negative seconds", {"json": {"ranking": list("ABCDEF"), "seconds_on_set": -1}}, 400, "invalid_field"),
    ("loops not integer", {"json": {"ranking": list("ABCDEF"), "loops_watched": 1.5}}, 400, "invalid_field"),
    ("malformed JSON", {"data": b'{"ranking": [', "content_type": "application/json"}, 400, "malformed_json"),
    ("not an object", {"data": b'["A"]', "content_type": "application/json"}, 400, "invalid_body"),
    ("empty body", {"data": b"", "content_type": "application/json"}, 400, "missing_body"),
    ("oversized body", {"data": b'{"ranking": "' + b"A" * 70000 + b'"}', "content_type": "application/json"},
     413, "body_too_large"),
    ("missing token", {"json": {"ranking": list("ABCDEF")}, "headers": {}}, 401, "missing_token"),
    ("not a bearer token", {"json": {"ranking": list("ABCDEF")}, "headers": {"Authorization": "Basic eDp5"}},
     401, "missing_token"),
    ("wrong token", {"json": {"ranking": list("ABCDEF")}, "headers": {"Authorization": "Bearer nope"}},
     403, "invalid_token"),
]


@pytest.mark.parametrize(("case", "change", "status", "code"), RANKING_CASES, ids=[c[0] for c in RANKING_CASES])
def test_ranking_validation_table(client, published, case, change, status, code):
    body, headers = start(client)
    kwargs = {"headers": headers, **change}
    resp = client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{first_set(body)['set_id']}",
                      **kwargs)
    assert resp.status_code == status, resp.get_data(as_text=True)
    err = resp.get_json()["error"]
    assert err["status"] == status and err["code"] == code and err["message"]
    assert "Traceback" not in resp.get_data(as_text=True)
    state = client.get(f"/api/v1/participants/{body['participant_id']}", headers=headers).get_json()
    assert state["answered"] == {}


def test_set_of_someone_else_and_another_participants_token(client, published, make_bundle, app):
    from server.bundle import publish, read_bundle
    from server.db import get_session
    path, _, _ = make_bundle(survey_id="other", seed=7)
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()
    a, ha = start(client)
    b, hb = start(client, survey_id="other")
    for foreign_set in ("jitter-mpjpe-99", "training", "..", "x" * 300):
        resp = client.put(f"/api/v1/participants/{a['participant_id']}/rankings/{foreign_set}",
                          json={"ranking": list("ABCDEF")}, headers=ha)
        assert resp.status_code == 404 and resp.get_json()["error"]["code"] == "set_not_assigned"
    # b's token on b's own set of the same name in the other survey works; on a's participant it does not.
    same_name = first_set(b)["set_id"]
    resp = client.put(f"/api/v1/participants/{a['participant_id']}/rankings/{same_name}",
                      json={"ranking": list("ABCDEF")}, headers=hb)
    assert resp.status_code == 403
    # b's token (another survey) on a's resources.
    for method, url in (("get", f"/api/v1/participants/{a['participant_id']}"),
                        ("post", f"/api/v1/participants/{a['participant_id']}/complete")):
        resp = getattr(client, method)(url, headers=hb)
        assert resp.status_code == 403 and resp.get_json()["error"]["code"] == "invalid_token"
    assert client.get("/api/v1/participants/0000", headers=ha).status_code == 404


@pytest.mark.parametrize(("answers", "status"), [
    ({"difficulty": 6}, 422), ({"difficulty": "hard"}, 422), ({"difficulty": True}, 422),
    ({"unknown": "x"}, 422), ({"comments": 5}, 422), ("text", 400), ({"difficulty": 5, "comments": ""}, 200)])
def test_feedback_validation(client, published, answers, status):
    body, headers = start(client)
    resp = client.put(f"/api/v1/participants/{body['participant_id']}/feedback", json={"answers": answers},
                      headers=headers)
    assert resp.status_code == status, resp.get_data(as_text=True)


@pytest.mark.parametrize("body", [{"prolific_pid": 5}, {"prolific_pid": "x" * 201}, {"extra": "y"}, [1]])
def test_create_participant_rejects_bad_ids(client, published, body):
    resp = client.post("/api/v1/surveys/synthetic/participants", json=body)
    assert resp.status_code == 400 and resp.get_json()["error"]["code"] in {"invalid_field", "unknown_field",
                                                                            "invalid_body"}


def test_tokens_are_stored_hashed(app, client, published):
    body, _ = start(client)
    from sqlalchemy import select

    from server.db import get_session
    from server.models import Participant
    with app.app_context():
        stored = get_session().scalars(select(Participant.token_sha256)).one()
    assert body["token"] not in stored and len(stored) == 64


def test_stimulus_route(client, published):
    _, key = published
    sid = next(iter(key["stimuli"]))
    resp = client.get(f"/api/v1/stimuli/{sid}.glb")
    assert resp.status_code == 200 and resp.mimetype == "model/gltf-binary" and resp.data.startswith(b"glTF")
    etag = resp.headers["ETag"]
    assert client.get(f"/api/v1/stimuli/{sid}.glb", headers={"If-None-Match": etag}).status_code == 304
    for bad in ("0123456789abcdef.glb", f"{sid}.txt", f"{sid.upper()}.glb", "../key.json", "..%2Fkey.json",
                "key.json", "%2e%2e/%2e%2e/key.json", f"{sid}.glb/../../manifest.json", "manifest.json"):
        resp = client.get(f"/api/v1/stimuli/{bad}")
        assert resp.status_code == 404, bad
        assert resp.get_json()["error"]["code"] in {"unknown_stimulus", "not_found"}
    for path in ("/key.json", "/api/v1/key.json", "/api/v1/surveys/synthetic/key.json", "/assets/../key.json"):
        assert client.get(path).status_code == 404


def test_openapi_document_lists_every_route(app, client):
    resp = client.get("/api/v1/openapi.json")
    assert resp.status_code == 200
    doc = resp.get_json()
    documented = {(path, method.upper()) for path, ops in doc["paths"].items() for method in ops}
    actual = set()
    for rule in app.url_map.iter_rules():
        if rule.rule.startswith("/api/v1/"):
            path = rule.rule[len("/api/v1"):].replace("<path:stimulus_file>", "{stimulus_file}")
            path = path.replace("<", "{").replace(">", "}")
            actual |= {(path, m) for m in rule.methods - {"HEAD", "OPTIONS"}}
    assert documented == actual
