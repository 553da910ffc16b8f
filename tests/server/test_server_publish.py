"""Publishing bundles: checks, idempotency, refusing changed bundles, and the CLI commands."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from server_helpers import start

from server.bundle import BundleError, publish, read_bundle
from server.db import get_session

REPO = Path(__file__).resolve().parents[2]


def _publish(app, path, replace=False):
    with app.app_context():
        session = get_session()
        outcome = publish(session, read_bundle(path), replace=replace)
        session.commit()
        return outcome


def test_publish_is_idempotent_and_refuses_changes(app, client, make_bundle):
    path, manifest, _ = make_bundle()
    assert _publish(app, path) == "created"
    assert _publish(app, path) == "unchanged"
    manifest["title"] = "Changed title"
    (path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BundleError, match="already published from a different bundle; pass --replace"):
        _publish(app, path)
    assert _publish(app, path, replace=True) == "replaced"
    assert client.get("/api/v1/surveys/synthetic").get_json()["title"] == "Changed title"
    start(client)
    manifest["title"] = "Again"
    (path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BundleError, match="has 1 participants"):
        _publish(app, path, replace=True)


def _corrupt(path, what):
    manifest = json.loads((path / "manifest.json").read_text())
    first = manifest["sections"][0]["sets"][0]
    if what == "glb edited":
        (path / first["stimuli"][0]["file"]).write_bytes(b"tampered")
    elif what == "glb missing":
        (path / first["stimuli"][0]["file"]).unlink()
    elif what == "five stimuli":
        first["stimuli"].pop()
    elif what == "duplicate set id":
        manifest["sections"][1]["sets"][0]["set_id"] = first["set_id"]
    elif what == "bad counterbalance":
        manifest["counterbalance"]["sets"] = "shuffled"
    elif what == "wrong format":
        manifest["format"] = "jitterlab-bundle/9"
    elif what == "key survey differs":
        key = json.loads((path / "key.json").read_text())
        key["survey_id"] = "elsewhere"
        (path / "key.json").write_text(json.dumps(key))
    elif what == "manifest not json":
        (path / "manifest.json").write_text("{not json")
        return
    (path / "manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize(("what", "message"), [
    ("glb edited", "sha256 differs"), ("glb missing", "stimulus file not found"),
    ("five stimuli", "has 5 stimuli but there are 6 labels"), ("duplicate set id", "is used twice"),
    ("bad counterbalance", "counterbalance.sets"), ("wrong format", "'format' must be"),
    ("key survey differs", "differs from the manifest"), ("manifest not json", "not valid JSON")])
def test_bad_bundles_are_refused_with_the_place(make_bundle, what, message):
    path, _, _ = make_bundle()
    _corrupt(path, what)
    with pytest.raises(BundleError, match=message) as info:
        read_bundle(path)
    assert str(path) in str(info.value)


def _cli(*args, db_url, cwd):
    env = {**os.environ, "DATABASE_URL": db_url}
    return subprocess.run([sys.executable, "-m", "jitterlab.cli", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=120)


def test_cli_publish_admin_report(tmp_path, make_bundle):
    """The commands against a fresh SQLite file (migrated on first use), then the server reads what they wrote."""
    from server import synthetic
    url = f"sqlite:///{tmp_path / 'cli.sqlite3'}"
    path, _, key = make_bundle()
    first = _cli("publish", str(path), db_url=url, cwd=tmp_path)
    assert first.returncode == 0 and "published" in first.stdout, first.stderr
    again = _cli("publish", str(path), db_url=url, cwd=tmp_path)
    assert again.returncode == 0 and "unchanged" in again.stdout
    (path / "key.json").write_text((path / "key.json").read_text().replace('"seed": 0', '"seed": 1'))
    changed = _cli("publish", str(path), db_url=url, cwd=tmp_path)
    assert changed.returncode == 2 and "--replace" in changed.stderr and "Traceback" not in changed.stderr
    missing = _cli("publish", str(tmp_path / "nope"), db_url=url, cwd=tmp_path)
    assert missing.returncode == 2 and "not a bundle directory" in missing.stderr
    made = _cli("admin", "create", "--username", "bob", "--password", "plum river 7 lantern", db_url=url,
                cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    dup = _cli("admin", "create", "--username", "bob", "--password", "plum river 7 lantern", db_url=url,
               cwd=tmp_path)
    assert dup.returncode == 2 and "--exist-ok" in dup.stderr
    ok = _cli("admin", "create", "--username", "bob", "--password", "plum river 7 lantern", "--exist-ok",
              db_url=url, cwd=tmp_path)
    assert ok.returncode == 0
    short = _cli("admin", "create", "--username", "eve", "--password", "short", db_url=url, cwd=tmp_path)
    assert short.returncode == 2 and "at least 8" in short.stderr

    from server import create_app
    cli_app = create_app({"TESTING": True, "DATABASE_URL": url, "SECRET_KEY": "x"})
    synthetic.run_participants(cli_app.test_client(), "synthetic", key, 6,
                               synthetic.thurstone_ranker(synthetic.THESIS_LIKE))
    cli_app.extensions["jitterlab_engine"].dispose()
    out = tmp_path / "report"
    rep = _cli("report", "synthetic", "--out", str(out), "--bootstrap", "100", db_url=url, cwd=tmp_path)
    assert rep.returncode == 0, rep.stderr
    assert "6 participants" in rep.stdout
    assert (out / "figures" / "panels.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "tables" / "responses.csv").read_text().count("\n") == 1 + 6 * 8 * 6
    html = (out / "report.html").read_text()
    assert 'src="figures/panels.svg"' in html and "Friedman" in html
    unknown = _cli("report", "nope", "--out", str(out), db_url=url, cwd=tmp_path)
    assert unknown.returncode == 2 and "no published survey 'nope'" in unknown.stderr


def test_default_database_is_in_the_instance_folder_whatever_the_current_folder(tmp_path, make_bundle):
    path, _, _ = make_bundle()
    instance, elsewhere = tmp_path / "inst", tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "DATABASE_URL"} | {"JITTERLAB_INSTANCE": str(instance)}
    result = subprocess.run([sys.executable, "-m", "jitterlab.cli", "publish", str(path)], capture_output=True,
                            text=True, env=env, cwd=elsewhere, timeout=120)
    assert result.returncode == 0, result.stderr
    assert (instance / "jitterlab.sqlite3").is_file()
    assert not (elsewhere / "instance").exists()
    # An unknown survey names the database it was looked for in (the default depends on the settings).
    report = subprocess.run([sys.executable, "-m", "jitterlab.cli", "report", "nope", "--out", str(tmp_path / "r")],
                            capture_output=True, text=True, env=env, cwd=elsewhere, timeout=120)
    assert report.returncode == 2
    assert "no published survey 'nope'" in report.stderr and str(instance / "jitterlab.sqlite3") in report.stderr


def test_serve_help_does_not_import_torch_or_numpy():
    code = ("import sys; from jitterlab.cli import main\n"
            "try:\n    main(['serve', '--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('torch', 'numpy', 'processing', 'server') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stderr


def test_create_app_does_not_import_processing_torch_or_the_report_stack(tmp_path):
    code = ("import sys; from server import create_app\n"
            f"create_app({{'DATABASE_URL': 'sqlite:///{tmp_path}/x.sqlite3', 'SECRET_KEY': 'x'}})\n"
            "print(sorted(m for m in ('torch', 'processing', 'numpy', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert out.stdout.strip() == "[]", out.stderr
