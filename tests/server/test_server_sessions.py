"""Server-side revocation: a session cookie saved before a logout or a password change no longer works, in any
browser of that researcher; other researchers keep theirs."""

from __future__ import annotations

from server_helpers import csrf_token

from server.admin.auth import create_researcher, set_password
from server.db import get_session


def _logged_in(app, username: str, password: str):  # type: ignore[no-untyped-def]
    client = app.test_client()
    token = csrf_token(client.get("/admin/login").get_data(as_text=True))
    resp = client.post("/admin/login", data={"username": username, "password": password, "csrf_token": token})
    assert resp.status_code == 302, resp.get_data(as_text=True)
    return client


def _cookie(client) -> str:  # type: ignore[no-untyped-def]
    return client.get_cookie("session").value


def _with_cookie(app, value: str):  # type: ignore[no-untyped-def]
    client = app.test_client()
    client.set_cookie("session", value)
    return client


def test_a_cookie_saved_before_logout_is_refused_after_it(app, published):
    with app.app_context():
        create_researcher(get_session(), "alice", "correct horse")
        create_researcher(get_session(), "bob", "violet tundra 48 kettle")
    laptop = _logged_in(app, "alice", "correct horse")
    phone = _logged_in(app, "alice", "correct horse")
    bob = _logged_in(app, "bob", "violet tundra 48 kettle")
    saved = _cookie(laptop)
    assert _with_cookie(app, saved).get("/admin/").status_code == 200  # a copy works while logged in
    page = laptop.get("/admin/").get_data(as_text=True)
    assert laptop.post("/admin/logout", data={"csrf_token": csrf_token(page)}).status_code == 302
    stolen = _with_cookie(app, saved)
    assert stolen.get("/admin/").status_code == 302
    assert stolen.get("/admin/api/surveys/synthetic/counts").status_code == 401
    assert stolen.get("/admin/surveys/synthetic/export.csv").status_code == 302
    assert phone.get("/admin/").status_code == 302, "logout ends every session of the researcher"
    assert bob.get("/admin/").status_code == 200, "another researcher stays logged in"
    again = _logged_in(app, "alice", "correct horse")  # a new login works
    assert again.get("/admin/").status_code == 200


def test_a_password_change_ends_every_session(app):
    with app.app_context():
        create_researcher(get_session(), "carol", "violet tundra 48 kettle")
    client = _logged_in(app, "carol", "violet tundra 48 kettle")
    saved = _cookie(client)
    with app.app_context():
        set_password(get_session(), "carol", "amber glacier 19 harbour")
    assert client.get("/admin/").status_code == 302
    assert _with_cookie(app, saved).get("/admin/").status_code == 302
    assert _logged_in(app, "carol", "amber glacier 19 harbour").get("/admin/").status_code == 200
