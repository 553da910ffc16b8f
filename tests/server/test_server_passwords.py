"""The demo password on a real server: refused at `jitterlab admin create` and at login unless the demo setting is
on, with a message that says why; strong passwords work everywhere."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from server_helpers import csrf_token

from server import create_app
from server.admin.auth import create_researcher
from server.admin.passwords import weakness
from server.db import get_engine, get_session


def _cli(*args: str, db_url: str, cwd, demo: bool):  # type: ignore[no-untyped-def]
    env = {k: v for k, v in os.environ.items() if k != "JITTERLAB_DEMO"}
    env["DATABASE_URL"] = db_url
    if demo:
        env["JITTERLAB_DEMO"] = "1"
    return subprocess.run([sys.executable, "-m", "jitterlab.cli", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=120)


def test_admin_create_refuses_the_demo_password_and_says_why(tmp_path):
    url = f"sqlite:///{tmp_path / 'pw.sqlite3'}"
    weak = _cli("admin", "create", "--username", "admin", "--password", "jitterlab", db_url=url, cwd=tmp_path,
                demo=False)
    assert weak.returncode == 2, weak.stderr
    line = weak.stderr.strip().splitlines()[-1]
    assert "--password is too weak" in line and "0 of 4" in line and "JITTERLAB_DEMO=1" in line
    assert "Traceback" not in weak.stderr
    demo = _cli("admin", "create", "--username", "admin", "--password", "jitterlab", db_url=url, cwd=tmp_path,
                demo=True)
    assert demo.returncode == 0 and "created" in demo.stdout, demo.stderr
    strong = _cli("admin", "create", "--username", "carol", "--password", "violet tundra 48 kettle", db_url=url,
                  cwd=tmp_path, demo=False)
    assert strong.returncode == 0, strong.stderr
    passwd = _cli("admin", "passwd", "--username", "carol", "--password", "password1", db_url=url, cwd=tmp_path,
                  demo=False)
    assert passwd.returncode == 2 and "too weak" in passwd.stderr
    nobody = _cli("admin", "passwd", "--username", "dave", "--password", "violet tundra 48 kettle", db_url=url,
                  cwd=tmp_path, demo=False)
    assert nobody.returncode == 2 and "no researcher 'dave'" in nobody.stderr


@pytest.mark.parametrize(("password", "weak"), [("jitterlab", True), ("password123", True), ("admin2024", True),
                                                ("qwertyuiop", True), ("violet tundra 48 kettle", False)])
def test_strength_rule(password, weak):
    assert (weakness(password, "admin") is not None) is weak


def _login(client, username, password):  # type: ignore[no-untyped-def]
    token = csrf_token(client.get("/admin/login").get_data(as_text=True))
    return client.post("/admin/login", data={"username": username, "password": password, "csrf_token": token})


@pytest.mark.parametrize("demo", [False, True])
def test_login_with_the_demo_password_only_in_demo_mode(database_url, web_dist, demo):
    app = create_app({"TESTING": True, "DATABASE_URL": database_url, "SECRET_KEY": "pw", "WEB_DIST": str(web_dist),
                      "RATELIMIT_ENABLED": False, "DEMO": demo})
    try:
        with app.app_context():
            create_researcher(get_session(), "admin", "jitterlab", allow_weak=True)
            create_researcher(get_session(), "carol", "violet tundra 48 kettle")
        client = app.test_client()
        resp = _login(client, "admin", "jitterlab")
        if demo:
            assert resp.status_code == 302
        else:
            assert resp.status_code == 403
            assert "too weak for a server that is not in demo mode" in resp.get_data(as_text=True)
            assert client.get("/admin/").status_code == 302  # not logged in
        assert _login(app.test_client(), "carol", "violet tundra 48 kettle").status_code == 302
    finally:
        get_engine(app).dispose()
