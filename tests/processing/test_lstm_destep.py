"""Run removal (processing/smoothing/lstm/destep.py): distortion runs and corrupted frames undone, clean motion kept."""

from __future__ import annotations

import numpy as np
import pytest

import processing
from processing import metrics
from processing.smoothing.lstm.destep import DestepParams, destep, run_levels


def test_a_known_run_is_found_and_divided_out():
    # One joint at 0.8 rad turning slowly, a run of 30 frames scaled by 1.3, no jitter.
    t = np.arange(120)
    clean = (0.8 + 0.1 * np.sin(t / 20))[:, None, None] * np.array([0.0, 0.6, 0.8])
    noisy = clean.copy()
    noisy[40:70] *= 1.3
    levels = run_levels(noisy, DestepParams())
    np.testing.assert_allclose(levels[40:70, 0], np.log(1.3), atol=0.01)
    assert np.all(levels[:40] == 0) and np.all(levels[70:] == 0)


@pytest.mark.parametrize("clip", ["deepmimic/walk", "deepmimic/cartwheel", "deepmimic/spinkick"])
def test_clean_motion_is_left_alone(clip):
    # The cartwheel's and spinkick's roots turn through pi: no jump of a rotation vector passes for a run edge.
    m = processing.load(clip).tile(5.0) if processing.load(clip).loop else processing.load(clip)
    assert metrics.mpjpe(destep(m), m) < 1.0


# Fractions of the noise's MPJPE left on walk and run (fast clips, short runs of clear steps), with margin over
# what was measured when this was written (0.83 and about 0.3).
@pytest.mark.parametrize("model, left", [("final", 0.9), ("initial", 0.5)])
def test_noise_without_jitter_is_partly_undone(model, left):
    clips = [processing.load(c).tile(5.0) for c in ("deepmimic/walk", "deepmimic/run")]
    noise = removed = 0.0
    for m in clips:
        for seed in range(3):
            noisy = processing.noise.apply(m, model, seed=seed, jitter_mean=0.0, jitter_sd=0.0)
            noise += metrics.mpjpe(noisy, m)
            removed += metrics.mpjpe(destep(noisy), m)
    assert removed < left * noise


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="unknown parameter"):
        DestepParams.from_dict({"tau2": 1.0})
    with pytest.raises(ValueError, match="destep.k must be a number >= 0"):
        DestepParams.from_dict({"k": -1.0})
