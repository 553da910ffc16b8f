"""A BVH file in Bandai Namco's layout, written for the tests: its skeleton, an embedded clip moved onto it.

Layout as the dataset's files have it (``dataset/*/data/*.bvh``): a static ``ROOT joint_Root`` at the origin
above ``Hips``, 6 channels (``Xposition Yposition Zposition Zrotation Xrotation Yrotation``) on every joint, the
position channels equal to the offsets except on Hips, centimetres, 30 fps. Joint names, hierarchy and offsets
are those of the dataset's files (e.g. ``dataset-2_run_feminine_021.bvh``): every bone lies along +-x in the
rest pose, so the body's pose lives in the rotations (the hips carry about 90 degrees in every frame), which is
what makes the thesis's rotation noise move this skeleton's joints by other amounts than DeepMimic's.

The motion is a DeepMimic clip retargeted by world orientations: joint j follows DeepMimic joint k(j),
``W'_j = W_k C_j``, with ``C_j`` the rotation (``Rotation.align_vectors``) that turns j's rest offsets to its
children onto the directions of k's bones in DeepMimic's rest pose; local rotations are ``W'_parent^-1 W'_j``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from processing.motion import Motion, world_rotations
from processing.skeletons import DEEPMIMIC_HUMANOID

# name, parent, offset (cm), DeepMimic joint followed, DeepMimic bone direction of each child (rest, world).
_UP, _DOWN, _FWD = (0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0)
_LEFT, _RIGHT = (0.0, 0.0, -1.0), (0.0, 0.0, 1.0)
JOINTS: list[tuple[str, str | None, tuple[float, float, float], str]] = [
    ("Hips", None, (-17.1583, 93.1646, 452.98), "root"),
    ("Spine", "Hips", (15.7357, 0.0, 0.0), "root"),
    ("Chest", "Spine", (8.98455, -0.406207, 0.0), "chest"),
    ("Neck", "Chest", (16.3773, 0.0, 0.0), "neck"),
    ("Head", "Neck", (6.45672, 0.0, 0.0), "neck"),
    ("Shoulder_L", "Chest", (12.9942, -0.242716, 4.98039), "chest"),
    ("UpperArm_L", "Shoulder_L", (5.34809, 0.0, 0.0), "left_shoulder"),
    ("LowerArm_L", "UpperArm_L", (24.3286, 1.87007e-05, 0.0), "left_elbow"),
    ("Hand_L", "LowerArm_L", (22.2916, 0.0, 0.0), "left_elbow"),
    ("Shoulder_R", "Chest", (12.9945, -0.242716, -4.98039), "chest"),
    ("UpperArm_R", "Shoulder_R", (-5.34813, 0.0, 0.0), "right_shoulder"),
    ("LowerArm_R", "UpperArm_R", (-24.3289, 0.000322201, 0.0), "right_elbow"),
    ("Hand_R", "LowerArm_R", (-22.2915, -0.000108084, 0.0), "right_elbow"),
    ("UpperLeg_L", "Hips", (-2.19248, -6.46944, 0.0), "left_hip"),
    ("LowerLeg_L", "UpperLeg_L", (39.0811, 0.0, -1.23785e-05), "left_knee"),
    ("Foot_L", "LowerLeg_L", (40.9854, 0.0, -1.26872e-05), "left_ankle"),
    ("Toes_L", "Foot_L", (11.7543, 0.0, 0.0), "left_ankle"),
    ("UpperLeg_R", "Hips", (-2.19251, 6.46944, 0.0), "right_hip"),
    ("LowerLeg_R", "UpperLeg_R", (-39.0811, -0.00228153, -0.0401928), "right_knee"),
    ("Foot_R", "LowerLeg_R", (-40.9854, 0.0, 0.0), "right_ankle"),
    ("Toes_R", "Foot_R", (-11.7543, 0.0, 0.0), "right_ankle"),
]
# Where each child's bone points in DeepMimic's rest pose (faces +x, right +z, arms down).
CHILD_DIRECTION = {
    "Spine": _UP, "UpperLeg_L": _LEFT, "UpperLeg_R": _RIGHT, "Chest": _UP, "Neck": _UP,
    "Shoulder_L": (-0.1, 1.0, -0.75), "Shoulder_R": (-0.1, 1.0, 0.75), "Head": _UP,
    "UpperArm_L": _LEFT, "UpperArm_R": _RIGHT, "LowerArm_L": _DOWN, "LowerArm_R": _DOWN, "Hand_L": _DOWN,
    "Hand_R": _DOWN, "LowerLeg_L": _DOWN, "LowerLeg_R": _DOWN, "Foot_L": _DOWN, "Foot_R": _DOWN,
    "Toes_L": _FWD, "Toes_R": _FWD,
}
NAMES = [j[0] for j in JOINTS]


def _corrections() -> list[Rotation]:
    out = []
    for name, *_ in JOINTS:
        children = [j for j in JOINTS if j[1] == name]
        if not children:  # an end joint: its End Site has no length, any orientation will do
            out.append(out[NAMES.index(next(j[1] for j in JOINTS if j[0] == name))])
            continue
        ours = np.array([c[2] for c in children], dtype=np.float64)
        theirs = np.array([CHILD_DIRECTION[c[0]] for c in children], dtype=np.float64)
        ours /= np.linalg.norm(ours, axis=1, keepdims=True)
        theirs /= np.linalg.norm(theirs, axis=1, keepdims=True)
        out.append(Rotation.align_vectors(theirs, ours)[0])
    return out


def write_bvh(path: Path, motion: Motion) -> Path:
    """Write DeepMimic ``motion`` retargeted onto the Bandai Namco skeleton to ``path`` in the dataset's layout."""
    if not motion.skeleton.same_as(DEEPMIMIC_HUMANOID):
        raise ValueError("write_bvh takes a clip on the DeepMimic humanoid")

    t = motion.n_frames
    world_dm = world_rotations(DEEPMIMIC_HUMANOID, motion.rotations)
    corrections = _corrections()
    world = [Rotation.from_quat(world_dm[:, DEEPMIMIC_HUMANOID.index(k)]) * c
             for (_, _, _, k), c in zip(JOINTS, corrections, strict=True)]
    columns = [np.zeros((t, 6))]  # joint_Root: static at the origin
    hips = motion.translation * 100.0
    for i, (_, parent, offset, _) in enumerate(JOINTS):
        local = world[i] if parent is None else world[NAMES.index(parent)].inv() * world[i]
        position = hips if parent is None else np.broadcast_to(offset, (t, 3))
        columns.append(np.hstack([position, local.as_euler("ZXY", degrees=True)]))
    lines = ["HIERARCHY", "ROOT joint_Root", "{", "\tOFFSET 0.0 0.0 0.0", f"\t{_CHANNELS}"]
    lines += _hierarchy(None, 1)
    lines += ["}", "MOTION", f"Frames: {t}", f"Frame Time: {1.0 / motion.fps:.6f}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in np.hstack(columns)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


_CHANNELS = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"


def _hierarchy(parent: str | None, depth: int) -> list[str]:
    out = []
    tab = "\t" * depth
    for name, p, offset, _ in JOINTS:
        if p != parent:
            continue
        out += [f"{tab}JOINT {name}", tab + "{", f"{tab}\tOFFSET {offset[0]} {offset[1]} {offset[2]}",
                f"{tab}\t{_CHANNELS}"]
        inner = _hierarchy(name, depth + 1)
        out += inner or [f"{tab}\tEnd Site", tab + "\t{", f"{tab}\t\tOFFSET 0.0 0.0 0.0", tab + "\t}"]
        out.append(tab + "}")
    return out
