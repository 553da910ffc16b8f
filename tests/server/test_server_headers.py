"""Security headers on every response (API, errors, researcher pages, the participant app, its assets, stimuli),
frame-ancestors as configured, HSTS only with secure cookies, and no inline script or style in any page we render."""

from __future__ import annotations

import re

import pytest
from server_helpers import SQLITE_ONLY, start

from server import create_app
from server.db import get_engine


def _paths(client, key) -> list[str]:  # type: ignore[no-untyped-def]
    body, _ = start(client)
    stim = next(iter(key["stimuli"]))
    return ["/api/v1/surveys/synthetic", "/api/v1/openapi.json", "/api/v1/surveys/nope",
            f"/api/v1/participants/{body['participant_id']}", f"/api/v1/stimuli/{stim}.glb", "/admin/login",
            "/admin/", "/s/synthetic", "/assets/app.js", "/static/admin.css", "/nowhere"]


def test_every_response_carries_the_security_headers(client, published):
    _, key = published
    for path in _paths(client, key):
        resp = client.get(path)
        h = resp.headers
        csp = h.get("Content-Security-Policy", "")
        assert "script-src 'self'" in csp and "unsafe-inline" not in csp and "unsafe-eval" not in csp, path
        assert "frame-ancestors 'none'" in csp and "object-src 'none'" in csp and "base-uri 'none'" in csp, path
        assert h.get("X-Content-Type-Options") == "nosniff", path
        assert h.get("Referrer-Policy") == "no-referrer", path
        assert h.get("X-Frame-Options") == "DENY", path
        assert "Strict-Transport-Security" not in h, f"{path}: HSTS without secure cookies"
    assert client.post("/api/v1/surveys/synthetic/participants", data=b"[", content_type="application/json"
                       ).headers["X-Content-Type-Options"] == "nosniff"
    assert client.get("/admin/login").headers["Cache-Control"] == "no-store"


@pytest.mark.parametrize(("ancestors", "secure"), [("https://app.prolific.com", True),
                                                   ("https://a.example, https://b.example", False)])
def test_frame_ancestors_and_hsts_follow_the_settings(database_url, web_dist, ancestors, secure):
    app = create_app({"TESTING": True, "DATABASE_URL": database_url, "SECRET_KEY": "h", "WEB_DIST": str(web_dist),
                      "FRAME_ANCESTORS": ancestors, "SESSION_COOKIE_SECURE": secure, "RATELIMIT_ENABLED": False})
    try:
        resp = app.test_client().get("/s/synthetic")
        expected = " ".join(ancestors.replace(",", " ").split())
        assert f"frame-ancestors {expected};" in resp.headers["Content-Security-Policy"] + ";"
        assert "X-Frame-Options" not in resp.headers  # embedding is wanted: the legacy header would forbid it
        assert ("Strict-Transport-Security" in resp.headers) is secure
        if secure:
            assert resp.headers["Strict-Transport-Security"].startswith("max-age=31536000")
    finally:
        get_engine(app).dispose()


INLINE = re.compile(r"<script(?![^>]*\bsrc=)[^>]*>|<style\b|\sstyle=|\son[a-z]+=", re.I)


@SQLITE_ONLY
def test_researcher_pages_have_no_inline_script_or_style(admin_client, client, published):
    from server import synthetic

    _, key = published
    synthetic.run_participants(client, "synthetic", key, 3, synthetic.thurstone_ranker(synthetic.THESIS_LIKE))
    for path in ("/admin/login", "/admin/", "/admin/surveys/synthetic", "/admin/surveys/synthetic/report"):
        resp = (client if path == "/admin/login" else admin_client).get(path)
        assert resp.status_code == 200, path
        found = INLINE.findall(resp.get_data(as_text=True))
        assert found == [], f"{path}: {found[:3]} would be blocked by the CSP"
