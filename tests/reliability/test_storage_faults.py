"""The database's file system fills up or turns read-only, or the database server goes away: 503 with a JSON
error, then recovery.

The SQLite file lives on a small tmpfs mounted for the test (we run as root; root ignores file permissions, so a
``chmod`` could not make anything read-only). Disk full is real: a filler file takes the last free byte and SQLite
gets ENOSPC. Read-only is a real ``mount -o remount,ro``; Linux refuses that while files are open for writing, so
the app's connection pool is emptied first (what a server restart or a pool recycle does). The PostgreSQL outage
stops a throwaway cluster's server and starts it again on the same data.
"""

from __future__ import annotations

import contextlib
import errno
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import requests

from bench.load_harness import Server, publish
from server import create_app
from server.bundle import publish as publish_bundle
from server.bundle import read_bundle
from server.db import get_engine, get_session


def _mount(*args: str) -> None:
    result = subprocess.run(["mount", *args], capture_output=True, text=True, timeout=30)
    if result.returncode != 0:
        pytest.fail(f"mount {' '.join(args)} failed: {result.stderr.strip()} (these tests need root)", pytrace=False)


@pytest.fixture
def small_fs(tmp_path: Path) -> Iterator[Path]:
    mnt = tmp_path / "fs"
    mnt.mkdir()
    _mount("-t", "tmpfs", "-o", "size=4m,mode=0755", "tmpfs", str(mnt))
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "--lazy", str(mnt)], capture_output=True, timeout=30)


def fill(directory: Path) -> Path:
    """Write zeros until the file system is full; returns the filler file."""
    filler = directory / "filler"
    chunk = b"\0" * 65536
    with filler.open("wb", buffering=0) as fh:
        with contextlib.suppress(OSError):
            while True:
                fh.write(chunk)
        while True:  # the last partial block
            try:
                fh.write(b"\0" * 512)
            except OSError as exc:
                assert exc.errno == errno.ENOSPC
                break
    return filler


def assert_503(resp) -> None:  # type: ignore[no-untyped-def]
    assert resp.status_code == 503, resp.text if hasattr(resp, "text") else resp.get_data(as_text=True)
    body = resp.json() if hasattr(resp, "json") and callable(resp.json) else resp.get_json()
    assert body["error"]["status"] == 503 and body["error"]["code"] == "database_unavailable"
    assert "retry" in body["error"]["message"]
    assert resp.headers.get("Retry-After")
    raw = resp.text if hasattr(resp, "text") else resp.get_data(as_text=True)
    assert "Traceback" not in raw and "sqlite3" not in raw


def _sets(assignment: dict) -> list[str]:
    return [s["set_id"] for section in assignment["sections"] for s in section["sets"]]


def _publish_and_start(app, bundle: Path):  # type: ignore[no-untyped-def]
    """Publish ``bundle`` into the app's database and start one participant: (client, pid, set ids, auth header)."""
    with app.app_context():
        session = get_session()
        published = read_bundle(bundle)
        publish_bundle(session, published)
        session.commit()
    client = app.test_client()
    start = client.post(f"/api/v1/surveys/{published.survey_id}/participants", json={}).get_json()
    auth = {"Authorization": f"Bearer {start['token']}"}
    return client, start["participant_id"], _sets(start["assignment"]), auth


def test_disk_full_gives_503_then_recovers(small_fs: Path, bundle: Path, tmp_path: Path):
    url = f"sqlite:///{small_fs / 'survey.sqlite3'}"
    survey_id = publish(bundle, url, tmp_path)
    with Server(url, tmp_path / "server", workers=2) as server:
        http = requests.Session()
        start = http.post(f"{server.base}/api/v1/surveys/{survey_id}/participants", json={}, timeout=30).json()
        pid, sets = start["participant_id"], _sets(start["assignment"])
        http.headers["Authorization"] = f"Bearer {start['token']}"

        def put(set_id: str) -> requests.Response:
            body = {"ranking": ["F", "E", "D", "C", "B", "A"]}
            return http.put(f"{server.base}/api/v1/participants/{pid}/rankings/{set_id}", json=body, timeout=30)

        assert put(sets[0]).status_code == 200
        filler = fill(small_fs)
        assert_503(put(sets[1]))
        assert_503(put(sets[1]))  # still full: still a clean 503, the worker did not die
        filler.unlink()
        for set_id in sets[1:]:
            resp = put(set_id)
            assert resp.status_code == 200 and resp.json()["stored"] is True, resp.text
        assert http.post(f"{server.base}/api/v1/participants/{pid}/complete", timeout=30).status_code == 200
        state = http.get(f"{server.base}/api/v1/participants/{pid}", timeout=30).json()
        assert sorted(state["answered"]) == sorted(sets) and state["completed"]


def test_read_only_file_system_gives_503_then_recovers(small_fs: Path, bundle: Path):
    app = create_app(
        {"TESTING": True, "DATABASE_URL": f"sqlite:///{small_fs / 'survey.sqlite3'}", "SECRET_KEY": "test-secret"}
    )
    client, pid, sets, auth = _publish_and_start(app, bundle)
    body = {"ranking": ["A", "C", "E", "B", "D", "F"]}
    assert client.put(f"/api/v1/participants/{pid}/rankings/{sets[0]}", json=body, headers=auth).status_code == 200
    get_engine(app).dispose()  # no file open for writing, so that the remount is allowed
    _mount("-o", "remount,ro", str(small_fs))
    try:
        assert_503(client.put(f"/api/v1/participants/{pid}/rankings/{sets[1]}", json=body, headers=auth))
        assert_503(client.put(f"/api/v1/participants/{pid}/rankings/{sets[1]}", json=body, headers=auth))
    finally:
        _mount("-o", "remount,rw", str(small_fs))
    resp = client.put(f"/api/v1/participants/{pid}/rankings/{sets[1]}", json=body, headers=auth)
    assert resp.status_code == 200 and resp.get_json()["stored"] is True, resp.get_data(as_text=True)
    answered = client.get(f"/api/v1/participants/{pid}", headers=auth).get_json()["answered"]
    assert answered == {sets[0]: body["ranking"], sets[1]: body["ranking"]}
    get_engine(app).dispose()


def _pg_ctl(cluster, action: str) -> None:  # type: ignore[no-untyped-def]
    """Stop or start the cluster's server process, keeping its data (a database restart or outage)."""
    opts = f"-k {cluster.base} -p {cluster.port} -c listen_addresses='' -c fsync=off"
    cmd = [*cluster.prefix, str(cluster.bin / "pg_ctl"), "-D", str(cluster.data), "-w", "-t", "60"]
    cmd += ["-m", "fast", "stop"] if action == "stop" else ["-l", str(cluster.base / "server.log"), "-o", opts, "start"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=90)
    assert result.returncode == 0, result.stderr


def test_postgres_outage_gives_503_then_recovers(bundle: Path):
    from pg_cluster import Cluster

    with Cluster(dbname="outage") as cluster:
        app = create_app({"TESTING": True, "DATABASE_URL": cluster.url, "SECRET_KEY": "test-secret"})
        client, pid, sets, auth = _publish_and_start(app, bundle)
        body = {"ranking": ["B", "A", "D", "C", "F", "E"]}
        assert client.put(f"/api/v1/participants/{pid}/rankings/{sets[0]}", json=body, headers=auth).status_code == 200
        _pg_ctl(cluster, "stop")
        try:
            assert_503(client.put(f"/api/v1/participants/{pid}/rankings/{sets[1]}", json=body, headers=auth))
            assert_503(client.get(f"/api/v1/participants/{pid}", headers=auth))
        finally:
            _pg_ctl(cluster, "start")
        # pooled connections died with the server; pool_pre_ping replaces them on the next checkout
        resp = client.put(f"/api/v1/participants/{pid}/rankings/{sets[1]}", json=body, headers=auth)
        assert resp.status_code == 200 and resp.get_json()["stored"] is True, resp.get_data(as_text=True)
        answered = client.get(f"/api/v1/participants/{pid}", headers=auth).get_json()["answered"]
        assert answered == {sets[0]: body["ranking"], sets[1]: body["ranking"]}
        get_engine(app).dispose()


def test_server_started_on_read_only_file_system_answers_503_then_recovers(small_fs: Path, bundle: Path,
                                                                             tmp_path: Path):
    url = f"sqlite:///{small_fs / 'survey.sqlite3'}"
    survey_id = publish(bundle, url, tmp_path)
    _mount("-o", "remount,ro", str(small_fs))
    try:
        with Server(url, tmp_path / "server", workers=2) as server:
            assert_503(requests.post(f"{server.base}/api/v1/surveys/{survey_id}/participants", json={}, timeout=30))
            _mount("-o", "remount,rw", str(small_fs))
            resp = requests.post(f"{server.base}/api/v1/surveys/{survey_id}/participants", json={}, timeout=30)
            assert resp.status_code == 201, resp.text
    finally:
        subprocess.run(["mount", "-o", "remount,rw", str(small_fs)], capture_output=True, timeout=30)
