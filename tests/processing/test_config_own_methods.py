"""Own methods without ceremony: ``method: "mymethods:smooth"`` finds mymethods.py beside the config (no
PYTHONPATH); every config error is printed once; ``build --check`` catches what the build would hit (a learned
variant on a skeleton it cannot serve, a plugin that raises on the set's clip)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
WALK = REPO / "tests" / "data" / "bvh" / "walk.bvh"
CONFIG = REPO / "tests" / "stimuli" / "bvh.yaml"

MYMETHODS = '''"""A user's own filters, next to the survey config."""


def keep(x, fps, *, k: int = 1):
    """Leaves the motion as it is."""
    return x


def explode(x, fps, *, k: int = 1):
    raise RuntimeError("boom on this clip")
'''


def survey(tmp_path: Path, *variants: str) -> Path:
    folder = tmp_path / "study"
    folder.mkdir(exist_ok=True)
    shutil.copy(WALK, folder / "walk.bvh")
    (folder / "mymethods.py").write_text(MYMETHODS)
    text = CONFIG.read_text().replace("../data/bvh/walk.bvh", "walk.bvh")
    extra = "".join(f"\n  - {v}" for v in variants)
    text = text.replace('    params: {sigma: "0.05s"}', '    params: {sigma: "0.05s"}' + extra, 1)
    (folder / "survey.yaml").write_text(text)
    return folder / "survey.yaml"


# "lstm" serves any skeleton; a model trained for one skeleton (DeepMimic's) cannot serve the BVH clip's
FOREIGN_MODEL = "{name: learned, method: lstm, params: {checkpoint: deepmimic_lstm.onnx}}"


def jitterlab(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    # run from another folder, with only the project itself importable: mymethods.py is not on any path
    return subprocess.run([sys.executable, "-m", "jitterlab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1"})


def test_a_method_beside_the_config_is_found_and_runs(tmp_path):
    config = survey(tmp_path, '{name: mine, method: "mymethods:keep"}')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    built = jitterlab("build", str(config), "--out", str(tmp_path / "b"), "--quiet", cwd=elsewhere)
    assert built.returncode == 0, built.stderr
    key = json.loads((tmp_path / "b" / "key.json").read_text())
    for set_id in ("jitter-1", "jitter-2"):
        rows = {v["variant"]: v for v in key["stimuli"].values() if v["set_id"] == set_id}
        # the plugin leaves the noisy motion as it is: its errors are the noisy variant's, to the stored digit
        assert rows["mine"]["metrics"] == rows["noisy"]["metrics"]
        assert rows["gaussian"]["metrics"]["accel_mm_per_frame2"] < rows["mine"]["metrics"]["accel_mm_per_frame2"]


def test_check_catches_what_the_build_would_hit_each_said_once(tmp_path):
    config = survey(tmp_path, '{name: boom, method: "mymethods:explode"}', FOREIGN_MODEL,
                    '{name: gone, method: "nomodule:smooth"}')
    check = jitterlab("build", str(config), "--check", cwd=tmp_path)
    assert check.returncode == 2
    lines = check.stderr.splitlines()
    assert lines[0].endswith(f"5 problems in {config}:")
    problems = lines[1:]
    assert len(problems) == len(set(problems)) == 5
    assert sum("nomodule" in p for p in problems) == 1  # once, at the variant list, not again for every set
    assert any("variants[6].method: method 'nomodule:smooth': cannot import module 'nomodule'" in p
               and "looked beside the config" in p for p in problems)
    for set_id in ("jitter-1", "jitter-2"):
        assert any(f"variants[4]: set {set_id}: variant 'boom' (method 'mymethods:explode') fails on this set's "
                   "clip: RuntimeError: boom on this clip" in p for p in problems)
        # "lstm" itself serves any skeleton (the any-skeleton model); a model for one skeleton does not
        assert any(f"variants[5]: set {set_id}: variant 'learned' (method 'lstm') fails on this set's clip: " in p
                   and "trained for skeleton 'deepmimic_humanoid'" in p for p in problems)


@pytest.mark.parametrize("variant", ['{name: boom, method: "mymethods:explode"}', FOREIGN_MODEL])
def test_the_build_itself_says_it_in_one_line(tmp_path, variant):
    config = survey(tmp_path, variant)
    built = jitterlab("build", str(config), "--out", str(tmp_path / "b"), "--quiet", cwd=tmp_path)
    assert built.returncode == 2 and built.stderr.count("\n") == 1
    assert "fails on this set's clip" in built.stderr and "Traceback" not in built.stderr
