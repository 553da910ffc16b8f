"""Helpers shared by the server tests (a module of its own: `conftest` names clash across folders)."""

from __future__ import annotations

import re


def csrf_token(html: str) -> str:
    match = re.search(r'name="csrf_token" type="hidden" value="([^"]+)"', html)
    if match is None:
        raise AssertionError("no CSRF token in the form")
    return match.group(1)


def start(client, survey_id="synthetic", **ids):
    resp = client.post(f"/api/v1/surveys/{survey_id}/participants", json=ids)
    assert resp.status_code == 201, resp.get_data(as_text=True)
    body = resp.get_json()
    return body, {"Authorization": f"Bearer {body['token']}"}
