"""A survey set on an Acclaim AMC clip with an ``amc:`` block: the skeleton file named relative to the config (in
another folder than the clip) and the frame rate (AMC files do not state it), recorded in the key by the ASF's
name and digest; the block refused on a clip of another format, a missing ASF named with its key path."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest

from processing.stimuli import build_bundle, load_config

REPO = Path(__file__).resolve().parents[2]
AMC_DIR = REPO / "tests" / "data" / "amc"
SURVEY = (REPO / "tests" / "stimuli" / "bvh.yaml").read_text()


def _config(tmp_path: Path, set_line: str) -> Path:
    (tmp_path / "clips").mkdir()
    (tmp_path / "skeletons").mkdir()
    shutil.copy(AMC_DIR / "07_01.amc", tmp_path / "clips" / "take.amc")  # no .asf beside it
    shutil.copy(AMC_DIR / "07.asf", tmp_path / "skeletons" / "07.asf")
    head, _, _ = SURVEY.partition("    sets:\n")
    path = tmp_path / "survey.yaml"
    path.write_text(f"{head}    sets:\n      - {set_line}\n")
    return path


def test_an_amc_block_names_the_skeleton_and_the_frame_rate(tmp_path):
    cfg = _config(tmp_path, "{clip: clips/take.amc, amc: {asf: skeletons/07.asf, fps: 60}, duration_s: 1, "
                            "noise: {model: final, seed: 3}}")
    build_bundle(load_config(cfg), tmp_path / "out", cache=False)
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert [s["frames"] for s in manifest["sections"][0]["sets"]] == [61]  # 1 s at 60 fps, both ends
    key = json.loads((tmp_path / "out" / "key.json").read_text())
    (set_key,) = key["sets"].values()
    digest = hashlib.sha256((AMC_DIR / "07.asf").read_bytes()).hexdigest()
    assert set_key["amc"] == {"asf": "07.asf", "asf_sha256": digest, "fps": 60.0}
    assert str(tmp_path) not in json.dumps(set_key)  # no machine's path in the key


def test_without_the_block_the_asf_must_be_beside_the_clip(tmp_path):
    cfg = _config(tmp_path, "{clip: clips/take.amc, duration_s: 1, noise: {model: final, seed: 3}}")
    with pytest.raises(ValueError, match=r"sections\[0\]\.sets\[0\]\.clip: cannot load clip 'clips/take.amc'.*asf"):
        load_config(cfg).plan()


@pytest.mark.parametrize(("line", "message"), [
    ("{clip: clips/take.amc, amc: {asf: skeletons/nope.asf}, duration_s: 1}",
     r"sections\[0\]\.sets\[0\]\.amc\.asf: no such skeleton file: .*nope\.asf"),
    ("{clip: ../data/bvh/walk.bvh, amc: {fps: 60}, duration_s: 1}",
     r"sections\[0\]\.sets\[0\]\.amc: belongs to an AMC clip; '../data/bvh/walk.bvh' is not a .amc file"),
    ("{clip: clips/take.amc, amc: {fps: 0}, duration_s: 1}", r"amc\.fps"),
])
def test_a_bad_amc_block_is_named_by_its_key_path(tmp_path, line, message):
    with pytest.raises(ValueError, match=message):
        load_config(_config(tmp_path, line)).plan()
