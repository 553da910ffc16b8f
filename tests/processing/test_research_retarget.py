"""research/retarget.py: a Bandai Namco clip back onto the DeepMimic humanoid.

The reference is outside the retargeter: a DeepMimic clip written onto Bandai Namco's skeleton by the tests'
own writer (``bandai_layout.write_bvh``, world orientations with ``Rotation.align_vectors``), read by
``processing.load``, and moved back. Positions decide what can be recovered: every bone's direction (against
the file's joints), the knee and elbow bends (against the original clip); the twist of a nearly straight limb
and the foot's pitch (:data:`FOOT_PITCH`) cannot, so they are checked as what they must be.
"""

from __future__ import annotations

import numpy as np
import pytest

import processing
from processing import rotations as rot
from processing.motion import world_rotations
from research.retarget import FOOT_PITCH, retarget
from tests.processing.bandai_layout import write_bvh

# (DeepMimic bone, the Bandai Namco bone it follows, largest angle in degrees). A thigh, upper arm, the spine and
# the hip line follow exactly; a shin or forearm lies in its hinge's plane, which blends into the body's right
# axis below 20 degrees of bend, so a nearly straight limb's small sideways bend is lost.
BONES = [(("root", "chest"), ("Hips", "Chest"), 0.05), (("chest", "neck"), ("Chest", "Neck"), 0.05),
         (("left_hip", "right_hip"), ("UpperLeg_L", "UpperLeg_R"), 0.05)] + [
    b for side, s in (("left", "L"), ("right", "R")) for b in (
        ((f"{side}_hip", f"{side}_knee"), (f"UpperLeg_{s}", f"LowerLeg_{s}"), 0.05),
        ((f"{side}_shoulder", f"{side}_elbow"), (f"UpperArm_{s}", f"LowerArm_{s}"), 0.05),
        ((f"{side}_knee", f"{side}_ankle"), (f"LowerLeg_{s}", f"Foot_{s}"), 2.0),
        ((f"{side}_elbow", f"{side}_wrist"), (f"LowerArm_{s}", f"Hand_{s}"), 2.0))]


@pytest.fixture(scope="module")
def trio(tmp_path_factory):
    clip = processing.load("deepmimic/walk")
    source = processing.load(str(write_bvh(tmp_path_factory.mktemp("retarget") / "walk.bvh", clip)))
    return clip, source, retarget(source)


def _direction(m, a, b):
    p = m.positions()
    d = p[:, m.skeleton.index(b)] - p[:, m.skeleton.index(a)]
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def test_every_bone_points_where_the_source_bone_points(trio):
    clip, source, back = trio
    assert back.skeleton.same_as(clip.skeleton) and back.n_frames == clip.n_frames and back.fps == clip.fps
    for ours, theirs, degrees in BONES:
        cos = np.sum(_direction(source, *theirs) * _direction(back, *ours), axis=-1)
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < degrees, ours


def test_knees_and_elbows_are_hinges_that_bend_as_the_original(trio):
    clip, _, back = trio
    for joint in ("right_knee", "left_knee", "right_elbow", "left_elbow"):
        j = clip.skeleton.index(joint)
        ours, theirs = rot.quat_to_rotvec(back.rotations[:, j]), rot.quat_to_rotvec(clip.rotations[:, j])
        assert np.abs(ours[:, :2]).max() < 1e-6, joint  # about z only: DeepMimic's revolute joints
        np.testing.assert_allclose(ours[:, 2], theirs[:, 2], atol=0.01, err_msg=joint)
    for joint in ("right_wrist", "left_wrist"):
        np.testing.assert_allclose(np.abs(back.rotations[:, clip.skeleton.index(joint), 3]), 1.0, atol=1e-12)


def test_the_foot_is_the_original_lifted_by_the_foot_pitch(trio):
    clip, _, back = trio
    # The tests' writer levels Bandai Namco's toe line where DeepMimic's foot is level, so the foot comes back
    # turned up by FOOT_PITCH about its hinge axis: the angle between the two feet's forward axes (within the
    # twist a nearly straight leg hands down to its foot).
    for ankle in ("right_ankle", "left_ankle"):
        j = clip.skeleton.index(ankle)
        forward = [rot.quat_to_matrix(world_rotations(m.skeleton, m.rotations)[:, j])[..., 0] for m in (clip, back)]
        angle = np.degrees(np.arccos(np.clip(np.sum(forward[0] * forward[1], -1), -1, 1)))
        np.testing.assert_allclose(angle, np.degrees(FOOT_PITCH), atol=2.0, err_msg=ankle)


def test_a_file_without_the_joints_is_refused_by_name():
    with pytest.raises(ValueError, match="no joint"):
        retarget(processing.load("deepmimic/walk"))
