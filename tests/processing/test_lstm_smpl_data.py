"""SMPL training motions retargeted from the embedded DeepMimic clips (processing/training/smpl_data.py)."""

from __future__ import annotations

import numpy as np
import pytest

import processing
from processing.training.smpl_data import load_smpl, retarget, smpl_split


@pytest.fixture(scope="module")
def pair():
    dm = processing.load("deepmimic/cartwheel")
    return dm, retarget(dm)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.mark.parametrize("smpl_bone, dm_bone", [
    (("left_shoulder", "left_elbow"), ("left_shoulder", "left_elbow")),
    (("right_elbow", "right_wrist"), ("right_elbow", "right_wrist")),
    (("left_hip", "left_knee"), ("left_hip", "left_knee")),
    (("right_knee", "right_ankle"), ("right_knee", "right_ankle")),
    (("pelvis", "neck"), ("root", "neck")),
])
def test_bones_point_the_same_way_in_every_frame(pair, smpl_bone, dm_bone):
    dm, smpl = pair
    p, q = smpl.positions(), dm.positions()
    a = _unit(p[:, smpl.skeleton.index(smpl_bone[1])] - p[:, smpl.skeleton.index(smpl_bone[0])])
    b = _unit(q[:, dm.skeleton.index(dm_bone[1])] - q[:, dm.skeleton.index(dm_bone[0])])
    b = b[:, [2, 1, 0]] * np.array([-1.0, 1.0, 1.0])  # DeepMimic (x forward, z right) -> SMPL (z forward, x left)
    # The skeletons' rest bones differ by a few degrees (SMPL's arm is not exactly along x, its thigh slants).
    assert np.min(np.sum(a * b, axis=-1)) > 0.93


def test_retargeted_clip_moves_forward_on_the_floor(pair):
    dm, smpl = pair
    assert smpl.skeleton.name == "smpl22" and smpl.n_frames == dm.n_frames and smpl.clip == "smpl:deepmimic/cartwheel"
    walk = load_smpl("smpl:deepmimic/walk")
    assert walk.positions()[..., 1].min() == pytest.approx(0.02, abs=0.02)  # SMPL foot joints 2 cm over the sole
    assert walk.translation[-1, 2] - walk.translation[0, 2] > 1.0  # DeepMimic walks along +x, SMPL faces +z


def test_split_and_bad_input():
    split = smpl_split()
    assert all(c.startswith("smpl:deepmimic/") for c in split["train"] + split["validation"] + split["test"])
    with pytest.raises(ValueError, match="needs a deepmimic_humanoid motion"):
        retarget(load_smpl("smpl:deepmimic/walk"))
    with pytest.raises(ValueError, match="start with 'smpl:'"):
        load_smpl("deepmimic/walk")


def test_default_smpl_model_smooths_smpl_motion(bedlam_path):
    # The committed SMPL default (trained on retargeted clips only) runs on SMPL-X files: a generated one (random
    # motion, nothing to compare) and the BEDLAM fixture when it is present, where it must leave less error
    # than the noise it is given (about 60 % of the MPJPE and 7 % of the AAE over these seeds when written).
    from processing import metrics

    clean = processing.load(bedlam_path)
    errors = []
    for seed in range(3):
        noisy = processing.noise.apply(clean, "final", seed=seed)
        out = processing.smooth(noisy, "lstm")  # checkpoint "auto": models/smpl_lstm.onnx for smpl22
        assert out.rotations.shape == clean.rotations.shape
        errors.append((metrics.mpjpe(out, clean), metrics.mpjpe(noisy, clean)))
    smoothed, noise = np.sum(errors, axis=0)
    if bedlam_path.name == "bedlam_smplx_animation.npz":
        assert smoothed < 0.8 * noise
