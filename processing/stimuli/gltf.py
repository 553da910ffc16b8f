"""Binary glTF 2.0 (``.glb``) of an animated, skinned character, written with pygltflib.

One file holds one mesh (one primitive, one material), one skin whose joints are the skeleton's joints, and one
animation: a rotation channel per joint and a translation channel on the root, keyed at every frame of the
Motion, LINEAR interpolation. Nothing in the file names the variant or the method: nodes are named after joints,
everything else is unnamed, and the asset's ``generator`` is the same for every stimulus.

The file is quantised to a size a participant downloads quickly (every form below is decoded by three.js's
GLTFLoader without a decoder library, and by the Khronos validator):

- joint rotations as normalised signed shorts (core glTF 2.0 allows them for rotation outputs): a component is
  off by at most 1/65534, a joint by at most about 0.0001 rad;
- vertex positions as signed shorts (``KHR_mesh_quantization``) in a power-of-two step of at most 1/32767 of the
  mesh's half extent (31 micrometres for a person), the step and the centre folded into the inverse bind matrices
  (a skinned mesh's own node transform is ignored by glTF); normals as normalised signed bytes;
- the root's translation and the key times stay float32 (core glTF requires floats there).

The file sizes do not depend on the motion: every stimulus of one skeleton and length has the same size, so a file's
size never tells the variants apart (an entropy coder such as EXT_meshopt_compression would).

The output is deterministic: the same Motion and mesh give the same bytes (no timestamps, fixed layout, JSON with
sorted keys).
"""

from __future__ import annotations

import json
import struct

import numpy as np
import pygltflib as gl

from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.stimuli.character import CharacterMesh, rest_positions

__all__ = ["motion_to_glb", "position_grid", "quantised_rotations", "stamp", "stored", "GENERATOR", "QUANTIZATION"]

GENERATOR = "jitterlab"
# Where :func:`stamp` writes a file's stimulus id, so that no two stimuli are byte-identical: identical files (the
# ground truth shown in two sections) would otherwise have equal hashes in the public manifest and tell a
# participant which variants never change.
_STAMP = b"\"stimulus\":\"" + b"0" * 16 + b"\""

_FLOAT = gl.FLOAT
_UBYTE = gl.UNSIGNED_BYTE
_SHORT = gl.SHORT
_BYTE = gl.BYTE
QUANTIZATION = "KHR_mesh_quantization"


def motion_to_glb(motion: Motion, mesh: CharacterMesh) -> bytes:
    """The ``.glb`` bytes of ``mesh`` skinned to ``motion.skeleton`` and animated by ``motion``.

    Parameters
    ----------
    motion : Motion
        T frames of J joints: ``rotations`` (T, J, 4) become the joints' rotation channels (glTF's order
        x, y, z, w is ours), ``translation`` (T, 3) the root's translation channel, keyed at ``k / fps`` s.
    mesh : CharacterMesh
        From :func:`processing.stimuli.character.build_character` for the same skeleton.

    Returns
    -------
    bytes
        A GLB container (JSON chunk + BIN chunk).
    """
    skeleton = motion.skeleton
    n_joints = skeleton.n_joints
    if mesh.joints.size and int(mesh.joints.max()) >= n_joints:
        raise ValueError(f"mesh refers to joint {int(mesh.joints.max())}, the skeleton has {n_joints} joints")
    if n_joints > 255:
        raise ValueError(f"skeleton has {n_joints} joints; at most 255 fit the unsigned-byte JOINTS_0")
    blob = _Blob()
    accessors = _mesh_accessors(blob, mesh, skeleton) + _animation_accessors(blob, motion)
    doc = _document(skeleton, accessors, blob)
    return _pack(doc, bytes(blob.data))


# Accessor indices: the mesh's (in _mesh_accessors' order), then the animation's (times, root translation, then
# one rotation accessor per joint).
(_POSITION, _NORMAL, _COLOR, _JOINTS, _WEIGHTS, _INDICES, _INVERSE_BIND,
 _TIMES, _TRANSLATION, _FIRST_ROTATION) = range(10)


def _mesh_accessors(blob: _Blob, mesh: CharacterMesh, skeleton: Skeleton) -> list[gl.Accessor]:
    """The mesh's vertex attributes, indices and inverse bind matrices, added to ``blob``."""
    step, centre = position_grid(mesh.positions)
    # Vertex attributes start on 4-byte boundaries (KHR_mesh_quantization): a fourth, zero component pads them.
    grid = np.zeros((len(mesh.positions), 4), np.int16)
    grid[:, :3] = np.rint((mesh.positions - centre) / step)
    pos = blob.add(grid, gl.ARRAY_BUFFER, stride=8)
    normals = np.zeros((len(mesh.normals), 4), np.int8)
    normals[:, :3] = np.rint(np.clip(mesh.normals, -1.0, 1.0) * 127)
    nrm = blob.add(normals, gl.ARRAY_BUFFER, stride=4)
    col = blob.add(mesh.colors, gl.ARRAY_BUFFER)
    joints4 = np.zeros((len(mesh.joints), 4), dtype=np.uint8)
    joints4[:, 0] = mesh.joints
    jnt = blob.add(joints4, gl.ARRAY_BUFFER)
    weights4 = np.zeros((len(mesh.joints), 4), dtype=np.uint8)
    weights4[:, 0] = 255  # normalised: exactly 1.0
    wgt = blob.add(weights4, gl.ARRAY_BUFFER)
    idx = blob.add(mesh.indices, gl.ELEMENT_ARRAY_BUFFER)
    # Rest rotations are identity, so each inverse bind matrix only undoes the joint's rest position; it first
    # turns the stored grid coordinates back into metres (step exact in float32: a power of two).
    ibm = np.tile(np.eye(4), (skeleton.n_joints, 1, 1))
    ibm[:, :3, 3] = centre - rest_positions(skeleton)
    ibm[:, :3, :3] *= step
    ibm_view = blob.add(np.ascontiguousarray(ibm.transpose(0, 2, 1)).astype(np.float32), None)  # column-major
    n_vertices = len(mesh.positions)
    return [
        _accessor(pos, _SHORT, n_vertices, "VEC3", grid[:, :3]),
        _accessor(nrm, _BYTE, n_vertices, "VEC3", normalized=True),
        _accessor(col, _UBYTE, n_vertices, "VEC4", normalized=True),
        _accessor(jnt, _UBYTE, n_vertices, "VEC4"),
        _accessor(wgt, _UBYTE, n_vertices, "VEC4", normalized=True),
        _accessor(idx, gl.UNSIGNED_SHORT if mesh.indices.dtype == np.uint16 else gl.UNSIGNED_INT,
                  len(mesh.indices), "SCALAR"),
        _accessor(ibm_view, _FLOAT, skeleton.n_joints, "MAT4"),
    ]


def _animation_accessors(blob: _Blob, motion: Motion) -> list[gl.Accessor]:
    """Key times, the root's translation and each joint's rotations, added to ``blob``."""
    n_frames = motion.n_frames
    times = (np.arange(n_frames) / motion.fps).astype(np.float32)
    time_view = blob.add(times, None)
    rot_view = blob.add(quantised_rotations(motion.rotations.transpose(1, 0, 2)), None)
    trans_view = blob.add(motion.translation.astype(np.float32), None)
    return [
        _accessor(time_view, _FLOAT, n_frames, "SCALAR", times[:, None]),
        _accessor(trans_view, _FLOAT, n_frames, "VEC3"),
    ] + [
        _accessor(rot_view, _SHORT, n_frames, "VEC4", normalized=True, byte_offset=j * n_frames * 8)
        for j in range(motion.skeleton.n_joints)
    ]


def _document(skeleton: Skeleton, accessors: list[gl.Accessor], blob: _Blob) -> gl.GLTF2:
    """The glTF document: the joints as nodes, one skinned mesh, one animation of every joint."""
    n_joints = skeleton.n_joints
    children = [np.flatnonzero(skeleton.parents == j).tolist() for j in range(n_joints)]
    nodes = [
        gl.Node(name=name, translation=_floats(skeleton.offsets[j]), children=children[j] or [])
        for j, name in enumerate(skeleton.joint_names)
    ]
    nodes.append(gl.Node(mesh=0, skin=0))
    samplers = [gl.AnimationSampler(input=_TIMES, output=_FIRST_ROTATION + j, interpolation="LINEAR")
                for j in range(n_joints)]
    samplers.append(gl.AnimationSampler(input=_TIMES, output=_TRANSLATION, interpolation="LINEAR"))
    channels = [
        gl.AnimationChannel(sampler=j, target=gl.AnimationChannelTarget(node=j, path="rotation"))
        for j in range(n_joints)
    ]
    channels.append(gl.AnimationChannel(sampler=n_joints, target=gl.AnimationChannelTarget(node=0, path="translation")))
    attributes = gl.Attributes(POSITION=_POSITION, NORMAL=_NORMAL, COLOR_0=_COLOR, JOINTS_0=_JOINTS,
                               WEIGHTS_0=_WEIGHTS)
    material = gl.Material(
        pbrMetallicRoughness=gl.PbrMetallicRoughness(baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.0,
                                                     roughnessFactor=0.65),
        doubleSided=False,
    )
    return gl.GLTF2(
        asset=gl.Asset(version="2.0", generator=GENERATOR, extras={"stimulus": "0" * 16}),
        extensionsUsed=[QUANTIZATION],
        extensionsRequired=[QUANTIZATION],
        scene=0,
        scenes=[gl.Scene(nodes=[0, n_joints])],
        nodes=nodes,
        meshes=[gl.Mesh(primitives=[gl.Primitive(attributes=attributes, indices=_INDICES, material=0,
                                                 mode=gl.TRIANGLES)])],
        materials=[material],
        skins=[gl.Skin(joints=list(range(n_joints)), inverseBindMatrices=_INVERSE_BIND, skeleton=0)],
        animations=[gl.Animation(samplers=samplers, channels=channels)],
        accessors=accessors,
        bufferViews=blob.views,
        buffers=[gl.Buffer(byteLength=len(blob.data))],
    )


def position_grid(positions: np.ndarray) -> tuple[float, np.ndarray]:
    """The step (m, a power of two) and centre (3,) of the signed-short grid that holds ``positions`` (V, 3)."""
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    centre = (lo + hi) / 2
    reach = float(np.abs(positions - centre).max())
    step = 2.0 ** np.ceil(np.log2(max(reach, 1e-6) / 32767))
    return float(step), centre.astype(np.float64)


def quantised_rotations(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) as glTF normalised signed shorts: ``round(q * 32767)``, same shape, int16."""
    return np.rint(np.clip(rotations, -1.0, 1.0) * 32767).astype(np.int16)


def stored(motion: Motion) -> Motion:
    """``motion`` as a file holds it: rotations (T, J, 4) decoded from normalised shorts (and made unit again, as
    a Motion's must be: a change of at most 3e-5), translation (T, 3) in float32, both returned as float64. What a
    participant sees, so what the key's metrics measure."""
    decoded = np.maximum(quantised_rotations(motion.rotations) / 32767.0, -1.0)
    rotations = decoded / np.linalg.norm(decoded, axis=-1, keepdims=True)
    return motion.replace(rotations=rotations, translation=motion.translation.astype(np.float32).astype(np.float64))


def stamp(glb: bytes, stimulus_id: str) -> bytes:
    """``glb`` with its stimulus id set to ``stimulus_id`` (16 hex digits; the file's length is unchanged)."""
    if len(stimulus_id) != 16 or any(c not in "0123456789abcdef" for c in stimulus_id):
        raise ValueError(f"stimulus_id must be 16 lowercase hex digits, got {stimulus_id!r}")
    json_end = 20 + struct.unpack_from("<I", glb, 12)[0]
    at = glb.find(_STAMP, 20, json_end)
    if at < 0:
        raise ValueError("glb has no stimulus stamp (not written by motion_to_glb)")
    field = b"\"stimulus\":\"" + stimulus_id.encode() + b"\""
    return glb[:at] + field + glb[at + len(field):]


class _Blob:
    """The BIN chunk under construction: each array gets its own 4-byte-aligned buffer view."""

    def __init__(self) -> None:
        self.data = bytearray()
        self.views: list[gl.BufferView] = []

    def add(self, array: np.ndarray, target: int | None, stride: int | None = None) -> int:
        raw = np.ascontiguousarray(array).tobytes()
        self.data.extend(b"\0" * (-len(self.data) % 4))
        view = gl.BufferView(buffer=0, byteOffset=len(self.data), byteLength=len(raw))
        if target is not None:
            view.target = target
        if stride is not None:
            view.byteStride = stride
        self.data.extend(raw)
        self.views.append(view)
        return len(self.views) - 1


def _accessor(view: int, component: int, count: int, kind: str, bounds: np.ndarray | None = None, *,
              normalized: bool = False, byte_offset: int = 0) -> gl.Accessor:
    acc = gl.Accessor(bufferView=view, componentType=component, count=count, type=kind, byteOffset=byte_offset)
    if normalized:
        acc.normalized = True
    if bounds is not None and np.issubdtype(bounds.dtype, np.integer):  # grid positions: exact integers
        acc.min = [int(v) for v in bounds.min(axis=0)]
        acc.max = [int(v) for v in bounds.max(axis=0)]
    elif bounds is not None:  # required on POSITION and on animation inputs; exact float32 values
        b = np.asarray(bounds, dtype=np.float32)
        acc.min = _floats(b.min(axis=0))
        acc.max = _floats(b.max(axis=0))
    return acc


def _floats(values: np.ndarray) -> list[float]:
    # float32 -> shortest repr of the float32 value, so the JSON is the same on every run and machine
    return [float(np.format_float_positional(np.float32(v), unique=True, trim="-")) for v in np.ravel(values)]


def _pack(doc: gl.GLTF2, binary: bytes) -> bytes:
    """GLB container: 12-byte header, JSON chunk padded with spaces, BIN chunk padded with zeros."""
    text = json.dumps(json.loads(doc.to_json()), sort_keys=True, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return b"".join([
        struct.pack("<III", 0x46546C67, 2, total),
        struct.pack("<II", len(text), 0x4E4F534A), text,
        struct.pack("<II", len(binary), 0x004E4942), binary,
    ])
