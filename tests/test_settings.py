"""Settings that must not depend on the folder a command runs in (server/config.py)."""

from __future__ import annotations

from pathlib import Path

from server import config

REPO = Path(__file__).resolve().parents[1]


def test_defaults_come_from_the_project_not_the_current_folder(tmp_path, monkeypatch):
    for name in ("JITTERLAB_INSTANCE", "JITTERLAB_WEB_DIST", "DATABASE_URL"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.chdir(tmp_path)
    assert config.instance_dir() == REPO / "instance"
    assert config.web_dist() == REPO / "web" / "dist"
    assert config.default_database_url() == f"sqlite:///{REPO / 'instance' / 'jitterlab.sqlite3'}"


def test_environment_overrides_instance_and_web_build(tmp_path, monkeypatch):
    monkeypatch.delenv("DATABASE_URL", raising=False)
    monkeypatch.setenv("JITTERLAB_INSTANCE", str(tmp_path / "state"))
    monkeypatch.setenv("JITTERLAB_WEB_DIST", str(tmp_path / "dist"))
    assert config.default_database_url() == f"sqlite:///{tmp_path / 'state' / 'jitterlab.sqlite3'}"
    defaults = config.defaults()
    assert defaults["WEB_DIST"] == str(tmp_path / "dist")
    from server import create_app

    app = create_app({"AUTO_MIGRATE": False})
    assert Path(app.instance_path) == tmp_path / "state"
    assert (tmp_path / "state" / "secret_key").is_file()  # the session key lives in the instance folder
