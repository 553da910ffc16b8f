"""The built-in skeletons: the SMPL 22-joint body and the DeepMimic humanoid.

Offsets are in metres, y-up, from each joint's parent in the parent's rest frame.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Skeleton", "SMPL_BODY", "DEEPMIMIC_HUMANOID", "SKELETONS", "body_axes", "get_skeleton", "side"]

# "left_hip", "LeftUpLeg", "LHipJoint", "l_knee", "mixamorig:LeftArm": a side word or a capital L/R before a
# capital or a separator. "LowerBack" and "Ribs" are no side.
_LEFT = re.compile(r"(?:^|[:_\s.-])(?:left|Left|LEFT|L(?=[A-Z_\s.-])|l(?=[A-Z_]))")
_RIGHT = re.compile(r"(?:^|[:_\s.-])(?:right|Right|RIGHT|R(?=[A-Z_\s.-])|r(?=[A-Z_]))")


def side(name: str) -> str | None:
    """``"left"``, ``"right"`` or ``None`` for a joint name, as motion-capture files spell it."""
    if _LEFT.search(name):
        return "left"
    if _RIGHT.search(name):
        return "right"
    return None


def body_axes(names: list[str] | tuple[str, ...], rest: np.ndarray) -> tuple[int, int]:
    """(forward, lateral) axes of a y-up skeleton from its rest joint positions (J, 3), metres.

    Lateral is the horizontal axis (x or z) along which the left and right joints lie furthest apart; forward
    is the other one. A skeleton without sides gets (2, 0): facing +z, left-right along x.
    """
    sides = [side(n) for n in names]
    lefts = [i for i, s in enumerate(sides) if s == "left"]
    rights = [i for i, s in enumerate(sides) if s == "right"]
    if not (lefts and rights):
        return 2, 0
    gap = np.abs(rest[lefts].mean(axis=0) - rest[rights].mean(axis=0))
    lateral = 0 if gap[0] >= gap[2] else 2
    return 2 - lateral, lateral


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy with rest offsets.

    Attributes
    ----------
    name : str
        Registry name, e.g. ``"smpl22"``.
    joint_names : tuple of str, length J
    parents : ndarray, shape (J,), int
        Parent index of each joint, ``-1`` for the root; every parent comes before its children.
    offsets : ndarray, shape (J, 3), float64
        Rest offset of each joint from its parent, metres, y-up (the root's is zero).
    fixed : tuple of bool, length J
        Joints without rotational data of their own (DeepMimic's wrists): noise leaves them alone.
    forward : int
        Axis the character faces in its rest pose (0 = +x, 2 = +z).
    lateral : int
        The character's left-right axis, the one that mirroring negates.
    ground_clearance : float
        Metres between the lowest joint centre and the sole when a foot is flat on the floor.
    """

    name: str
    joint_names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray
    fixed: tuple[bool, ...]
    forward: int
    lateral: int
    ground_clearance: float
    depth: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        parents = np.asarray(self.parents, dtype=np.int64)
        offsets = np.asarray(self.offsets, dtype=np.float64)
        n = len(self.joint_names)
        if parents.shape != (n,) or offsets.shape != (n, 3) or len(self.fixed) != n:
            raise ValueError(f"skeleton {self.name}: parents, offsets and fixed must describe {n} joints")
        if parents[0] != -1 or np.any(parents[1:] >= np.arange(1, n)) or np.any(parents[1:] < 0):
            raise ValueError(f"skeleton {self.name}: joint 0 must be the root and parents must precede children")
        depth = np.zeros(n, dtype=np.int64)
        for j in range(1, n):
            depth[j] = depth[parents[j]] + 1
        parents.setflags(write=False)
        offsets.setflags(write=False)
        depth.setflags(write=False)
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "depth", depth)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def index(self, joint: str) -> int:
        """Index of a joint by name; a ValueError lists the known names."""
        try:
            return self.joint_names.index(joint)
        except ValueError:
            known = ", ".join(self.joint_names)
            raise ValueError(f"skeleton {self.name} has no joint {joint!r}; joints: {known}") from None

    def mirror_map(self) -> np.ndarray:
        """Index of each joint's left-right counterpart (itself for central joints), shape (J,)."""
        swapped = [
            n.replace("left_", "\0").replace("right_", "left_").replace("\0", "right_") for n in self.joint_names
        ]
        return np.array([self.joint_names.index(s) for s in swapped], dtype=np.int64)

    def same_as(self, other: Skeleton) -> bool:
        return (
            self.joint_names == other.joint_names
            and np.array_equal(self.parents, other.parents)
            and np.allclose(self.offsets, other.offsets, atol=1e-9)
        )

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "joint_names": list(self.joint_names),
            "parents": self.parents.tolist(),
            "offsets": self.offsets.tolist(),
        }


# SMPL body, 22 joints: names from vchoutas/smplx `smplx/joint_names.py`, parents from Stanford-TML/EDGE `vis.py`,
# mean-shape (betas = 0) rest offsets; see docs/formats.md section 3. Rest pose: T-pose facing +z.
_SMPL = [
    ("pelvis", -1, (0.0, 0.0, 0.0)),
    ("left_hip", 0, (0.05858135, -0.08228004, -0.01766408)),
    ("right_hip", 0, (-0.06030973, -0.09051332, -0.01354254)),
    ("spine1", 0, (0.00443945, 0.12440352, -0.03838522)),
    ("left_knee", 1, (0.04345142, -0.38646945, 0.008037)),
    ("right_knee", 2, (-0.04325663, -0.38368791, -0.00484304)),
    ("spine2", 3, (0.00448844, 0.1379564, 0.02682033)),
    ("left_ankle", 4, (-0.01479032, -0.42687458, -0.037428)),
    ("right_ankle", 5, (0.01905555, -0.4200455, -0.03456167)),
    ("spine3", 6, (-0.00226458, 0.05603239, 0.00285505)),
    ("left_foot", 7, (0.04105436, -0.06028581, 0.12204243)),
    ("right_foot", 8, (-0.03483987, -0.06210566, 0.13032329)),
    ("neck", 9, (-0.0133902, 0.21163553, -0.03346758)),
    ("left_collar", 9, (0.07170245, 0.11399969, -0.01889817)),
    ("right_collar", 9, (-0.08295366, 0.11247234, -0.02370739)),
    ("head", 12, (0.01011321, 0.08893734, 0.05040987)),
    ("left_shoulder", 13, (0.12292141, 0.04520509, -0.019046)),
    ("right_shoulder", 14, (-0.11322832, 0.04685326, -0.00847207)),
    ("left_elbow", 16, (0.2553319, -0.01564902, -0.02294649)),
    ("right_elbow", 17, (-0.26012748, -0.01436928, -0.03126873)),
    ("left_wrist", 18, (0.26570925, 0.01269811, -0.00737473)),
    ("right_wrist", 19, (-0.26910836, 0.00679372, -0.00602676)),
]

# DeepMimic humanoid: offsets from DeepMimic `data/characters/humanoid3d.txt` (= pybullet humanoid.urdf x 0.25);
# docs/formats.md section 4. Right is +z, the character faces +x, the rest pose has the arms down. The wrists carry no
# rotation in the motion files; they are kept as fixed leaf joints so that hand positions enter the metrics.
_DEEPMIMIC = [
    ("root", -1, (0.0, 0.0, 0.0)),
    ("chest", 0, (0.0, 0.236151, 0.0)),
    ("neck", 1, (0.0, 0.223894, 0.0)),
    ("right_hip", 0, (0.0, 0.0, 0.084887)),
    ("right_knee", 3, (0.0, -0.421546, 0.0)),
    ("right_ankle", 4, (0.0, -0.409870, 0.0)),
    ("right_shoulder", 1, (-0.02405, 0.24350, 0.18311)),
    ("right_elbow", 6, (0.0, -0.274788, 0.0)),
    ("right_wrist", 7, (0.0, -0.258947, 0.0)),
    ("left_hip", 0, (0.0, 0.0, -0.084887)),
    ("left_knee", 9, (0.0, -0.421546, 0.0)),
    ("left_ankle", 10, (0.0, -0.409870, 0.0)),
    ("left_shoulder", 1, (-0.02405, 0.24350, -0.18311)),
    ("left_elbow", 12, (0.0, -0.274788, 0.0)),
    ("left_wrist", 13, (0.0, -0.258947, 0.0)),
]


def _make(name: str, rows: list, fixed: set[str], forward: int, lateral: int, clearance: float) -> Skeleton:
    return Skeleton(
        name=name,
        joint_names=tuple(r[0] for r in rows),
        parents=np.array([r[1] for r in rows]),
        offsets=np.array([r[2] for r in rows]),
        fixed=tuple(r[0] in fixed for r in rows),
        forward=forward,
        lateral=lateral,
        ground_clearance=clearance,
    )


# Clearances: DeepMimic's foot box reaches 0.05 m below the ankle (humanoid3d.txt); SMPL's foot joint sits about
# 0.02 m above the sole of the mean-shape mesh.
SMPL_BODY = _make("smpl22", _SMPL, set(), forward=2, lateral=0, clearance=0.02)
DEEPMIMIC_HUMANOID = _make(
    "deepmimic_humanoid", _DEEPMIMIC, {"right_wrist", "left_wrist"}, forward=0, lateral=2, clearance=0.05
)
SKELETONS = {s.name: s for s in (SMPL_BODY, DEEPMIMIC_HUMANOID)}


def get_skeleton(name: str) -> Skeleton:
    try:
        return SKELETONS[name]
    except KeyError:
        raise ValueError(f"unknown skeleton {name!r}; known: {', '.join(SKELETONS)}") from None
