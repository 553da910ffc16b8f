"""The internet-facing recipe, server/deploy/nginx-tls.conf, started for real with a self-signed certificate in
front of the recipe's gunicorn: HTTPS serves the app (with the app's HSTS), plain HTTP answers every path with a
permanent redirect to the same path and query over HTTPS, and a client that checks the certificate accepts it."""

from __future__ import annotations

import subprocess
from pathlib import Path

import requests

from bench.load_harness import Nginx, Server, free_port, publish
from tests.reliability.bundles import make_bundle
from tests.reliability.test_nginx_recipe import _web_dist


def _self_signed(directory: Path) -> tuple[Path, Path]:
    cert, key = directory / "cert.pem", directory / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2", "-subj",
                    "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1", "-keyout", str(key), "-out",
                    str(cert)], check=True, capture_output=True)
    return cert, key


def test_https_with_an_http_redirect(tmp_path):
    url = f"sqlite:///{tmp_path / 'tls.sqlite3'}"
    stimuli, dist = tmp_path / "stimuli", _web_dist(tmp_path / "dist")
    env = {"JITTERLAB_STIMULI_DIR": str(stimuli), "JITTERLAB_STIMULI_ACCEL": "/_stimuli/",
           "JITTERLAB_WEB_DIST": str(dist), "JITTERLAB_PROXY_HOPS": "1", "JITTERLAB_SECURE_COOKIES": "1"}
    survey = publish(make_bundle(tmp_path / "tls", "tls"), url, tmp_path, env=env)
    cert, key = _self_signed(tmp_path)
    http_port = free_port()
    with Server(url, tmp_path / "gunicorn", workers=1, env=env) as server:
        tls = Nginx(tmp_path / "nginx", f"127.0.0.1:{server.port}", dist, stimuli, conf="nginx-tls.conf", names={
            "@HTTP_LISTEN@": f"127.0.0.1:{http_port}", "@CERT@": str(cert), "@CERT_KEY@": str(key)})
        tls.names["@HTTPS_AUTHORITY@"] = f"127.0.0.1:{tls.port}"
        with tls:
            https = f"https://127.0.0.1:{tls.port}"
            moved = requests.get(f"http://127.0.0.1:{http_port}/s/{survey}?PROLIFIC_PID=x&SESSION_ID=y",
                                 allow_redirects=False, timeout=30)
            assert moved.status_code == 301
            assert moved.headers["Location"] == f"{https}/s/{survey}?PROLIFIC_PID=x&SESSION_ID=y"
            posted = requests.post(f"http://127.0.0.1:{http_port}/api/v1/surveys/{survey}/participants", json={},
                                   allow_redirects=False, timeout=30)
            assert posted.status_code == 301  # nothing is answered over plain HTTP, not even the API
            info = requests.get(f"{https}/api/v1/surveys/{survey}", verify=str(cert), timeout=30)
            assert info.status_code == 200 and info.json()["survey_id"] == survey
            assert info.headers["Strict-Transport-Security"].startswith("max-age=")  # the app's, over HTTPS
            login = requests.get(f"{https}/admin/login", verify=str(cert), timeout=30)
            assert login.status_code == 200 and "Secure" in login.headers["Set-Cookie"]  # JITTERLAB_SECURE_COOKIES
            assert requests.get(f"{https}/assets/app-3f2a.js", verify=str(cert), timeout=30).status_code == 200
