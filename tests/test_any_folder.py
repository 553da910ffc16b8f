"""Every command works from any folder: the CLI run from an empty temporary folder finds the project's files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _jitterlab(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "DATABASE_URL"} | {"JITTERLAB_INSTANCE": str(cwd / "state")}
    return subprocess.run([sys.executable, "-m", "jitterlab.cli", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


def test_commands_run_from_an_empty_folder(tmp_path):
    datasets = _jitterlab(tmp_path, "datasets", "--json")
    assert datasets.returncode == 0, datasets.stderr
    assert len(json.loads(datasets.stdout)["clips"]) == 15

    # The tuned parameters come from the shipped tune.json, not from a file of that name in the current folder.
    (tmp_path / "tune.json").write_text("not a tune result")
    out = tmp_path / "evaluate"
    evaluate = _jitterlab(tmp_path, "evaluate", "--clips", "deepmimic/walk", "--seeds", "0", "--no-progress",
                          "--methods", "savgol:tune=0.75", "--out", str(out))
    assert evaluate.returncode == 0, evaluate.stderr
    doc = json.loads((out / "evaluate.json").read_text())
    assert doc["config"]["tune"] == "tune.json"
    assert doc["tables"]["methods"][1]["label"].startswith("savgol:tune=0.75 (window_length=")

    # A config's relative paths are taken from the config's folder: here its tune result, beside it.
    study = tmp_path / "study"
    study.mkdir()
    (study / "tune.json").write_bytes((REPO / "processing" / "models" / "tune.json").read_bytes())
    config = (REPO / "tests" / "stimuli" / "small.yaml").read_text()
    tuned = "  - name: des\n    tune: {file: tune.json, weight: {mpjpe: 0.75, aae: 0.25}}\n"
    assert config.count("  - name: des\n    params: {alpha: 0.6, beta: 0.07}\n") == 1
    (study / "small.yaml").write_text(config.replace("  - name: des\n    params: {alpha: 0.6, beta: 0.07}\n", tuned))
    check = _jitterlab(tmp_path, "build", "study/small.yaml", "--check")
    assert check.returncode == 0, check.stderr
    # The demo names its tune result and its model as the files jitterlab ships.
    demo = _jitterlab(tmp_path, "build", str(REPO / "survey_configs" / "demo.yaml"), "--check")
    assert demo.returncode == 0, demo.stderr

    # The server's state goes to the instance folder of the settings, nothing into the current folder.
    publish = _jitterlab(tmp_path, "admin", "create", "--username", "r", "--password", "a long passphrase 42 x")
    assert publish.returncode == 0, publish.stderr
    assert (tmp_path / "state" / "jitterlab.sqlite3").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["evaluate", "state", "study", "tune.json"]
