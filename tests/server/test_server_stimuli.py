"""Stimuli as immutable files: content-stable names, Cache-Control immutable, ETag, range requests, served from the
database, from exported files (sendfile) or by the reverse proxy (X-Accel-Redirect)."""

from __future__ import annotations

import pytest

from server import create_app
from server.bundle import BundleError, publish, read_bundle
from server.db import get_engine, get_session
from server.stimuli_files import export


def _checks(client, sid: str, data: bytes) -> None:  # type: ignore[no-untyped-def]
    url = f"/api/v1/stimuli/{sid}.glb"
    # each response closed, as a WSGI server closes it (a file response holds the open file until then)
    with client.get(url) as full:
        assert full.status_code == 200 and full.data == data and full.mimetype == "model/gltf-binary"
        assert full.headers["Cache-Control"] == "public, max-age=31536000, immutable"
        etag = full.headers["ETag"]
    with client.get(url, headers={"If-None-Match": etag}) as cached:
        assert cached.status_code == 304
    with client.get(url, headers={"Range": "bytes=4-19"}) as part:
        assert part.status_code == 206 and part.data == data[4:20]
        assert part.headers["Content-Range"] == f"bytes 4-19/{len(data)}"
    with client.get(url, headers={"Range": f"bytes={len(data) + 10}-"}) as beyond:
        assert beyond.status_code == 416


@pytest.mark.parametrize("mode", ["database", "files", "proxy"])
def test_stimulus_serving_modes(database_url, web_dist, make_bundle, tmp_path, mode):
    path, _, key = make_bundle()
    bundle = read_bundle(path)
    files = tmp_path / "stimuli"
    config = {"TESTING": True, "DATABASE_URL": database_url, "SECRET_KEY": "s", "WEB_DIST": str(web_dist),
              "RATELIMIT_ENABLED": False}
    if mode != "database":
        assert export(bundle, files) == len(bundle.stimuli)
        assert export(bundle, files) == 0  # again: nothing new
        config["STIMULI_DIR"] = str(files)
    if mode == "proxy":
        config["STIMULI_ACCEL"] = "/_stimuli/"
    app = create_app(config)
    try:
        with app.app_context():
            publish(get_session(), bundle)
            get_session().commit()
        client = app.test_client()
        sid = next(iter(key["stimuli"]))
        data = bundle.stimuli[sid][1]
        if mode == "proxy":
            resp = client.get(f"/api/v1/stimuli/{sid}.glb")
            assert resp.status_code == 200 and resp.data == b""
            assert resp.headers["X-Accel-Redirect"] == f"/_stimuli/{sid}.glb"
            assert resp.headers["Cache-Control"] == "public, max-age=31536000, immutable"
        else:
            _checks(client, sid, data)
        assert client.get("/api/v1/stimuli/0123456789abcdef.glb").status_code == 404
    finally:
        get_engine(app).dispose()


def test_a_name_never_gets_other_bytes(make_bundle, tmp_path):
    path, _, key = make_bundle()
    bundle = read_bundle(path)
    export(bundle, tmp_path / "stimuli")
    sid = sorted(bundle.stimuli)[0]
    (tmp_path / "stimuli" / f"{sid}.glb").write_bytes(b"glTF other bytes")
    with pytest.raises(BundleError, match="must keep its content"):
        export(bundle, tmp_path / "stimuli")
