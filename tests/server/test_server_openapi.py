"""The generated OpenAPI document: every response of a full participant walk (successes and errors) matches the
schema the document gives for its route and status, and malformed bodies are 4xx JSON errors, never 500s."""

from __future__ import annotations

import json

import jsonschema_rs
import pytest
from server_helpers import start

from server.assignment import set_ids_in_order


class Checked:
    """A test client whose every /api/v1 response is validated against the app's own OpenAPI document."""

    def __init__(self, client) -> None:  # type: ignore[no-untyped-def]
        self.client = client
        self.doc = client.get("/api/v1/openapi.json").get_json()
        self.seen: set[tuple[str, str, int]] = set()

    def _operation(self, method: str, path: str) -> tuple[str, dict]:
        parts = path.removeprefix("/api/v1").split("?")[0].strip("/").split("/")
        for template, ops in self.doc["paths"].items():
            tparts = template.strip("/").split("/")
            same = len(tparts) == len(parts) and all(t.startswith("{") or t == p
                                                     for t, p in zip(tparts, parts, strict=True))
            if same and method.lower() in ops:
                return template, ops[method.lower()]
        raise AssertionError(f"{method} {path} is not in the OpenAPI document")

    def __call__(self, method: str, path: str, **kw):  # type: ignore[no-untyped-def]
        resp = self.client.open(path, method=method, **kw)
        template, op = self._operation(method, path)
        status = str(resp.status_code)
        assert status in op["responses"], f"{method} {template}: status {status} not documented"
        spec = op["responses"][status]
        if "$ref" in spec:
            spec = self.doc["components"]["responses"][spec["$ref"].rsplit("/", 1)[1]]
        media = resp.mimetype
        if "content" in spec:
            assert media in spec["content"], f"{method} {template} {status}: {media} not documented"
            schema = spec["content"][media]["schema"]
            if media == "application/json":
                validator = jsonschema_rs.Draft202012Validator({**schema, "components": self.doc["components"]})
                body = resp.get_json()
                errors = [e.message for e in validator.iter_errors(body)]
                assert not errors, f"{method} {template} {status}: {errors[:3]} in {json.dumps(body)[:300]}"
        self.seen.add((method, template, resp.status_code))
        return resp


def test_full_walk_matches_the_generated_document(client, published):
    call = Checked(client)
    assert call.doc["openapi"].startswith("3.1")
    call("GET", "/api/v1/surveys/synthetic")
    call("GET", "/api/v1/surveys/nope")
    body = call("POST", "/api/v1/surveys/synthetic/participants", json={"prolific_pid": "P1"}).get_json()
    call("POST", "/api/v1/surveys/synthetic/participants", json={"prolific_pid": 5})
    pid, auth = body["participant_id"], {"Authorization": f"Bearer {body['token']}"}
    call("GET", f"/api/v1/participants/{pid}", headers=auth)
    call("GET", f"/api/v1/participants/{pid}")
    call("GET", f"/api/v1/participants/{pid}", headers={"Authorization": "Bearer wrong"})
    order = set_ids_in_order(body["assignment"])
    call("POST", f"/api/v1/participants/{pid}/complete", headers=auth)  # 409 with missing_sets
    stim = body["assignment"]["sections"][0]["sets"][0]["stimuli"][0]["url"]
    etag = call("GET", stim).headers["ETag"]
    call("GET", stim, headers={"If-None-Match": etag})
    call("GET", "/api/v1/stimuli/0000000000000000.glb")
    for i, set_id in enumerate(order):
        play = {"fps": 59.5, "hidden": False, "frames": 900}
        call("PUT", f"/api/v1/participants/{pid}/rankings/{set_id}", headers=auth,
             json={"ranking": list("FEDCBA"), "seconds_on_set": 9.5, "loops_watched": 2, "playback": play})
        if i == 0:
            call("PUT", f"/api/v1/participants/{pid}/rankings/{set_id}", headers=auth, json={"ranking": list("AB")})
            call("PUT", f"/api/v1/participants/{pid}/rankings/nope", headers=auth, json={"ranking": list("AB")})
    call("PUT", f"/api/v1/participants/{pid}/feedback", headers=auth, json={"answers": {"difficulty": 4}})
    call("PUT", f"/api/v1/participants/{pid}/feedback", headers=auth, json={"answers": {"nope": 4}})
    call("POST", f"/api/v1/participants/{pid}/complete", headers=auth)
    call("PUT", f"/api/v1/participants/{pid}/rankings/{order[0]}", headers=auth, json={"ranking": list("ABCDEF")})
    call("POST", "/api/v1/surveys/synthetic/screenouts", json={"reason": "low_fps", "fps": 12.0,
                                                               "screen": {"width": 1280, "height": 720}})
    call("POST", "/api/v1/surveys/synthetic/screenouts", json={"reason": "bored"})
    call("GET", "/api/v1/openapi.json")
    statuses = {s for _, _, s in call.seen}
    assert {200, 201, 304, 400, 401, 403, 404, 409, 422} <= statuses
    # every documented operation was walked
    walked = {(m, t) for m, t, _ in call.seen}
    documented = {(m.upper(), t) for t, ops in call.doc["paths"].items() for m in ops}
    assert documented == walked


# Bodies that once answered 500 (a 401-digit integer overflowed the range check; 5,000 digits exceed Python's int
# conversion limit; deep nesting exhausted the recursion limit) and their relatives.
MALFORMED = [
    ("loops_watched 10**400", b'{"ranking": ["A","B","C","D","E","F"], "loops_watched": 1' + b"0" * 400 + b"}"),
    ("loops_watched of 5000 digits", b'{"ranking": ["A","B","C","D","E","F"], "loops_watched": ' + b"9" * 5000 + b"}"),
    ("seconds 1e400", b'{"ranking": ["A","B","C","D","E","F"], "seconds_on_set": 1e400}'),
    ("seconds NaN", b'{"ranking": ["A","B","C","D","E","F"], "seconds_on_set": NaN}'),
    ("seconds -Infinity", b'{"ranking": ["A","B","C","D","E","F"], "seconds_on_set": -Infinity}'),
    ("deep arrays", b"[" * 20000 + b"]" * 20000),
    ("deep objects", b'{"a":' * 5000 + b"1" + b"}" * 5000),
    ("deep inside ranking", b'{"ranking": ' + b"[" * 10000 + b"]" * 10000 + b"}"),
    ("playback fps huge", b'{"ranking": ["A","B","C","D","E","F"], "playback": {"fps": 1e308, "hidden": false,'
                          b' "frames": 1}}'),
    ("playback frames 10**30", b'{"ranking": ["A","B","C","D","E","F"], "playback": {"fps": 60, "hidden": false,'
                               b' "frames": 1000000000000000000000000000000}}'),
    ("playback hidden as 0", b'{"ranking": ["A","B","C","D","E","F"], "playback": {"fps": 60, "hidden": 0,'
                             b' "frames": 1}}'),
    ("invalid utf-8", b'{"ranking": ["\xff\xfe"]}'),
    ("lone surrogate", b'{"ranking": ["\\ud800","B","C","D","E","F"]}'),
    ("a number", b"1" + b"0" * 5000),
]


@pytest.mark.parametrize(("case", "raw"), MALFORMED, ids=[c for c, _ in MALFORMED])
def test_malformed_ranking_bodies_are_4xx_json(client, published, case, raw):
    body, auth = start(client)
    set_id = set_ids_in_order(body["assignment"])[0]
    resp = client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{set_id}", data=raw,
                      content_type="application/json", headers=auth)
    assert 400 <= resp.status_code < 500, (case, resp.status_code, resp.get_data(as_text=True)[:300])
    err = resp.get_json()["error"]
    assert err["status"] == resp.status_code and err["code"] and err["message"]
    assert client.get(f"/api/v1/participants/{body['participant_id']}", headers=auth).get_json()["answered"] == {}


@pytest.mark.parametrize("path", ["/api/v1/surveys/synthetic/participants", "/api/v1/surveys/synthetic/screenouts"])
def test_malformed_bodies_on_posts_are_4xx(client, published, path):
    for raw in (b"[" * 20000, b'{"prolific_pid": ' + b"[" * 5000 + b"}", b'{"reason": 1' + b"0" * 5000 + b"}"):
        resp = client.post(path, data=raw, content_type="application/json")
        assert resp.status_code == 400 and resp.get_json()["error"]["code"] in {"malformed_json", "invalid_field",
                                                                                "unknown_field"}


def test_playback_record_is_stored_and_revised(app, client, published):
    from sqlalchemy import select

    from server.db import get_session
    from server.models import Ranking

    body, auth = start(client)
    pid, set_id = body["participant_id"], set_ids_in_order(body["assignment"])[0]
    url = f"/api/v1/participants/{pid}/rankings/{set_id}"
    ok = client.put(url, headers=auth, json={"ranking": list("ABCDEF"),
                                             "playback": {"fps": 24.5, "hidden": True, "frames": 612}})
    assert ok.status_code == 200 and ok.get_json()["stored"] is True
    with app.app_context():
        row = get_session().scalars(select(Ranking)).one()
        assert (row.playback_fps, row.playback_hidden, row.playback_frames) == (24.5, True, 612)
    client.put(url, headers=auth, json={"ranking": list("FEDCBA"), "playback": {"fps": 60, "hidden": False,
                                                                               "frames": 1500}})
    with app.app_context():
        row = get_session().scalars(select(Ranking)).one()
        assert (row.playback_fps, row.playback_hidden, row.playback_frames) == (60.0, False, 1500)
    bad = client.put(url, headers=auth, json={"ranking": list("ABCDEF"), "playback": {"fps": 60, "hidden": False}})
    assert bad.status_code == 400 and bad.get_json()["error"]["code"] == "missing_field"
    assert "playback.frames" in bad.get_json()["error"]["message"]


def test_screenouts_are_recorded_with_their_reason(app, client, published):
    from sqlalchemy import select

    from server.db import get_session
    from server.models import Screenout

    for body in ({"reason": "no_webgl"}, {"reason": "small_screen", "screen": {"width": 390, "height": 844},
                                          "prolific_pid": "P9"}, {"reason": "low_fps", "fps": 14.2}):
        assert client.post("/api/v1/surveys/synthetic/screenouts", json=body).status_code == 201
    for bad, code in (({"reason": "bored"}, "invalid_field"), ({}, "missing_field"),
                      ({"reason": "low_fps", "fps": -1}, "invalid_field"), ({"reason": "declined", "x": 1},
                                                                            "unknown_field")):
        resp = client.post("/api/v1/surveys/synthetic/screenouts", json=bad)
        assert resp.status_code == 400 and resp.get_json()["error"]["code"] == code, resp.get_json()
    assert client.post("/api/v1/surveys/nope/screenouts", json={"reason": "declined"}).status_code == 404
    with app.app_context():
        rows = get_session().execute(select(Screenout.reason, Screenout.screen_width, Screenout.fps,
                                            Screenout.prolific_pid).order_by(Screenout.id)).all()
    assert [tuple(r) for r in rows] == [("no_webgl", None, None, None), ("small_screen", 390, None, "P9"),
                                        ("low_fps", None, 14.2, None)]
