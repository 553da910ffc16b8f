"""The built participant app runs under the server's strict Content-Security-Policy (no inline script or style):
Chromium reports no violation from the first page through consent to the first set playing, served by the
production command (gunicorn). Needs the web build (``make web``) and the demo bundle (``make bundle``)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from bench.load_harness import REPO, Server, publish

DEMO = REPO / "build" / "demo"


def test_the_built_app_passes_the_csp_in_chromium(tmp_path: Path):
    # The headers do not depend on the database: one browser run on SQLite.
    database_url = f"sqlite:///{tmp_path / 'csp.sqlite3'}"
    missing = [str(p) for p in (REPO / "web" / "dist" / "index.html", DEMO / "manifest.json") if not p.is_file()]
    assert not missing, f"build them first (make web bundle): {missing}"
    survey_id = publish(DEMO, database_url, tmp_path)
    with Server(database_url, tmp_path / "server", workers=2) as server:
        result = subprocess.run(["node", str(REPO / "tests" / "reliability" / "csp_check.mjs"), server.base,
                                 survey_id], capture_output=True, text=True, timeout=240, cwd=REPO)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report["steps"] == ["consent", "begin", "canvas", "admin-login"], report
    assert report["violations"] == []
