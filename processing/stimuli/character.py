"""A skinned humanoid mesh generated from a :class:`processing.skeletons.Skeleton`.

The body is built from rounded primitives (capsules for limbs, rounded ellipsoids for the torso, head, hands and
feet), each rigidly attached to one joint, in the skeleton's rest pose. Parts are coloured by vertex colour so the
whole character is one mesh with one material: one draw call per character in the viewer.

Body parts are recognised by joint name (``hip``, ``knee``, ``ankle``, ``shoulder``, ``elbow``, ``wrist``,
``neck``, ``head``, ``spine``/``chest``); a bone whose joints match none of them becomes a plain capsule, so any
humanoid-like tree gets a readable figure.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from processing.skeletons import Skeleton, side

__all__ = ["CharacterMesh", "build_character", "rest_positions", "body_frame"]



def _linear(srgb: tuple[int, int, int]) -> tuple[int, int, int, int]:
    """An sRGB colour as the linear RGBA bytes that glTF's COLOR_0 holds (the viewer converts back to sRGB)."""
    c = np.asarray(srgb, dtype=np.float64) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    r, g, b = (int(round(v)) for v in 255.0 * lin)
    return (r, g, b, 255)


# Colours as they should look on screen (sRGB), chosen to read well on a light floor.
SKIN = _linear((224, 172, 138))
SHIRT = _linear((52, 110, 190))
TROUSERS = _linear((64, 64, 80))
SHOES = _linear((40, 32, 28))
FACE = _linear((120, 70, 60))

# Sphere tessellation: rings of latitude (odd, so that no ring sits on the equator where a capsule is split)
# and meridians. 7 x 12: about 1,300 vertices and 2,600 triangles for a 15-joint character. Under software GL
# the viewer's cost per character is mostly its triangles (drawn twice: shadow map and picture); 9 x 14 had
# 1.6x as many (bench/viewer_fps.mjs). At the 250-350 px a character is drawn, a 12-sided limb still reads round.
_N_LAT = 7
_N_LON = 12

_TORSO = re.compile(r"pelvis|root|^hips$|spine|chest|torso|abdomen|back")
_LEG_ROOT = re.compile(r"hip|thigh|upleg")
_ARM_ROOT = re.compile(r"collar|clavicle|shoulder")
_UPPER_ARM = re.compile(r"(?<!fore)arm$")  # BVH's LeftArm (after LeftShoulder, the clavicle)


@dataclass(frozen=True)
class CharacterMesh:
    """A rigidly skinned triangle mesh in the skeleton's rest pose.

    Attributes
    ----------
    positions : ndarray, shape (V, 3), float32
        Vertex positions in metres, rest pose, world frame of the skeleton (root at its rest offset).
    normals : ndarray, shape (V, 3), float32
        Unit vertex normals.
    colors : ndarray, shape (V, 4), uint8
        Vertex colours, RGBA.
    joints : ndarray, shape (V,), uint16
        The one joint each vertex follows (weight 1).
    indices : ndarray, shape (F * 3,), uint16 or uint32
        Triangle corner indices, counter-clockwise seen from outside.
    feet : ndarray, shape (V,), bool
        The vertices of the feet: the soles are what stands on the floor.
    """

    positions: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    joints: np.ndarray
    indices: np.ndarray
    feet: np.ndarray


@dataclass(frozen=True)
class _Part:
    joint: int
    centre: np.ndarray  # (3,)
    frame: np.ndarray  # (3, 3) columns: lateral, long axis, depth
    radii: tuple[float, float, float]
    half_length: float  # straight part of a capsule along the long axis
    roundness: float  # 1 = ellipsoid, < 1 = boxier (superellipsoid exponent)
    color: tuple[int, int, int, int]


def rest_positions(skeleton: Skeleton) -> np.ndarray:
    """World joint positions of the rest pose (identity local rotations), shape (J, 3), metres."""
    pos = np.zeros((skeleton.n_joints, 3))
    for d in range(1, int(skeleton.depth.max()) + 1):  # loop over tree depth, not joints
        js = np.flatnonzero(skeleton.depth == d)
        pos[js] = pos[skeleton.parents[js]] + skeleton.offsets[js]
    return pos


def body_frame(skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors (left, up, forward) of the character in its rest pose, each shape (3,).

    ``left`` points from the right hip to the left hip (sign from the joint names, axis from
    ``skeleton.lateral``); ``forward = left x up``, which is the direction a y-up character with that left faces.
    """
    up = np.array([0.0, 1.0, 0.0])
    left = np.zeros(3)
    left[skeleton.lateral] = 1.0
    rest = rest_positions(skeleton)
    names = skeleton.joint_names
    lefts = [i for i, n in enumerate(names) if side(n) == "left"]
    rights = [i for i, n in enumerate(names) if side(n) == "right"]
    if lefts and rights:
        gap = rest[lefts, skeleton.lateral].mean() - rest[rights, skeleton.lateral].mean()
        if gap < 0:
            left = -left
    return left, up, np.cross(left, up)


def build_character(skeleton: Skeleton) -> CharacterMesh:
    """The humanoid mesh for ``skeleton``: one mesh, one joint per vertex, vertex-coloured parts.

    The result depends only on the skeleton, so the six characters of a set look exactly alike.
    """
    parts = _parts(skeleton)
    unit = _unit_sphere()
    faces = _sphere_faces()
    positions, normals, colors, joints, indices, feet = [], [], [], [], [], []
    base = 0
    for part in parts:  # a few dozen parts, each vectorised over its vertices
        p, n = _place(part, unit)
        positions.append(p)
        normals.append(n)
        colors.append(np.broadcast_to(np.array(part.color, dtype=np.uint8), (len(p), 4)))
        joints.append(np.full(len(p), part.joint, dtype=np.uint16))
        feet.append(np.full(len(p), part.color == SHOES))
        indices.append(faces + base)
        base += len(p)
    index_type = np.uint16 if base < 65535 else np.uint32
    return CharacterMesh(
        positions=np.concatenate(positions).astype(np.float32),
        normals=np.concatenate(normals).astype(np.float32),
        colors=np.ascontiguousarray(np.concatenate(colors)),
        joints=np.concatenate(joints),
        indices=np.concatenate(indices).astype(index_type),
        feet=np.concatenate(feet),
    )


# -- body plan -------------------------------------------------------------------------------------------------


class _Plan:
    """What every part needs to know about the skeleton: rest pose, body axes, names, children, size."""

    def __init__(self, skeleton: Skeleton) -> None:
        self.skeleton = skeleton
        self.rest = rest_positions(skeleton)
        self.left, self.up, self.forward = body_frame(skeleton)
        # "mixamorig:LeftUpLeg" -> "leftupleg": the names of any skeleton, matched by the patterns above
        self.names = [n.rsplit(":", 1)[-1].lower() for n in skeleton.joint_names]
        # The joint a foot hangs from: an ankle, or in skeletons without ankles (BVH) the foot joint itself.
        has_ankles = any("ankle" in n for n in self.names)
        self.ankle = [("ankle" in n) if has_ankles else ("foot" in n) for n in self.names]
        self.children = [np.flatnonzero(skeleton.parents == j).tolist() for j in range(skeleton.n_joints)]
        # Leg length scales every thickness, so a child-sized or giant skeleton gets the same proportions.
        self.scale = float(np.clip((self.rest[:, 1].max() - self.rest[:, 1].min()) / 1.5, 0.3, 3.0))
        self.parts: list[_Part] = []

    def add(self, joint: int, centre: np.ndarray, axis: np.ndarray, radii: tuple[float, float, float],
            half_length: float = 0.0, roundness: float = 1.0, color: tuple[int, int, int, int] = SHIRT) -> None:
        self.parts.append(_Part(joint, np.asarray(centre, float), _frame(axis, self.left, self.up),
                                (radii[0] * self.scale, radii[1] * self.scale, radii[2] * self.scale),
                                half_length, roundness, color))


def _parts(skeleton: Skeleton) -> list[_Part]:
    plan = _Plan(skeleton)
    for j, name in enumerate(plan.names):
        if _TORSO.search(name) and skeleton.parents[j] < 0:
            # Pelvis block between the hips.
            plan.add(j, plan.rest[j] - 0.02 * plan.scale * plan.up, plan.up, (0.145, 0.10, 0.10), roundness=0.8,
                     color=TROUSERS)
        for c in plan.children[j]:
            _bone(plan, j, c)
        _end_parts(plan, j)
    return plan.parts


def _bone(plan: _Plan, j: int, c: int) -> None:
    """The part along the bone from joint ``j`` to its child ``c``, chosen by the joints' names."""
    name, child = plan.names[j], plan.names[c]
    vec = plan.rest[c] - plan.rest[j]
    length = float(np.linalg.norm(vec))
    if length < 1e-6:
        return
    axis, mid, half = vec / length, plan.rest[j] + 0.5 * vec, 0.5 * length
    if _TORSO.search(name):
        if _LEG_ROOT.search(child) or _ARM_ROOT.search(child):
            return  # the pelvis and chest cover hip and shoulder joints
        has_arms = any(_ARM_ROOT.search(plan.names[g]) for g in plan.children[c] + plan.children[j])
        width, depth = (0.16, 0.105) if has_arms else (0.13, 0.095)
        plan.add(j, mid, axis, (width, half / plan.scale + 0.05, depth), roundness=0.8, color=SHIRT)
        return
    if "ankle" in name or "foot" in name or "toe" in name:
        return  # the foot is drawn once, from the ankle
    for test, radius, color in _LIMBS:
        if test(name, child):
            plan.add(j, mid, axis, (radius, radius, radius), half_length=half, color=color)
            return
    plan.add(j, mid, axis, (0.04, 0.04, 0.04), half_length=half, color=SHIRT)


# Capsule radius (metres, for a 1.5 m leg-to-head span) and colour of a limb bone, by the names of its joints.
_LIMBS = (
    (lambda name, child: "neck" in name and "head" in child, 0.045, SKIN),
    (lambda name, child: "collar" in name or "clavicle" in name, 0.055, SHIRT),
    (lambda name, child: bool(_ARM_ROOT.search(name) or _UPPER_ARM.search(name)), 0.052, SHIRT),
    (lambda name, child: "elbow" in name or "forearm" in name, 0.042, SHIRT),
    (lambda name, child: bool(_LEG_ROOT.search(name)), 0.075, TROUSERS),
    (lambda name, child: "knee" in name or "shin" in name or "leg" in name, 0.056, TROUSERS),
)


def _end_parts(plan: _Plan, j: int) -> None:
    """Feet (from each ankle), hands and the head (from leaf joints)."""
    name, pos, scale, up = plan.names[j], plan.rest[j], plan.scale, plan.up
    skeleton, leaf = plan.skeleton, not plan.children[j]
    if plan.ankle[j]:
        below = pos[1] - min([pos[1]] + [plan.rest[c][1] for c in plan.children[j]])
        sole = below + skeleton.ground_clearance
        half_h = 0.5 * sole
        centre = pos + (half_h - sole) * up + 0.055 * scale * plan.forward
        plan.add(j, centre, plan.forward, (0.052, 0.115, half_h / scale), roundness=0.55, color=SHOES)
    if leaf and ("wrist" in name or "hand" in name):
        direction = _unit(skeleton.offsets[j], up)
        # A wrist without rotations of its own (DeepMimic's) marks the centre of a rigid hand; a jointed wrist
        # (SMPL's) is where the hand begins.
        reach = 0.025 if skeleton.fixed[j] else 0.075
        plan.add(j, pos + reach * scale * direction, direction, (0.034, 0.07, 0.048), roundness=0.8, color=SKIN)
    if leaf and ("head" in name or "neck" in name):
        direction = _unit(skeleton.offsets[j], up)
        if "neck" in name:  # a skeleton that ends at the neck: draw the neck, then the head above it
            plan.add(j, pos + 0.04 * scale * direction, direction, (0.05, 0.05, 0.05), half_length=0.04 * scale,
                     color=SKIN)
        centre = pos + (0.15 if "neck" in name else 0.09) * scale * direction
        plan.add(j, centre, direction, (0.085, 0.108, 0.098), color=SKIN)
        # A nose shows where the head faces.
        plan.add(j, centre + 0.095 * scale * plan.forward - 0.01 * scale * up, plan.forward, (0.018, 0.025, 0.018),
                 color=FACE)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else fallback


def _frame(axis: np.ndarray, left: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Columns (lateral, long axis, depth) of an orthonormal frame whose long axis is ``axis``."""
    b = axis / np.linalg.norm(axis)
    a = left - np.dot(left, b) * b
    if np.linalg.norm(a) < 0.3:  # a bone along the lateral axis (a collar bone): use up instead
        a = up - np.dot(up, b) * b
    a /= np.linalg.norm(a)
    c = np.cross(a, b)
    return np.stack([a, b, c], axis=1)


# -- geometry --------------------------------------------------------------------------------------------------


def _unit_sphere() -> np.ndarray:
    """Vertices of the unit sphere: north pole, rings, south pole; shape (2 + (N_LAT - 1) * N_LON, 3)."""
    lat = np.pi * np.arange(1, _N_LAT) / _N_LAT  # (N_LAT-1,) polar angles, poles excluded
    lon = 2 * np.pi * np.arange(_N_LON) / _N_LON
    ring = np.stack(
        [np.sin(lat)[:, None] * np.cos(lon)[None], np.repeat(np.cos(lat)[:, None], _N_LON, 1),
         np.sin(lat)[:, None] * np.sin(lon)[None]],
        axis=-1,
    ).reshape(-1, 3)
    return np.concatenate([[[0.0, 1.0, 0.0]], ring, [[0.0, -1.0, 0.0]]])


def _sphere_faces() -> np.ndarray:
    """Triangle indices into :func:`_unit_sphere`, counter-clockwise seen from outside, shape (F * 3,)."""
    n_rings = _N_LAT - 1
    lon = np.arange(_N_LON)
    nxt = (lon + 1) % _N_LON
    south = 1 + n_rings * _N_LON
    cap_n = np.stack([np.zeros(_N_LON, int), 1 + nxt, 1 + lon], axis=1)
    cap_s = np.stack([np.full(_N_LON, south), 1 + (n_rings - 1) * _N_LON + lon,
                      1 + (n_rings - 1) * _N_LON + nxt], axis=1)
    r = np.arange(n_rings - 1)[:, None]
    a = 1 + r * _N_LON + lon  # (rings-1, N_LON)
    b = 1 + r * _N_LON + nxt
    c = a + _N_LON
    d = b + _N_LON
    quads = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], axis=1).reshape(-1, 3)
    return np.concatenate([cap_n, quads, cap_s]).reshape(-1)


def _place(part: _Part, unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and normals of one part in the rest pose, each shape (V, 3)."""
    radii = np.asarray(part.radii)
    e = part.roundness
    # Superellipsoid: x = r * sign(u) |u|^e; its normal is proportional to sign(u) |u|^(2 - e) / r.
    local = radii * np.sign(unit) * np.abs(unit) ** e
    local[:, 1] += np.sign(unit[:, 1]) * part.half_length
    normal = np.sign(unit) * np.abs(unit) ** (2.0 - e) / radii
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return local @ part.frame.T + part.centre, normal @ part.frame.T
