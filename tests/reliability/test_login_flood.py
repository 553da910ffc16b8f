"""A password guesser does not stop the study: ranking throughput under a login flood stays within 20 % of normal.

Against the production server command (gunicorn, 4 workers), on SQLite and PostgreSQL. Before the fix the login's
scrypt check ran inside SQLite's write transaction (``BEGIN IMMEDIATE``), so one guessing client cut ranking
throughput by about 94 %. The rankings are paced (each of 4 clients sends one PUT every 100 ms, as a busy study would,
below what this shared machine can serve), so the figure measures the lock, not CPU saturation. Rate limits are
switched off here: they would turn the flood away early and hide what this test measures.
"""

from __future__ import annotations

import re
import threading
import time
from pathlib import Path

import pytest
import requests

from bench.load_harness import Server, cli, publish
from tests.reliability.bundles import make_bundle

CLIENTS, INTERVAL, SECONDS = 4, 0.1, 4.0


def paced_puts(base: str, survey_id: str, stop_at: float) -> list[float]:
    """CLIENTS participants each revising one ranking every INTERVAL s until ``stop_at``; the latencies."""
    latencies: list[float] = []
    lock = threading.Lock()

    def one(i: int) -> None:
        http = requests.Session()
        body = http.post(f"{base}/api/v1/surveys/{survey_id}/participants", json={}, timeout=30).json()
        auth = {"Authorization": f"Bearer {body['token']}"}
        url = f"{base}/api/v1/participants/{body['participant_id']}/rankings/" \
              f"{body['assignment']['sections'][0]['sets'][0]['set_id']}"
        orders = (list("ABCDEF"), list("FEDCBA"))
        n, next_at = 0, time.monotonic()
        while time.monotonic() < stop_at:
            start = time.perf_counter()
            resp = http.put(url, json={"ranking": orders[n % 2]}, headers=auth, timeout=30)
            assert resp.status_code == 200, resp.text
            with lock:
                latencies.append(time.perf_counter() - start)
            n += 1
            next_at += INTERVAL
            time.sleep(max(0.0, next_at - time.monotonic()))

    threads = [threading.Thread(target=one, args=(i,)) for i in range(CLIENTS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return latencies


def guess_passwords(base: str, stop: threading.Event, attempts: list[int]) -> None:
    http = requests.Session()
    page = http.get(f"{base}/admin/login", timeout=30).text
    token = re.search(r'name="csrf_token" type="hidden" value="([^"]+)"', page).group(1)
    n = 0
    while not stop.is_set():
        resp = http.post(f"{base}/admin/login", data={"username": "admin", "password": f"guess-{n}",
                                                      "csrf_token": token}, timeout=60, allow_redirects=False)
        assert resp.status_code == 401, resp.status_code
        n += 1
    attempts.append(n)


@pytest.fixture
def flood_server(database_url: str, tmp_path: Path):
    survey_id = publish(make_bundle(tmp_path / "bundle", "flood"), database_url, tmp_path)
    cli(database_url, tmp_path, "admin", "create", "--username", "admin", "--password", "a long pass phrase 42",
        "--exist-ok")
    with Server(database_url, tmp_path / "server", workers=4, env={"JITTERLAB_RATE_LIMITS": "off"}) as server:
        yield server, survey_id


@pytest.mark.alone  # a throughput or latency figure: measured with both cores (make test-python)
def test_login_flood_leaves_ranking_throughput_within_20_percent(flood_server, capsys):
    server, survey_id = flood_server
    paced_puts(server.base, survey_id, time.monotonic() + 1.0)  # warm every worker
    normal = paced_puts(server.base, survey_id, time.monotonic() + SECONDS)
    stop, attempts = threading.Event(), []
    guesser = threading.Thread(target=guess_passwords, args=(server.base, stop, attempts))
    guesser.start()
    time.sleep(0.5)  # the flood is under way
    try:
        flooded = paced_puts(server.base, survey_id, time.monotonic() + SECONDS)
    finally:
        stop.set()
        guesser.join(120)
    p99 = [sorted(x)[int(0.99 * (len(x) - 1))] * 1000 for x in (normal, flooded)]
    with capsys.disabled():
        print(f"\nlogin flood: {len(normal) / SECONDS:.0f} PUT/s normal (p99 {p99[0]:.0f} ms), "
              f"{len(flooded) / SECONDS:.0f} PUT/s with one password guesser ({attempts[0]} wrong logins, "
              f"p99 {p99[1]:.0f} ms)")
    assert attempts and attempts[0] >= 5, "the flood did not run"
    assert len(flooded) >= 0.8 * len(normal)
