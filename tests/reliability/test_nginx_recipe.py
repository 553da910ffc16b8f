"""The documented production recipe with its static server: server/deploy/nginx.conf started for real (unprivileged,
a temporary prefix, a free port) in front of the recipe's gunicorn command, on SQLite and PostgreSQL.

nginx serves the web build's assets and the stimulus files (after the API noted the fetch and answered with
X-Accel-Redirect), and buffers every request before gunicorn sees it: half-sent requests wait in nginx, a password
guesser behind it does not slow the rankings down, and the rate limits still see each client's own address.
"""

from __future__ import annotations

import re
import socket
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import requests
from sqlalchemy import create_engine, func, select

from bench.load_harness import Nginx, Server, cli, publish
from server.models import StimulusFetch
from tests.reliability.bundles import make_bundle
from tests.reliability.test_login_flood import SECONDS, guess_passwords, paced_puts

THREADS = 4 * 32  # the recipe's gunicorn: 4 workers x 32 threads
HALF_SENT = 2 * THREADS + 50  # far more slow clients than gunicorn has threads


@dataclass
class Recipe:
    nginx: Nginx
    server: Server
    database_url: str
    survey_id: str
    stimuli: Path


def _web_dist(directory: Path) -> Path:
    (directory / "assets").mkdir(parents=True)
    (directory / "index.html").write_text('<!doctype html><title>app</title><script type="module" '
                                          'src="/assets/app-3f2a.js"></script>')
    (directory / "assets" / "app-3f2a.js").write_text("export const app = 'jitterlab';\n" * 200)
    return directory


def _start(database_url: str, workdir: Path, survey_id: str, env: dict[str, str] | None = None):  # type: ignore[no-untyped-def]
    stimuli, dist = workdir / "stimuli", _web_dist(workdir / "dist")
    env = {"JITTERLAB_STIMULI_DIR": str(stimuli), "JITTERLAB_STIMULI_ACCEL": "/_stimuli/",
           "JITTERLAB_WEB_DIST": str(dist), **(env or {})}
    sid = publish(make_bundle(workdir / survey_id, survey_id), database_url, workdir, env=env)
    server = Server(database_url, workdir / "gunicorn", workers=4, env=env).start()
    try:
        nginx = Nginx(workdir / "nginx", f"127.0.0.1:{server.port}", dist, stimuli).start()
    except BaseException:
        server.stop()
        raise
    return Recipe(nginx, server, database_url, sid, stimuli)


@pytest.fixture(scope="module")
def recipe(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Recipe]:
    r = _start(database_url, tmp_path_factory.mktemp("recipe"), "nginx")
    try:
        yield r
    finally:
        r.nginx.stop()
        r.server.stop()


def _participant(base: str, survey_id: str) -> dict:
    resp = requests.post(f"{base}/api/v1/surveys/{survey_id}/participants", json={}, timeout=30)
    assert resp.status_code == 201, resp.text
    return resp.json()


def test_nginx_sends_the_stimuli_with_immutable_caching_etag_and_ranges(recipe: Recipe):
    start = _participant(recipe.nginx.base, recipe.survey_id)
    the_set = start["assignment"]["sections"][0]["sets"][0]
    url = recipe.nginx.base + the_set["stimuli"][0]["url"]
    sid = re.search(r"([0-9a-f]{16})\.glb", url).group(1)
    data = (recipe.stimuli / f"{sid}.glb").read_bytes()

    resp = requests.get(url, timeout=30)
    assert resp.status_code == 200 and resp.content == data
    assert resp.headers["Content-Type"] == "model/gltf-binary"
    assert resp.raw.headers.getlist("Cache-Control") == ["public, max-age=31536000, immutable"]
    assert resp.headers["X-Content-Type-Options"] == "nosniff" and resp.headers["Accept-Ranges"] == "bytes"
    etag = resp.headers["ETag"]
    again = requests.get(url, headers={"If-None-Match": etag}, timeout=30)
    assert again.status_code == 304 and again.content == b""
    part = requests.get(url, headers={"Range": "bytes=10-99"}, timeout=30)
    assert part.status_code == 206 and part.content == data[10:100]
    assert part.headers["Content-Range"] == f"bytes 10-99/{len(data)}"
    assert requests.get(url, headers={"Range": f"bytes={len(data) + 5}-"}, timeout=30).status_code == 416

    # gunicorn only answered the header that hands the file to nginx (no bytes through Python) ...
    direct = requests.get(recipe.server.base + the_set["stimuli"][1]["url"], timeout=30)
    assert direct.headers["X-Accel-Redirect"].startswith("/_stimuli/") and direct.content == b""
    # ... and noted the participant's first fetch of the set (the quality signal still works behind nginx)
    engine = create_engine(recipe.database_url)
    try:
        with engine.connect() as conn:
            assert conn.execute(select(func.count()).select_from(StimulusFetch)
                                .where(StimulusFetch.set_id == the_set["set_id"])).scalar_one() >= 1
    finally:
        engine.dispose()
    # the internal location is not reachable from outside, and unknown names stay 404
    assert requests.get(f"{recipe.nginx.base}/_stimuli/{sid}.glb", timeout=30).status_code == 404
    assert requests.get(f"{recipe.nginx.base}/api/v1/stimuli/{'0' * 16}.glb", timeout=30).status_code == 404


def test_nginx_serves_the_web_build_and_passes_the_app_pages(recipe: Recipe):
    asset = requests.get(f"{recipe.nginx.base}/assets/app-3f2a.js", headers={"Accept-Encoding": "gzip"},
                         timeout=30)
    assert asset.status_code == 200 and asset.headers["Content-Encoding"] == "gzip"
    assert asset.headers["Cache-Control"] == "public, max-age=31536000, immutable"
    assert asset.headers["Content-Type"] == "application/javascript"
    page = requests.get(f"{recipe.nginx.base}/s/{recipe.survey_id}", timeout=30)
    assert page.status_code == 200 and "app-3f2a.js" in page.text
    assert "script-src 'self'" in page.headers["Content-Security-Policy"]  # the app's headers pass through
    info = requests.get(f"{recipe.nginx.base}/api/v1/surveys/{recipe.survey_id}", timeout=30)
    assert info.status_code == 200 and info.json()["survey_id"] == recipe.survey_id


def _half_sent(port: int, n: int) -> list[socket.socket]:
    slow = []
    for i in range(n):
        s = socket.create_connection(("127.0.0.1", port), timeout=10)
        # headers that promise a body that never comes (and half of them never even finish the headers); a route
        # without a rate limit, so that only the waiting is measured
        head = (f"PUT /api/v1/participants/{i:032x}/rankings/s HTTP/1.1\r\nHost: x\r\n"
                "Content-Type: application/json\r\nContent-Length: 500\r\n")
        s.sendall((head + "\r\n{").encode() if i % 2 else head.encode())
        slow.append(s)
    return slow


def _normal_requests(base: str, survey_id: str, timeout: float) -> float:
    """A participant's start and first ranking; the seconds it took."""
    start = time.perf_counter()
    resp = requests.post(f"{base}/api/v1/surveys/{survey_id}/participants", json={}, timeout=timeout)
    assert resp.status_code == 201, resp.text
    body = resp.json()
    the_set = body["assignment"]["sections"][0]["sets"][0]
    resp = requests.put(f"{base}/api/v1/participants/{body['participant_id']}/rankings/{the_set['set_id']}",
                        json={"ranking": [s["label"] for s in the_set["stimuli"]]},
                        headers={"Authorization": f"Bearer {body['token']}"}, timeout=timeout)
    assert resp.status_code == 200, resp.text
    return time.perf_counter() - start


@pytest.mark.alone  # a throughput or latency figure: measured with both cores (make test-python)
def test_half_sent_requests_wait_in_nginx_not_in_gunicorn(recipe: Recipe):
    """More half-sent requests than gunicorn has threads: behind nginx a normal participant is not slowed down;
    the same slow clients sent to gunicorn itself stall it (so this test can tell the two apart)."""
    slow = _half_sent(recipe.nginx.port, HALF_SENT)
    try:
        time.sleep(1.0)
        waited = _normal_requests(recipe.nginx.base, recipe.survey_id, timeout=30)
        assert waited < 2.0, f"a normal participant waited {waited:.1f} s behind {HALF_SENT} half-sent requests"
    finally:
        for s in slow:
            s.close()
    slow = _half_sent(recipe.server.port, HALF_SENT)
    try:
        time.sleep(1.0)
        # The kernel hands the connections to the four workers unevenly: one of them may keep a free thread and
        # serve a participant (seen once in four runs). Of up to 8 participants, one must stall.
        served = 0
        with pytest.raises(requests.Timeout):
            for _ in range(8):
                _normal_requests(recipe.server.base, recipe.survey_id, timeout=3)
                served += 1
        print(f"gunicorn alone: {served} participants served before one stalled behind {HALF_SENT} half-sent")
    finally:
        for s in slow:
            s.close()


def test_rate_limits_see_each_client_behind_nginx(recipe: Recipe, tmp_path: Path):
    """nginx passes the client's address (X-Forwarded-For, one trusted hop): the login limit (5 failures a
    minute per account and address) refuses the sixth wrong password with 429 and Retry-After."""
    cli(recipe.database_url, tmp_path, "admin", "create", "--username", "limited", "--password",
        "a long pass phrase 42", "--exist-ok")
    http = requests.Session()
    page = http.get(f"{recipe.nginx.base}/admin/login", timeout=30).text
    token = re.search(r'name="csrf_token" type="hidden" value="([^"]+)"', page).group(1)
    statuses = [http.post(f"{recipe.nginx.base}/admin/login", timeout=60, allow_redirects=False,
                          data={"username": "limited", "password": f"wrong-{i}", "csrf_token": token}).status_code
                for i in range(6)]
    assert statuses == [401] * 5 + [429]
    refused = http.post(f"{recipe.nginx.base}/admin/login", timeout=60, allow_redirects=False,
                        data={"username": "limited", "password": "a long pass phrase 42", "csrf_token": token})
    assert refused.status_code == 429 and int(refused.headers["Retry-After"]) > 0


@pytest.mark.alone  # a throughput or latency figure: measured with both cores (make test-python)
def test_login_flood_behind_nginx_leaves_ranking_throughput_within_20_percent(database_url: str, tmp_path: Path,
                                                                              capsys: pytest.CaptureFixture):
    """tests/reliability/test_login_flood.py through nginx (rate limits off, so every guess reaches scrypt)."""
    r = _start(database_url, tmp_path, "flood", env={"JITTERLAB_RATE_LIMITS": "off"})
    try:
        cli(database_url, tmp_path, "admin", "create", "--username", "admin", "--password", "a long pass phrase 42",
            "--exist-ok")
        base = r.nginx.base
        paced_puts(base, r.survey_id, time.monotonic() + 1.0)  # warm every worker
        normal = paced_puts(base, r.survey_id, time.monotonic() + SECONDS)
        stop, attempts = threading.Event(), []
        guesser = threading.Thread(target=guess_passwords, args=(base, stop, attempts))
        guesser.start()
        time.sleep(0.5)
        try:
            flooded = paced_puts(base, r.survey_id, time.monotonic() + SECONDS)
        finally:
            stop.set()
            guesser.join(120)
    finally:
        r.nginx.stop()
        r.server.stop()
    with capsys.disabled():
        print(f"\nlogin flood behind nginx: {len(normal) / SECONDS:.0f} PUT/s normal, {len(flooded) / SECONDS:.0f} "
              f"PUT/s with one password guesser ({attempts[0] if attempts else 0} wrong logins)")
    assert attempts and attempts[0] >= 2, "the flood did not run"
    assert len(flooded) >= 0.8 * len(normal)

