"""Reading a stimulus ``.glb`` back: its animation as arrays, and its skinned mesh posed at any frame.

Used by the tests (a written file holds the Motion it was made from, within the quantisation bound of
:mod:`processing.stimuli.gltf`), by the set bounds and by the preview renderer.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pygltflib as gl

__all__ = ["GlbCharacter", "read_glb"]

_DTYPES = {gl.FLOAT: np.float32, gl.UNSIGNED_BYTE: np.uint8, gl.UNSIGNED_SHORT: np.uint16, gl.UNSIGNED_INT: np.uint32,
           gl.BYTE: np.int8, gl.SHORT: np.int16}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


@dataclass(frozen=True)
class GlbCharacter:
    """The content of one stimulus file.

    Attributes
    ----------
    joint_names : list of str, length J
    parents : ndarray, shape (J,), int (-1 for the root)
    rest_translation : ndarray, shape (J, 3), float32: node translations (the skeleton's offsets)
    times : ndarray, shape (T,), float32, seconds
    rotations : ndarray, shape (T, J, 4), float32, scalar-last (decoded from normalised shorts as glTF says)
    translation : ndarray, shape (T, 3), float32: the root node's translation channel
    positions, normals : ndarray, shape (V, 3), float32; positions as stored (quantised grid units: the inverse
        bind matrices scale them to metres), normals decoded (unit length to 1 %);
    colors : ndarray, shape (V, 4), uint8; joints (V, 4) uint8;
    weights : ndarray, shape (V, 4), float (normalised)
    indices : ndarray, shape (F, 3)
    inverse_bind : ndarray, shape (J, 4, 4), float32, row-major
    document : pygltflib.GLTF2
    """

    joint_names: list[str]
    parents: np.ndarray
    rest_translation: np.ndarray
    times: np.ndarray
    rotations: np.ndarray
    translation: np.ndarray
    positions: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    indices: np.ndarray
    inverse_bind: np.ndarray
    document: gl.GLTF2

    def joint_world(self, frame: int) -> np.ndarray:
        """World transforms of the joints at ``frame``, shape (J, 4, 4), by walking the node tree."""
        from scipy.spatial.transform import Rotation

        n = len(self.joint_names)
        local = np.tile(np.eye(4), (n, 1, 1))
        local[:, :3, :3] = Rotation.from_quat(self.rotations[frame].astype(np.float64)).as_matrix()
        local[:, :3, 3] = self.rest_translation
        local[0, :3, 3] = self.translation[frame]
        world = np.empty_like(local)
        for j in range(n):  # parents come first (the writer's order); J is small
            world[j] = local[j] if self.parents[j] < 0 else world[self.parents[j]] @ local[j]
        return world

    def skinned(self, frame: int) -> np.ndarray:
        """Vertex positions at ``frame`` by linear blend skinning, shape (V, 3)."""
        skin = self.joint_world(frame) @ self.inverse_bind  # (J, 4, 4)
        homo = np.concatenate([self.positions, np.ones((len(self.positions), 1), np.float32)], axis=1)
        per = np.einsum("vkab,vb->vka", skin[self.joints], homo)  # (V, 4 influences, 4)
        return (per[..., :3] * self.weights[..., None]).sum(axis=1)


def read_glb(source: str | Path | bytes) -> GlbCharacter:
    """Parse a stimulus written by :func:`processing.stimuli.gltf.motion_to_glb` (a path or the bytes)."""
    doc = gl.GLTF2.load_from_bytes(source) if isinstance(source, bytes) else gl.GLTF2().load(str(source))
    blob = doc.binary_blob()

    def arr(index: int) -> np.ndarray:
        acc = doc.accessors[index]
        view = doc.bufferViews[acc.bufferView]
        dtype = np.dtype(_DTYPES[acc.componentType])
        width = _WIDTH[acc.type]
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        per_row = (view.byteStride or dtype.itemsize * width) // dtype.itemsize  # padded rows (quantised)
        out = np.frombuffer(blob, dtype=dtype, count=(acc.count - 1) * per_row + width, offset=start)
        out = np.lib.stride_tricks.as_strided(out, (acc.count, width), (per_row * dtype.itemsize, dtype.itemsize))
        if acc.normalized and dtype.kind == "i":  # glTF: max(c / (2^(b-1) - 1), -1)
            top = float(2 ** (8 * dtype.itemsize - 1) - 1)
            out = np.maximum(out / np.float32(top), np.float32(-1.0)).astype(np.float32)
        elif not acc.normalized and dtype.kind == "i":
            out = out.astype(np.float32)
        else:
            out = out.copy()
        return out if width > 1 else out[:, 0]

    skin = doc.skins[0]
    joints = list(skin.joints)
    node_of = {node: j for j, node in enumerate(joints)}
    parents = np.full(len(joints), -1)
    for j, node in enumerate(joints):
        for child in doc.nodes[node].children or []:
            parents[node_of[child]] = j
    animation = doc.animations[0]
    n_frames = doc.accessors[animation.samplers[0].input].count
    rotations = np.zeros((n_frames, len(joints), 4), np.float32)
    translation = np.zeros((n_frames, 3), np.float32)
    times = arr(animation.samplers[0].input)  # every sampler shares the frame times
    for channel in animation.channels:
        sampler = animation.samplers[channel.sampler]
        times = arr(sampler.input)
        if channel.target.path == "rotation":
            rotations[:, node_of[channel.target.node]] = arr(sampler.output)
        elif channel.target.path == "translation":
            translation[:] = arr(sampler.output)
    prim = doc.meshes[0].primitives[0]
    attrs = prim.attributes
    weights = arr(attrs.WEIGHTS_0)
    if weights.dtype == np.uint8:
        weights = weights.astype(np.float32) / 255.0
    return GlbCharacter(
        joint_names=[doc.nodes[n].name for n in joints],
        parents=parents,
        rest_translation=np.array([doc.nodes[n].translation or [0, 0, 0] for n in joints], np.float32),
        times=times,
        rotations=rotations,
        translation=translation,
        positions=arr(attrs.POSITION),
        normals=arr(attrs.NORMAL),
        colors=arr(attrs.COLOR_0),
        joints=arr(attrs.JOINTS_0),
        weights=weights,
        indices=arr(prim.indices).reshape(-1, 3),
        inverse_bind=arr(skin.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1),
        document=doc,
    )
