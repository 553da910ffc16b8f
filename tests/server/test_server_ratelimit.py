"""Rate limits: failed logins per account and address with growing waits, participant starts per address; 429 with
Retry-After, counters in the database (shared by every worker), on SQLite and PostgreSQL."""

from __future__ import annotations

import time

import pytest
from server_helpers import csrf_token

from server import create_app
from server.bundle import publish, read_bundle
from server.db import get_engine, get_session


@pytest.fixture
def limited(database_url, web_dist, make_bundle):
    app = create_app({"TESTING": True, "DATABASE_URL": database_url, "SECRET_KEY": "limit-secret",
                      "WEB_DIST": str(web_dist), "PROXY_HOPS": 1,
                      "LIMIT_LOGIN_ACCOUNT": "3 per 2 second;6 per hour", "LIMIT_LOGIN_ADDRESS": "8 per hour",
                      "LIMIT_PARTICIPANTS": "5 per minute"})
    from werkzeug.security import generate_password_hash

    from server.models import Researcher

    path, _, _ = make_bundle()
    with app.app_context():
        # A cheap hash (werkzeug checks any method): the windows below are seconds long, and scrypt on a loaded
        # machine could let one pass between two attempts.
        for name, password in (("alice", "correct horse battery"), ("bob", "another good phrase")):
            get_session().add(Researcher(username=name, password_hash=generate_password_hash(
                password, method="pbkdf2:sha256:1000")))
        publish(get_session(), read_bundle(path))
        get_session().commit()
    yield app
    get_engine(app).dispose()


def login(client, username: str, password: str, address: str = "203.0.113.7"):  # type: ignore[no-untyped-def]
    headers = {"X-Forwarded-For": address}
    token = csrf_token(client.get("/admin/login", headers=headers).get_data(as_text=True))
    return client.post("/admin/login", data={"username": username, "password": password, "csrf_token": token},
                       headers=headers)


def test_failed_logins_are_limited_with_growing_waits(limited):
    client = limited.test_client()
    assert [login(client, "alice", f"wrong {i}").status_code for i in range(3)] == [401, 401, 401]
    refused = login(client, "alice", "correct horse battery")  # right password, too late
    assert refused.status_code == 429
    assert 0 < int(refused.headers["Retry-After"]) <= 2
    assert login(client, "bob", "another good phrase").status_code == 302  # another account: its own counter
    assert login(client, "alice", "correct horse battery", address="198.51.100.1").status_code == 302
    time.sleep(2.2)  # the first tier's window passes
    assert [login(client, "alice", f"wrong {i}").status_code for i in range(3)] == [401, 401, 401]
    assert login(client, "alice", "correct horse battery").status_code == 429
    time.sleep(2.2)  # the first tier has passed again, but six failures in the hour breach the second
    again = login(client, "alice", "correct horse battery")
    assert again.status_code == 429
    assert int(again.headers["Retry-After"]) > 60, "the second tier (per hour) makes the wait longer"


def test_the_address_limit_covers_every_account(limited):
    client = limited.test_client()
    codes = [login(client, f"user{i}", "wrong", address="192.0.2.9").status_code for i in range(9)]
    assert codes == [401] * 8 + [429]


def test_successful_logins_do_not_count(limited):
    client = limited.test_client()
    assert all(login(client, "alice", "correct horse battery").status_code == 302 for _ in range(5))


def test_participant_starts_are_limited_per_address(limited):
    client = limited.test_client()
    url = "/api/v1/surveys/synthetic/participants"
    codes = [client.post(url, json={}, headers={"X-Forwarded-For": "203.0.113.50"}).status_code for _ in range(6)]
    assert codes == [201] * 5 + [429]
    refused = client.post(url, json={}, headers={"X-Forwarded-For": "203.0.113.50"})
    assert refused.status_code == 429 and 0 < int(refused.headers["Retry-After"]) <= 60
    err = refused.get_json()["error"]
    assert err["status"] == 429 and err["code"] == "rate_limited" and "Retry-After" in err["message"]
    # screen-outs have a budget of their own (the same default); another address has its own
    screenouts = [client.post("/api/v1/surveys/synthetic/screenouts", json={"reason": "declined"},
                              headers={"X-Forwarded-For": "203.0.113.50"}).status_code for _ in range(6)]
    assert screenouts == [201] * 5 + [429]
    assert client.post(url, json={}, headers={"X-Forwarded-For": "203.0.113.51"}).status_code == 201
