"""The manifest's per-set bounds: every skinned vertex of every stimulus at every frame lies inside them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from processing.stimuli.bounds import set_bounds
from processing.stimuli.readback import read_glb

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "stimuli" / "small.yaml"


@pytest.fixture(scope="module")
def built(small_bundle):
    out, _ = small_bundle  # small.yaml built once per session (tests/conftest.py), read only
    return out, json.loads((out / "manifest.json").read_text())


def _sets(manifest):
    return [st for sec in manifest["sections"] for st in sec["sets"]] + [manifest["training"]]


def test_every_set_has_bounds_that_hold_every_vertex_at_every_frame(built):
    out, manifest = built
    for st in _sets(manifest):
        b = st["bounds"]
        lo, hi = np.array(b["min"]), np.array(b["max"])
        seen_lo, seen_hi = np.full(3, np.inf), np.full(3, -np.inf)
        for s in st["stimuli"]:
            c = read_glb(out / s["file"])
            # The reader's own per-frame skinning (a walk of the node tree), not the vectorised path under test.
            for f in range(len(c.times)):
                v = c.skinned(f)
                seen_lo, seen_hi = np.minimum(seen_lo, v.min(axis=0)), np.maximum(seen_hi, v.max(axis=0))
        assert np.all(lo <= seen_lo + 1e-6) and np.all(hi >= seen_hi - 1e-6), st["set_id"]
        # Tight: rounded outward to the millimetre, never more.
        assert np.all(seen_lo - lo <= 1.001e-3) and np.all(hi - seen_hi <= 1.001e-3), st["set_id"]
        rel = b["about_root"]
        # The body about its root is narrower than the travelled box, and a standing person is 1-2.2 m tall.
        assert np.all(np.subtract(rel["max"], rel["min"]) <= hi - lo + 1e-9)
        assert 1.0 < rel["max"][1] < 2.2


def test_bounds_are_the_same_on_every_run(built):
    out, manifest = built
    st = manifest["sections"][0]["sets"][0]
    assert set_bounds([out / s["file"] for s in st["stimuli"]]) == st["bounds"]


def test_no_files_is_refused():
    with pytest.raises(ValueError, match="files"):
        set_bounds([])
