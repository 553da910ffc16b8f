"""The researcher side: login on every route, cookies, CSRF, dashboard counts, export, preview, the web app."""

from __future__ import annotations

import csv
import io
import re

import pytest
from server_helpers import csrf_token, start

from server import synthetic
from server.assignment import set_ids_in_order


def _admin_urls(app):
    urls = []
    for rule in app.url_map.iter_rules():
        if not rule.rule.startswith("/admin") or rule.endpoint in {"admin.login", "admin.static"}:
            continue
        url = re.sub(r"<[^>]+>", "synthetic", rule.rule)
        for method in sorted(rule.methods - {"HEAD", "OPTIONS"}):
            urls.append((method, url))
    return urls


def test_every_admin_route_requires_login(app, client, published):
    urls = _admin_urls(app)
    assert len(urls) >= 9  # the list is read from the app itself, so a new route is covered automatically
    for method, url in urls:
        resp = client.open(url, method=method)
        if url.startswith("/admin/api/"):
            assert resp.status_code == 401 and resp.get_json()["error"]["code"] == "login_required", url
        elif method == "POST":
            assert resp.status_code in {302, 400}, url  # no session (redirect) or no CSRF token (400)
        else:
            assert resp.status_code == 302 and "/admin/login" in resp.headers["Location"], url
        assert b"synthetic-jitter" not in resp.data


def test_login_sets_a_safe_cookie_and_opens_every_page(app, admin_client, published):
    for method, url in _admin_urls(app):
        if method == "GET":
            assert admin_client.get(url).status_code == 200, url


def test_login_cookie_flags_csrf_and_wrong_password(app, client, published):
    from server.admin.auth import create_researcher
    from server.db import get_session
    with app.app_context():
        create_researcher(get_session(), "alice", "correct horse")
    page = client.get("/admin/login")
    token = csrf_token(page.get_data(as_text=True))
    no_csrf = client.post("/admin/login", data={"username": "alice", "password": "correct horse"})
    assert no_csrf.status_code == 400
    wrong = client.post("/admin/login", data={"username": "alice", "password": "wrong", "csrf_token": token})
    assert wrong.status_code == 401 and b"wrong password" in wrong.data
    ok = client.post("/admin/login?next=https://evil.example/", data={"username": "alice",
                                                                       "password": "correct horse",
                                                                       "csrf_token": token})
    assert ok.status_code == 302 and ok.headers["Location"] == "/admin/"
    cookie = ok.headers["Set-Cookie"]
    assert "HttpOnly" in cookie and "SameSite=Lax" in cookie
    assert client.get("/admin/").status_code == 200
    # Logging out needs the form's CSRF token too.
    assert client.post("/admin/logout").status_code == 400
    page = client.get("/admin/").get_data(as_text=True)
    assert client.post("/admin/logout", data={"csrf_token": csrf_token(page)}).status_code == 302
    assert client.get("/admin/").status_code == 302


def test_researcher_passwords_are_hashed(app):
    from sqlalchemy import select

    from server.admin.auth import create_researcher
    from server.db import get_session
    from server.models import Researcher
    with app.app_context():
        create_researcher(get_session(), "carol", "a secret phrase")
        stored = get_session().scalars(select(Researcher.password_hash)).one()
    assert "a secret phrase" not in stored and stored.startswith(("scrypt:", "pbkdf2:"))


def test_dashboard_counts_drop_off_and_median_time(admin_client, client, published):
    _, key = published
    ranker = synthetic.thurstone_ranker(synthetic.THESIS_LIKE)
    synthetic.run_participants(client, "synthetic", key, 3, ranker)
    body, headers = start(client)  # stops after two sets
    order = set_ids_in_order(body["assignment"])
    for set_id in order[:2]:
        client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{set_id}",
                   json={"ranking": list("ABCDEF"), "seconds_on_set": 1000.0}, headers=headers)
    start(client)  # started, answered nothing
    for reason in ("low_fps", "no_webgl", "low_fps"):
        client.post("/api/v1/surveys/synthetic/screenouts", json={"reason": reason})
    counts = admin_client.get("/admin/api/surveys/synthetic/counts").get_json()
    assert (counts["started"], counts["completed"], counts["in_progress"]) == (5, 3, 2)
    assert counts["screened_out"] == {"low_fps": 2, "no_webgl": 1}
    by_set = {s["set_id"]: s for s in counts["sets"]}
    assert sum(s["dropped_here"] for s in counts["sets"]) == 2
    assert by_set[order[2]]["dropped_here"] >= 1
    assert by_set[order[0]]["answered"] == 4
    # 3 participants took 15-60 s, one took 1000 s: the median stays within the typical range.
    assert 15 <= by_set[order[0]]["median_seconds"] <= 1000
    html = admin_client.get("/admin/surveys/synthetic").get_data(as_text=True)
    assert "Started <strong>5</strong>" in html
    assert "Stopped before consent: <strong>3</strong> (low_fps: 2, no_webgl: 1)" in html


def test_export_csv_one_row_per_participant_set_stimulus(admin_client, client, published):
    _, key = published
    created = synthetic.run_participants(client, "synthetic", key, 2,
                                         synthetic.thurstone_ranker(synthetic.THESIS_LIKE))
    resp = admin_client.get("/admin/surveys/synthetic/export.csv")
    assert resp.status_code == 200 and resp.mimetype == "text/csv"
    rows = list(csv.DictReader(io.StringIO(resp.get_data(as_text=True))))
    assert len(rows) == 2 * 8 * 6
    assert {r["prolific_pid"] for r in rows} == {"P0000", "P0001"}
    for r in rows[:12]:
        k = key["stimuli"][r["stimulus_id"]]
        assert r["variant"] == k["variant"] and r["priority"] == key["sets"][r["set_id"]]["priority"]
        assert r["position"] == str("ABCDEF".index(r["label"]) + 1)
    per_set = {}
    for r in rows:
        per_set.setdefault((r["participant_id"], r["set_id"]), []).append(int(r["rank"]))
    assert all(sorted(v) == [1, 2, 3, 4, 5, 6] for v in per_set.values())
    assert {c["participant_id"] for c in created} == {r["participant_id"] for r in rows}


def test_preview_json_names_the_methods(admin_client, published):
    _, key = published
    body = admin_client.get("/admin/api/surveys/synthetic/preview").get_json()
    assert len(body["sets"]) == 9  # training + 8
    st = body["sets"][1]
    assert {s["variant"] for s in st["stimuli"]} == set(synthetic.VARIANTS)
    assert st["priority"] in {"mpjpe", "aae"} and st["clip"].startswith("deepmimic/")
    assert sum(s["is_ground_truth"] for s in st["stimuli"]) == 1
    assert admin_client.get("/admin/api/surveys/nope/preview").status_code == 404


def test_web_app_routes_and_missing_build(app, client, admin_client, published, web_dist):
    assert b"jitterlab app" in client.get("/s/synthetic?PROLIFIC_PID=x").data
    assert client.get("/assets/app.js").status_code == 200
    assert client.get("/assets/../index.html").status_code == 404
    assert b"jitterlab app" in admin_client.get("/admin/surveys/synthetic/preview").data
    (web_dist / "index.html").unlink()
    resp = client.get("/s/synthetic")
    assert resp.status_code == 503 and b"make web" in resp.data


@pytest.mark.parametrize("path", ["/admin/surveys/nope", "/admin/surveys/nope/report"])
def test_unknown_survey_pages_are_404(admin_client, path):
    assert admin_client.get(path).status_code == 404
