"""The documented production recipe (server/README.md: gunicorn with threaded workers, run in its own process group)
against hostile clients: half-sent requests do not block normal ones, the demo password does not log in, and the
whole process group ends together (no orphaned worker keeps the port)."""

from __future__ import annotations

import os
import re
import signal
import socket
import time
from pathlib import Path

import pytest
import requests

from bench.load_harness import Server, cli, publish
from tests.reliability.bundles import make_bundle

HALF_SENT = 16  # twice what blocked every sync worker of the old recipe (four workers)


@pytest.mark.alone  # a throughput or latency figure: measured with both cores (make test-python)
def test_half_sent_requests_do_not_block_normal_ones(database_url: str, tmp_path: Path):
    """Four threaded workers (the recipe's 4 x 8 threads) against 16 half-sent requests. More slow clients than
    threads need the buffering proxy of the recipe in front."""
    survey_id = publish(make_bundle(tmp_path / "bundle", "slow"), database_url, tmp_path)
    with Server(database_url, tmp_path / "server", workers=4) as server:
        _half_sent_then_normal(server, survey_id)


def _half_sent_then_normal(server: Server, survey_id: str) -> None:
    host, port = "127.0.0.1", server.port
    slow = []
    try:
        for i in range(HALF_SENT):
            s = socket.create_connection((host, port), timeout=10)
            # headers promise a body that never comes (and half of them never even finish the headers)
            head = (f"POST /api/v1/surveys/{survey_id}/participants HTTP/1.1\r\nHost: x\r\n"
                    "Content-Type: application/json\r\nContent-Length: 500\r\n")
            s.sendall((head + "\r\n{").encode() if i % 2 else head.encode())
            slow.append(s)
        time.sleep(1.0)
        start = time.perf_counter()
        resp = requests.get(f"{server.base}/api/v1/surveys/{survey_id}", timeout=30)
        waited = time.perf_counter() - start
        assert resp.status_code == 200
        assert waited < 2.0, f"a normal request waited {waited:.1f} s behind {HALF_SENT} half-sent ones"
    finally:
        for s in slow:
            s.close()


def test_the_demo_password_does_not_log_in_on_the_recipe(served, tmp_path: Path):
    # made as `make demo` makes it (demo setting on for the command), then served without the demo setting
    cli(served.database_url, tmp_path, "admin", "create", "--username", "admin", "--password", "jitterlab",
        "--exist-ok", env={"JITTERLAB_DEMO": "1"})
    http = requests.Session()
    page = http.get(f"{served.server.base}/admin/login", timeout=30).text
    token = re.search(r'name="csrf_token" type="hidden" value="([^"]+)"', page).group(1)
    resp = http.post(f"{served.server.base}/admin/login", data={"username": "admin", "password": "jitterlab",
                                                                "csrf_token": token}, allow_redirects=False,
                     timeout=30)
    assert resp.status_code == 403 and "too weak" in resp.text
    assert http.get(f"{served.server.base}/admin/", allow_redirects=False, timeout=30).status_code == 302


def _group_members(pgid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def test_killing_the_process_group_frees_the_port_for_a_restart(database_url: str, tmp_path: Path):
    """A supervisor that ends the whole group (systemd's default KillMode=control-group, or kill -- -PGID): after
    a SIGKILL no worker survives to hold the port, and the server starts again on it at once."""
    survey_id = publish(make_bundle(tmp_path / "bundle", "restart"), database_url, tmp_path)
    server = Server(database_url, tmp_path / "server", workers=2).start()
    try:
        assert server.proc is not None
        pgid = server.proc.pid
        assert len(_group_members(pgid)) >= 3  # master and two workers
        os.killpg(pgid, signal.SIGKILL)
        server.proc.wait(timeout=30)
        end = time.monotonic() + 10
        while _group_members(pgid) and time.monotonic() < end:
            time.sleep(0.05)
        assert _group_members(pgid) == [], "a worker outlived its group's SIGKILL"
        again = Server(database_url, tmp_path / "server2", workers=2, port=server.port).start(timeout=60)
        try:
            assert requests.get(f"{again.base}/api/v1/surveys/{survey_id}", timeout=30).status_code == 200
        finally:
            again.stop()
    finally:
        server.stop()
