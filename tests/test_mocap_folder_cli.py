"""A folder of real-layout mocap files (BVH in the plain and the Bandai Namco layout, CMU-style ASF/AMC) through
the command line as a user runs it: build (a survey on a .bvh and an .amc clip, --check first), evaluate --clips
DIR, tune --clips DIR and train-lstm --clips DIR."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.processing.test_bvh_reference_root import bandai_layout

REPO = Path(__file__).resolve().parents[1]
WALK = REPO / "tests" / "data" / "bvh" / "walk.bvh"
AMC_DIR = REPO / "tests" / "data" / "amc"


def jitterlab(*args: str, cwd: Path = REPO, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "jitterlab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin",
                                                "PYTHONPATH": str(REPO)})


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """Two BVH (walk.bvh as it is and under a Bandai Namco reference root, with a moving root) and three AMC
    takes of one subject, with its .asf and the .json label file the Bandai Namco dataset puts beside a .bvh."""
    d = tmp_path_factory.mktemp("mocap")
    shutil.copy(WALK, d / "walk.bvh")
    t = np.arange(61) / 30.0
    root = np.zeros((61, 6))
    root[:, 0], root[:, 4] = 40 * t, 30 * t
    (d / "bandai.bvh").write_text(bandai_layout(root))
    (d / "bandai.json").write_text('{"content": "walk", "style": "normal"}')  # labels, not a motion
    shutil.copy(AMC_DIR / "07.asf", d / "07.asf")
    lines = (AMC_DIR / "07_01.amc").read_text()
    for k in (1, 2, 3):
        (d / f"07_0{k}.amc").write_text(lines)
    return d


def test_build_checks_and_builds_a_survey_on_bvh_and_amc_clips(folder, tmp_path):
    survey = (REPO / "tests" / "stimuli" / "bvh.yaml").read_text()
    survey = survey.replace("../data/bvh/walk.bvh, duration_s: 2", f"{folder / 'bandai.bvh'}, duration_s: 1")
    survey = survey.replace("../data/bvh/walk.bvh, frames: [10, 50]", f"{folder / '07_02.amc'}, frames: [10, 90]")
    assert str(folder / "07_02.amc") in survey and str(folder / "bandai.bvh") in survey
    (tmp_path / "survey.yaml").write_text(survey)
    check = jitterlab("build", str(tmp_path / "survey.yaml"), "--check")
    assert check.returncode == 0, check.stderr
    built = jitterlab("build", str(tmp_path / "survey.yaml"), "--out", str(tmp_path / "b"))
    assert built.returncode == 0, built.stderr
    manifest = json.loads((tmp_path / "b" / "manifest.json").read_text())
    assert [s["frames"] for s in manifest["sections"][0]["sets"]] == [31, 80]  # 1 s at 30 fps (both ends), AMC 10..90


def test_evaluate_and_tune_take_the_folder(folder, tmp_path):
    ev = jitterlab("evaluate", "--clips", str(folder), "--part", "all", "--seeds", "0", "1", "--methods",
                   "gaussian", "--tile-seconds", "0", "--no-progress", "--out", str(tmp_path / "ev"))
    assert ev.returncode == 0, ev.stderr
    doc = json.loads((tmp_path / "ev" / "evaluate.json").read_text())
    assert sorted(Path(c).name for c in doc["config"]["clips"]) == ["07_01.amc", "07_02.amc", "07_03.amc",
                                                                   "bandai.bvh", "walk.bvh"]
    assert "protocol: raw (no clip tiled)" in ev.stdout and "5 clips x 2 seeds" in ev.stdout
    gauss = next(r for r in doc["tables"]["methods"] if r["label"].startswith("gaussian"))
    noise = doc["tables"]["methods"][0]
    assert gauss["aae_mm_per_frame2"] < noise["aae_mm_per_frame2"] and gauss["aae_pct"] < 100
    tune = jitterlab("tune", "--clips", str(folder), "--methods", "gaussian", "--weights", "0.75",
                     "--no-thesis-strategies", "--seeds", "0", "--no-progress", "--out", str(tmp_path / "t.json"))
    assert tune.returncode == 0, tune.stderr
    result = json.loads((tmp_path / "t.json").read_text())
    assert "gaussian" in json.dumps(result)


def test_train_lstm_takes_a_folder_of_amc_files_and_refuses_mixed_skeletons_in_one_line(folder, tmp_path):
    one = tmp_path / "subject"
    one.mkdir()
    for f in folder.glob("07*"):
        shutil.copy(f, one / f.name)
    for k in (4, 5):
        shutil.copy(folder / "07_01.amc", one / f"07_0{k}.amc")
    out = tmp_path / "m.pt"
    # Four noisy copies a clip, not the default's 64: what is shown is that the folder trains, not the model.
    tiny = tmp_path / "tiny.yaml"
    tiny.write_text("train:\n  noise_copies: 4\n  validation_copies: 1\n")
    trained = jitterlab("train-lstm", "--clips", str(one), "--config", str(tiny), "--epochs", "1", "--hidden-size",
                        "8", "--seq-len", "8", "--quiet", "--out", str(out), timeout=600)
    assert trained.returncode == 0, trained.stderr
    assert out.is_file() and "validation MPJPE" in trained.stdout
    mixed = jitterlab("train-lstm", "--clips", str(folder), "--epochs", "1", "--hidden-size", "8", "--seq-len", "8",
                      "--quiet", "--out", str(tmp_path / "mixed.pt"))
    assert mixed.returncode == 2 and mixed.stderr.count("\n") == 1 and "skeleton" in mixed.stderr
