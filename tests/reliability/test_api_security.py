"""Hostile requests: path traversal and id guessing on the stimulus route, someone else's token, a token of one
survey used on another, researcher routes without a login. Each is refused and leaks nothing."""

from __future__ import annotations

import json
import random

import pytest

from server import create_app
from server.bundle import publish, read_bundle
from server.db import get_engine, get_session
from tests.reliability.bundles import make_bundle

# Words of the private key.json and of server internals that no participant-facing response may contain.
SECRET_WORDS = (
    "is_ground_truth",
    "variant",
    "mpjpe_mm",
    "accel_mm",
    "savgol",
    "bspline",
    "SECRET_KEY",
    "Traceback",
    "[project]",
    "root:x:",
    "import ",
)


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    """An app with two published surveys, ``alpha`` and ``beta``."""
    tmp = tmp_path_factory.mktemp("hostile")
    app = create_app(
        {
            "TESTING": True,
            "DATABASE_URL": f"sqlite:///{tmp / 'db.sqlite3'}",
            "SECRET_KEY": "hostile-secret",
            "WEB_DIST": str(tmp / "dist"),
            "RATELIMIT_ENABLED": False,  # many starts from one address; the limits have their own tests
        }
    )
    (tmp / "dist" / "assets").mkdir(parents=True)
    (tmp / "dist" / "index.html").write_text("<!doctype html><title>app</title>")
    keys = {}
    with app.app_context():
        session = get_session()
        for survey_id, per_panel in (("alpha", 2), ("beta", 3)):  # beta has sets that alpha lacks
            bundle = read_bundle(make_bundle(tmp / survey_id, survey_id, per_panel))
            publish(session, bundle)
            keys[survey_id] = bundle.key
        session.commit()
    yield app, keys
    get_engine(app).dispose()


def start(client, survey_id: str) -> tuple[dict, dict]:  # type: ignore[no-untyped-def]
    body = client.post(f"/api/v1/surveys/{survey_id}/participants", json={}).get_json()
    return body, {"Authorization": f"Bearer {body['token']}"}


def set_ids(body: dict) -> list[str]:
    return [s["set_id"] for sec in body["assignment"]["sections"] for s in sec["sets"]]


def assert_clean(resp) -> None:  # type: ignore[no-untyped-def]
    text = resp.get_data(as_text=True) if resp.mimetype != "model/gltf-binary" else ""
    leaked = [w for w in SECRET_WORDS if w in text]
    assert not leaked, f"{resp.status_code} response leaks {leaked}: {text[:300]}"


def test_stimulus_route_refuses_traversal_and_odd_names(hostile):
    app, keys = hostile
    client = app.test_client()
    real = next(iter(keys["alpha"]["stimuli"]))
    ok = client.get(f"/api/v1/stimuli/{real}.glb")
    assert ok.status_code == 200 and ok.mimetype == "model/gltf-binary" and ok.data.startswith(b"glTF")
    hostile_paths = [
        "/api/v1/stimuli/../../server/config.py",
        "/api/v1/stimuli/..%2f..%2fserver%2fconfig.py",
        "/api/v1/stimuli/%2e%2e/%2e%2e/pyproject.toml",
        "/api/v1/stimuli/key.json",
        "/api/v1/stimuli/manifest.json",
        "/api/v1/stimuli//etc/passwd",
        "/api/v1/stimuli/%2fetc%2fpasswd",
        f"/api/v1/stimuli/{real}.glb/../../key.json",
        f"/api/v1/stimuli/{real.upper()}.glb",
        f"/api/v1/stimuli/{real}.glb%00.json",
        f"/api/v1/stimuli/{real}",
        f"/api/v1/stimuli/stimuli/{real}.glb",
        f"/api/v1/stimuli/{real}.json",
        f"/api/v1/stimuli/{real}.glb.bak",
        "/assets/../../server/config.py",
        "/assets/..%2f..%2fserver%2fconfig.py",
        "/assets/%2e%2e/%2e%2e/pyproject.toml",
        "/assets/../index.html/../../../etc/passwd",
        "/s/../../key.json",
        "/s/alpha/../../server/config.py",
    ]
    for path in hostile_paths:
        resp = client.get(path)
        if resp.status_code == 308:  # werkzeug merges '//' by redirecting; the target must stay inside
            assert resp.headers["Location"].startswith("http://localhost/api/v1/stimuli/"), resp.headers["Location"]
            resp = client.get(resp.headers["Location"])
        assert resp.status_code in (400, 404), f"{path}: {resp.status_code}"
        assert_clean(resp)


def test_guessed_stimulus_ids_are_indistinguishable_404s(hostile):
    app, keys = hostile
    client = app.test_client()
    known = set(keys["alpha"]["stimuli"]) | set(keys["beta"]["stimuli"])
    rng = random.Random(8)
    bodies = set()
    for _ in range(300):
        guess = f"{rng.getrandbits(64):016x}"
        if guess in known:
            continue
        resp = client.get(f"/api/v1/stimuli/{guess}.glb")
        assert resp.status_code == 404
        bodies.add(resp.get_data())
    assert len(bodies) == 1, "a 404 that depends on the id could tell a guesser something"


def test_participant_responses_never_name_methods(hostile):
    app, _ = hostile
    client = app.test_client()
    body, auth = start(client, "alpha")
    for resp in (
        client.get("/api/v1/surveys/alpha"),
        client.get(f"/api/v1/participants/{body['participant_id']}", headers=auth),
    ):
        assert resp.status_code == 200
        assert_clean(resp)
    assert not any(w in json.dumps(body) for w in SECRET_WORDS)


@pytest.mark.parametrize(
    "header",
    [None, "", "Bearer", "Bearer ", "Basic dXNlcjpwYXNz", "bearer WRONG", "Bearer " + "x" * 5000, "Token abc"],
)
def test_missing_or_malformed_token_is_refused(hostile, header):
    app, _ = hostile
    client = app.test_client()
    body, _ = start(client, "alpha")
    headers = {} if header is None else {"Authorization": header}
    resp = client.get(f"/api/v1/participants/{body['participant_id']}", headers=headers)
    assert resp.status_code in (401, 403)
    assert resp.get_json()["error"]["status"] == resp.status_code
    assert_clean(resp)


def test_another_participants_token_is_refused_everywhere(hostile):
    app, _ = hostile
    client = app.test_client()
    victim, victim_auth = start(client, "alpha")
    _, thief_auth = start(client, "alpha")
    pid, first_set = victim["participant_id"], set_ids(victim)[0]
    calls = [
        ("get", f"/api/v1/participants/{pid}", None),
        ("put", f"/api/v1/participants/{pid}/rankings/{first_set}", {"ranking": list("ABCDEF")}),
        ("put", f"/api/v1/participants/{pid}/feedback", {"answers": {}}),
        ("post", f"/api/v1/participants/{pid}/complete", None),
    ]
    for method, path, body in calls:
        resp = getattr(client, method)(path, json=body, headers=thief_auth)
        assert resp.status_code == 403, f"{method} {path}: {resp.status_code}"
        assert resp.get_json()["error"]["code"] == "invalid_token"
    state = client.get(f"/api/v1/participants/{pid}", headers=victim_auth).get_json()
    assert state["answered"] == {} and state["completed"] is False and state["feedback"] is None


def test_token_of_one_survey_is_useless_on_another(hostile):
    app, _ = hostile
    client = app.test_client()
    a_body, a_auth = start(client, "alpha")
    b_body, b_auth = start(client, "beta")
    beta_set = next(s for s in set_ids(b_body) if s not in set_ids(a_body))
    # alpha's token on beta's participant
    resp = client.put(
        f"/api/v1/participants/{b_body['participant_id']}/rankings/{beta_set}",
        json={"ranking": list("ABCDEF")},
        headers=a_auth,
    )
    assert resp.status_code == 403
    # alpha's participant answering a set of beta
    resp = client.put(
        f"/api/v1/participants/{a_body['participant_id']}/rankings/{beta_set}",
        json={"ranking": list("ABCDEF")},
        headers=a_auth,
    )
    assert resp.status_code == 404 and resp.get_json()["error"]["code"] == "set_not_assigned"
    for pid, auth in ((a_body["participant_id"], a_auth), (b_body["participant_id"], b_auth)):
        assert client.get(f"/api/v1/participants/{pid}", headers=auth).get_json()["answered"] == {}


def _admin_urls(app) -> list[tuple[str, str]]:  # type: ignore[no-untyped-def]
    out = []
    for rule in app.url_map.iter_rules():
        if not rule.endpoint.startswith("admin.") or rule.endpoint == "admin.login":
            continue
        url = rule.rule.replace("<survey_id>", "alpha")
        url = url.replace("<path:filename>", "x").replace("<filename>", "x")
        assert "<" not in url, f"unhandled route argument in {rule.rule}"
        out += [(method, url) for method in sorted(rule.methods - {"HEAD", "OPTIONS"})]
    return out


@pytest.mark.parametrize("cookie", [None, "garbage", "eyJyZXNlYXJjaGVyX2lkIjoxfQ.forged.signature"])
def test_every_researcher_route_refuses_without_login(hostile, cookie):
    app, _ = hostile
    with app.app_context():
        from server.admin.auth import create_researcher

        create_researcher(get_session(), f"r-{cookie}", "pw-long-enough")  # a researcher exists: id 1 is real
    urls = _admin_urls(app)
    assert len(urls) >= 8, urls
    client = app.test_client()
    if cookie is not None:
        client.set_cookie("session", cookie)
    for method, url in urls:
        resp = client.open(url, method=method)
        text = resp.get_data(as_text=True)
        if url.startswith("/admin/api/"):
            assert resp.status_code == 401 and resp.get_json()["error"]["code"] == "login_required", (method, url)
        else:
            # 302 to the login page; a POST without a CSRF token may be refused with 400 before that
            assert resp.status_code in (302, 400), (method, url, resp.status_code)
            if resp.status_code == 302:
                assert resp.headers["Location"].startswith("/admin/login"), (method, url)
        assert "participant" not in text.lower() or resp.status_code != 200
        assert_clean(resp)
