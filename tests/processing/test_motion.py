"""Forward kinematics, the Motion container, tiling and grounding."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import processing
from processing import rotations as rot
from processing.motion import Motion, forward_kinematics, world_rotations
from processing.skeletons import DEEPMIMIC_HUMANOID, SMPL_BODY, Skeleton


def _chain() -> Skeleton:
    return Skeleton(
        name="chain3",
        joint_names=("root", "a", "b"),
        parents=np.array([-1, 0, 1]),
        offsets=np.array([[0, 0, 0], [1.0, 0, 0], [0, 2.0, 0]]),
        fixed=(False, False, False),
        forward=2,
        lateral=0,
        ground_clearance=0.0,
    )


def test_fk_hand_computed_chain():
    skel = _chain()
    q = np.tile(rot.IDENTITY, (1, 3, 1))
    q[0, 0] = Rotation.from_euler("z", 90, degrees=True).as_quat()  # root turns +x into +y
    q[0, 1] = Rotation.from_euler("z", -90, degrees=True).as_quat()  # a turns back
    p = forward_kinematics(skel, q, np.array([[10.0, 0, 0]]))
    np.testing.assert_allclose(p[0, 0], [10, 0, 0], atol=1e-12)
    np.testing.assert_allclose(p[0, 1], [10, 1, 0], atol=1e-12)  # (1,0,0) rotated by +90 about z
    np.testing.assert_allclose(p[0, 2], [10, 3, 0], atol=1e-12)  # (0,2,0) rotated by 90 - 90 = 0


@pytest.mark.parametrize("skeleton", [SMPL_BODY, DEEPMIMIC_HUMANOID])
def test_rest_pose_is_cumulative_offsets(skeleton):
    q = np.tile(rot.IDENTITY, (2, skeleton.n_joints, 1))
    p = forward_kinematics(skeleton, q, np.zeros((2, 3)))
    expected = np.zeros((skeleton.n_joints, 3))
    for j in range(1, skeleton.n_joints):
        expected[j] = expected[skeleton.parents[j]] + skeleton.offsets[j]
    np.testing.assert_allclose(p[0], expected, atol=1e-15)
    np.testing.assert_array_equal(p[0], p[1])


def test_fk_matches_scipy_reference_on_real_clip():
    m = processing.load("deepmimic/cartwheel")
    skel = m.skeleton
    fast = m.positions()
    # slow reference: joint by joint with scipy Rotation objects
    world = [None] * skel.n_joints
    slow = np.zeros_like(fast)
    for j in range(skel.n_joints):
        local = Rotation.from_quat(m.rotations[:, j])
        if skel.parents[j] < 0:
            world[j] = local
            slow[:, j] = m.translation
        else:
            parent = skel.parents[j]
            world[j] = world[parent] * local
            slow[:, j] = slow[:, parent] + world[parent].apply(skel.offsets[j].copy())
    np.testing.assert_allclose(fast, slow, atol=1e-12)


@pytest.mark.parametrize("skeleton", [DEEPMIMIC_HUMANOID, SMPL_BODY], ids=lambda s: s.name)
def test_world_rotations_are_scipys_composition_joint_by_joint(skeleton):
    rng = np.random.default_rng(3)
    local = Rotation.random(40 * skeleton.n_joints, random_state=rng).as_quat().reshape(40, skeleton.n_joints, 4)
    world: list[Rotation] = []
    for j, p in enumerate(skeleton.parents):  # the slow reference: scipy Rotation objects, one joint at a time
        own = Rotation.from_quat(local[:, j])
        world.append(own if p < 0 else world[p] * own)
    ours = Rotation.from_quat(world_rotations(skeleton, local).reshape(-1, 4))
    theirs = Rotation.concatenate(world)
    # The same rotations (q and -q alike): the angle between each pair is zero.
    order = np.arange(40 * skeleton.n_joints).reshape(40, -1).T.ravel()
    assert np.max((ours[order] * theirs.inv()).magnitude()) < 1e-12


@pytest.mark.parametrize("clip", processing.embedded_clips())
def test_bone_lengths_constant(clip):
    m = processing.load(clip)
    p = m.positions()
    skel = m.skeleton
    child = np.arange(1, skel.n_joints)
    lengths = np.linalg.norm(p[:, child] - p[:, skel.parents[child]], axis=-1)
    np.testing.assert_allclose(lengths, np.broadcast_to(np.linalg.norm(skel.offsets[child], axis=-1), lengths.shape),
                               atol=1e-12)


def test_fk_deterministic_bitwise():
    m = processing.load("deepmimic/dance_a")
    assert m.positions().tobytes() == m.positions().tobytes()


def test_motion_validation_messages():
    skel = DEEPMIMIC_HUMANOID
    good = np.tile(rot.IDENTITY, (4, skel.n_joints, 1))
    with pytest.raises(ValueError, match="rotations must have shape"):
        Motion(good[:, :3], np.zeros((4, 3)), 30, skel)
    with pytest.raises(ValueError, match="translation must have shape"):
        Motion(good, np.zeros((3, 3)), 30, skel)
    bad = good.copy()
    bad[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        Motion(bad, np.zeros((4, 3)), 30, skel)
    with pytest.raises(ValueError, match="unit quaternions"):
        Motion(good * 2, np.zeros((4, 3)), 30, skel)
    with pytest.raises(ValueError, match="fps"):
        Motion(good, np.zeros((4, 3)), 0, skel)


def test_tile_carries_root_forward_and_repeats_pose():
    walk = processing.load("deepmimic/walk")
    period = walk.n_frames - 1
    tiled = walk.tile(5.0)
    assert tiled.n_frames == 150
    # the second cycle's local joint rotations equal the first's (up to sign); the first is the clip closed
    a, b = tiled.rotations[:period, 1:], tiled.rotations[period : 2 * period, 1:]
    closed, _ = walk.closed_cycle()
    np.testing.assert_allclose(np.abs(np.sum(a * closed[:period, 1:], axis=-1)), 1.0, atol=1e-9)
    np.testing.assert_allclose(np.abs(np.sum(a * b, axis=-1)), 1.0, atol=1e-9)
    # the root has moved on by one stride at the start of cycle 2
    stride = walk.translation[-1] - walk.translation[0]
    np.testing.assert_allclose(tiled.translation[period, [0, 2]], (walk.translation[0] + stride)[[0, 2]], atol=1e-9)
    # no jump at the seam: the step across the seam is like the steps around it
    steps = np.linalg.norm(np.diff(tiled.positions(), axis=0), axis=-1).max(axis=1)
    assert steps[period - 1] < 3 * np.median(steps)


def test_tile_refuses_non_looping_clip_too_short():
    kick = processing.load("deepmimic/kick")
    with pytest.raises(ValueError, match="does not loop"):
        kick.tile(10.0)
    assert kick.tile(1.0).n_frames == 30


def test_grounding_puts_lowest_sole_on_floor():
    m = processing.load("deepmimic/run")
    g = m.grounded()
    low = g.positions()[..., 1].min() - g.skeleton.ground_clearance
    assert abs(low) < 1e-12
    noisy = processing.noise.apply(m, "final", seed=1).grounded(reference=m)
    np.testing.assert_allclose(noisy.translation[:, 1] - m.translation[:, 1], g.translation[0, 1] - m.translation[0, 1])


def test_slice_bounds():
    m = processing.load("deepmimic/walk")
    assert m.slice(5, 10).n_frames == 5
    with pytest.raises(ValueError, match="frame range"):
        m.slice(10, 100)


def test_joint_major_matrices_are_scipys_bit_for_bit():
    from processing.motion import _matrices

    q = np.random.default_rng(5).normal(size=(7, 4, 300))  # (K, 4, N), not normalised: scipy normalises too
    expected = Rotation.from_quat(q.transpose(0, 2, 1).reshape(-1, 4)).as_matrix().reshape(7, 300, 3, 3)
    assert _matrices(q).tobytes() == np.ascontiguousarray(expected.transpose(0, 2, 3, 1)).tobytes()
