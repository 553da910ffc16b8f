"""SMPL training motions made from the embedded DeepMimic clips, by retargeting them to the SMPL 22-joint body.

jitterlab embeds no SMPL data (BEDLAM and AMASS are licensed), so the default SMPL smoother learns the noise on
the 15 DeepMimic clips moved onto the SMPL skeleton. A clip is named ``"smpl:" + DeepMimic name``, e.g.
``"smpl:deepmimic/walk"``, wherever a training or evaluation clip list takes names.

Retargeting matches world orientations, not local angles. The two skeletons' rest poses differ in their axes
(DeepMimic faces +x with +z to its right, SMPL faces +z with +x to its left: the yaw ``A`` by -90 degrees about
y maps one onto the other) and in their arms (DeepMimic's hang down, SMPL's T-pose holds them out along +-x).
With ``W_k`` the world rotation of DeepMimic joint ``k``, the SMPL joint ``j`` mapped to it gets the world
rotation ``A W_k A^-1 C_j``, where ``C_j`` turns SMPL's rest bone direction onto DeepMimic's (the identity
except for the arms: -90 degrees about z on the left, +90 on the right, +-x onto -y), and its local rotation is
its parent's world rotation inverted times its own. The joint mapping (SMPL <- DeepMimic):

==============================  ==============================================================
pelvis                          root
spine1, spine2, spine3          chest: its local rotation split in three equal parts (rotation vector / 3)
left/right hip, knee, ankle     left/right hip, knee, ankle
left/right foot                 left/right ankle (local identity: DeepMimic has no toe joint)
neck                            neck
head                            neck (local identity)
left/right collar               chest (local identity)
left/right shoulder, elbow      left/right shoulder, elbow, with the arm's rest correction C
left/right wrist                left/right elbow (local identity: DeepMimic's wrists carry no rotation)
==============================  ==============================================================

The root translation is turned by ``A`` and scaled by the ratio of the standing root heights (SMPL's mean shape
is about 11 % taller at the hip than the DeepMimic humanoid), so that feet stay on the floor.
"""

from __future__ import annotations

import numpy as np

from processing import rotations as rot
from processing.motion import Motion, world_rotations
from processing.skeletons import DEEPMIMIC_HUMANOID, SMPL_BODY, Skeleton

__all__ = ["PREFIX", "JOINT_MAP", "retarget", "load_smpl", "smpl_split"]

PREFIX = "smpl:"

# SMPL joint -> (DeepMimic joint whose world rotation it takes, rest correction: None, "left" or "right" arm).
# The spine is handled apart (the chest split in three).
JOINT_MAP: dict[str, tuple[str, str | None]] = {
    "pelvis": ("root", None), "spine3": ("chest", None),
    "left_hip": ("left_hip", None), "right_hip": ("right_hip", None),
    "left_knee": ("left_knee", None), "right_knee": ("right_knee", None),
    "left_ankle": ("left_ankle", None), "right_ankle": ("right_ankle", None),
    "left_foot": ("left_ankle", None), "right_foot": ("right_ankle", None),
    "neck": ("neck", None), "head": ("neck", None),
    "left_collar": ("chest", None), "right_collar": ("chest", None),
    "left_shoulder": ("left_shoulder", "left"), "right_shoulder": ("right_shoulder", "right"),
    "left_elbow": ("left_elbow", "left"), "right_elbow": ("right_elbow", "right"),
    "left_wrist": ("left_elbow", "left"), "right_wrist": ("right_elbow", "right"),
}
_A = rot.rotvec_to_quat(np.array([0.0, -np.pi / 2, 0.0]))
_ARM = {"left": rot.rotvec_to_quat(np.array([0.0, 0.0, -np.pi / 2])),
        "right": rot.rotvec_to_quat(np.array([0.0, 0.0, np.pi / 2]))}


def _root_height(skeleton: Skeleton) -> float:
    """Height of the root over the soles in the rest pose, metres."""
    rest = np.zeros((skeleton.n_joints, 3))
    for j, p in enumerate(skeleton.parents):
        if p >= 0:
            rest[j] = rest[p] + skeleton.offsets[j]
    return float(-rest[:, 1].min() + skeleton.ground_clearance)


def retarget(motion: Motion) -> Motion:
    """The DeepMimic-humanoid ``motion`` on the SMPL 22-joint body (see the module docstring for the mapping).

    Parameters
    ----------
    motion : Motion on ``deepmimic_humanoid``, rotations (T, 15, 4)

    Returns
    -------
    Motion on ``smpl22``, rotations (T, 22, 4), same frame rate, loop flag and clip name with ``"smpl:"`` before it.
    """
    if not motion.skeleton.same_as(DEEPMIMIC_HUMANOID):
        raise ValueError(f"{motion.clip or motion.source}: retargeting to SMPL needs a deepmimic_humanoid motion, "
                         f"got skeleton {motion.skeleton.name!r}")
    dm = DEEPMIMIC_HUMANOID
    world_dm = world_rotations(dm, motion.rotations)
    # A W A^-1: the DeepMimic world rotation expressed in SMPL's axes.
    conj = rot.quat_multiply(rot.quat_multiply(_A, world_dm), rot.quat_conjugate(_A))
    sk = SMPL_BODY
    world = np.empty((motion.n_frames, sk.n_joints, 4))
    for name, (source, arm) in JOINT_MAP.items():
        w = conj[:, dm.index(source)]
        world[:, sk.index(name)] = w if arm is None else rot.quat_multiply(w, _ARM[arm])
    chest = rot.quat_multiply(rot.quat_conjugate(conj[:, dm.index("root")]), conj[:, dm.index("chest")])
    third = rot.rotvec_to_quat(rot.quat_to_rotvec(chest) / 3.0)
    world[:, sk.index("spine1")] = rot.quat_multiply(world[:, sk.index("pelvis")], third)
    world[:, sk.index("spine2")] = rot.quat_multiply(world[:, sk.index("spine1")], third)
    local = np.empty_like(world)
    for j, p in enumerate(sk.parents):
        local[:, j] = world[:, j] if p < 0 else rot.quat_multiply(rot.quat_conjugate(world[:, p]), world[:, j])
    scale = _root_height(sk) / _root_height(dm)
    translation = (motion.translation @ rot.quat_to_matrix(_A).T) * scale
    return Motion(rotations=rot.normalise(rot.unroll(local, axis=0)), translation=translation, fps=motion.fps,
                  skeleton=sk, source=f"{PREFIX}{motion.source or motion.clip}", clip=f"{PREFIX}{motion.clip}",
                  loop=motion.loop)


def load_smpl(name: str) -> Motion:
    """The clip ``"smpl:" + DeepMimic name`` (or path): that clip loaded and retargeted."""
    if not name.startswith(PREFIX):
        raise ValueError(f"SMPL training clip names start with {PREFIX!r}, got {name!r}")
    import processing

    return retarget(processing.load(name[len(PREFIX):]))


def smpl_split(seed: int = 0) -> dict[str, list[str]]:
    """The embedded clips' default split, every name with ``"smpl:"`` before it."""
    from processing.splits import default_split

    split = default_split(seed)
    return {k: [PREFIX + c for c in split[k]] for k in ("train", "validation", "test")}
