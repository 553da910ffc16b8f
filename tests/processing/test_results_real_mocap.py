"""docs/results.md's section 'real motion capture': Bandai Namco dataset-1 when given, how to get it when not."""

from __future__ import annotations

import json

from jitterlab.cli import main
from processing.datasets import load
from tests.processing.bandai_layout import write_bvh


def _results(tmp_path, *extra: str) -> str:
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"ratio": 3.0, "vectorised_fps": 300.0, "loop_fps": 100.0, "pipeline_fps": 50.0,
                                 "per_method": {}}))
    results = tmp_path / "results.md"
    assert main(["evaluate", "--clips", "deepmimic/kick", "--seeds", "0", "1", "--no-tune", "--no-lstm",
                 "--no-progress", "--out", str(tmp_path / "ev"), "--results-md", str(results), "--bench-json",
                 str(bench), "--scale-json", str(tmp_path / "none.json"), *extra]) == 0
    return results.read_text()


def test_without_the_dataset_the_section_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.delenv("JITTERLAB_BANDAI", raising=False)
    text = _results(tmp_path)
    section = text[text.index("## Real motion capture"):]
    assert "Not generated here" in section and "JITTERLAB_BANDAI=/path/to/dataset make results" in section
    assert "github.com/BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset" in section
    # Every table states its protocol: the embedded clips tiled.
    assert text.count("Protocol: tiled") >= 2 + text.count("### ")


def test_with_the_dataset_its_test_set_is_evaluated_raw(tmp_path, monkeypatch):
    root = tmp_path / "bandai" / "dataset"
    held_out = root / "Bandai-Namco-Research-Motiondataset-1" / "data"
    training = root / "Bandai-Namco-Research-Motiondataset-2" / "data"
    held_out.mkdir(parents=True)
    training.mkdir(parents=True)
    for name in ("kick", "punch"):
        write_bvh(held_out / f"dataset-1_{name}.bvh", load(f"deepmimic/{name}"))
    write_bvh(training / "dataset-2_walk.bvh", load("deepmimic/walk"))
    monkeypatch.setenv("JITTERLAB_BANDAI", str(root))
    section = _results(tmp_path)
    section = section[section.index("## Real motion capture"):section.index("## Closing note")]
    assert "every clip of Bandai-Namco-Research-Motiondataset-1 (2 BVH files" in section
    assert "### final: `final` model" in section
    assert "### preset 3dpw-spin: `final` model with preset=3dpw-spin" in section
    assert section.count("Protocol: raw (no clip tiled; the BVH clips do not loop), 2 clips x 10 seeds") == 2
    assert section.count("| Noise | 100.00") == 2 and "| savgol thesis" in section
