"""Where a set's characters ever are: the box around every skinned vertex of every stimulus over all frames.

The viewer spaces and frames a set's lanes from this box (docs/contracts.md, the manifest's per-set ``bounds``), so no
character is ever cut off or overlaps its neighbour during the whole animation, including the noisy and broken
versions, which reach further than the ground truth. The box is in the file's own frame (glTF: metres, y up), root
translation included, rounded outward to the millimetre so that it is the same text on every run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from processing.stimuli.readback import GlbCharacter, read_glb

__all__ = ["add_bounds", "set_bounds", "skinned_paths"]

# Frames skinned at once: (chunk, V, 4 influences, 4) float64 stays in the tens of megabytes.
_CHUNK = 64


def _joint_world_all(c: GlbCharacter) -> np.ndarray:
    """World transforms of every joint at every frame, shape (T, J, 4, 4)."""
    from scipy.spatial.transform import Rotation

    n_frames, n_joints = c.rotations.shape[:2]
    local = np.tile(np.eye(4), (n_frames, n_joints, 1, 1))
    local[..., :3, :3] = Rotation.from_quat(c.rotations.reshape(-1, 4).astype(np.float64)).as_matrix().reshape(
        n_frames, n_joints, 3, 3)
    local[..., :3, 3] = c.rest_translation
    local[:, 0, :3, 3] = c.translation
    world = np.empty_like(local)
    for j in range(n_joints):  # parents come first (the writer's order); the loop is over J joints, not frames
        p = c.parents[j]
        world[:, j] = local[:, j] if p < 0 else world[:, p] @ local[:, j]
    return world


def _hull_points(points: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of ``points`` (n, 3): a rigid motion's extremes lie among them."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) < 5:
        return points
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:  # flat or degenerate part
        return points


def skinned_paths(c: GlbCharacter) -> tuple[list[np.ndarray], np.ndarray]:
    """Vertex positions that bound the mesh at every frame, and the root's world position.

    Returns
    -------
    parts : list of ndarray, each shape (T, n, 3)
        Where the mesh's bounding points are at each frame. With one influence per vertex (the writer's mesh) each
        bone's part moves rigidly, so only its convex hull's vertices are skinned; otherwise every vertex is.
    root : ndarray, shape (T, 3)
    """
    world = _joint_world_all(c)
    skin = world @ c.inverse_bind.astype(np.float64)  # (T, J, 4, 4)
    homo = np.concatenate([c.positions, np.ones((len(c.positions), 1), np.float32)], axis=1).astype(np.float64)
    w = np.asarray(c.weights, np.float64)
    parts: list[np.ndarray] = []
    if np.all(w[:, 1:] == 0):
        for j in np.unique(c.joints[:, 0]):
            pts = _hull_points(homo[c.joints[:, 0] == j, :3])
            parts.append(np.einsum("tab,vb->tva", skin[:, j, :3, :3], pts) + skin[:, j, None, :3, 3])
    else:
        for start in range(0, len(skin), _CHUNK):
            m = skin[start:start + _CHUNK][:, c.joints]  # (t, V, 4, 4, 4)
            parts.append((np.einsum("tvkab,vb->tvka", m, homo)[..., :3] * w[None, :, :, None]).sum(axis=2))
        parts = [np.concatenate(parts, axis=0)]
    return parts, world[:, 0, :3, 3]


def _box(lo: np.ndarray, hi: np.ndarray) -> dict[str, list[float]]:
    # Rounded outward to the millimetre: never smaller than the truth, and the same text on every run.
    return {"min": [round(float(x), 3) for x in np.floor(lo * 1000) / 1000],
            "max": [round(float(x), 3) for x in np.ceil(hi * 1000) / 1000]}


def set_bounds(files: list[Path]) -> dict[str, Any]:
    """The boxes a set's characters stay in, in metres, over all frames of all ``files`` (the set's .glb).

    Returns
    -------
    dict
        ``{"min": [x, y, z], "max": [x, y, z], "about_root": {"min": [...], "max": [...]}}``: the box in the file's
        frame, and the box of the body about the set's root path (x and z relative to the root's position at the
        same frame, averaged over the set's files when they have equal lengths; y as it is). The viewer spaces lanes
        by the second and frames the travel with the first.
    """
    if not files:
        raise ValueError("files must name at least one .glb")
    chars = [skinned_paths(read_glb(f)) for f in files]
    lengths = {root.shape[0] for _, root in chars}
    shared = np.mean([root for _, root in chars], axis=0) if len(lengths) == 1 else None
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    rlo, rhi = np.full(3, np.inf), np.full(3, -np.inf)
    for parts, root in chars:
        ref = (shared if shared is not None else root) * np.array([1.0, 0.0, 1.0])
        for p in parts:
            lo, hi = np.minimum(lo, p.min(axis=(0, 1))), np.maximum(hi, p.max(axis=(0, 1)))
            rel = p - ref[:, None, :]
            rlo, rhi = np.minimum(rlo, rel.min(axis=(0, 1))), np.maximum(rhi, rel.max(axis=(0, 1)))
    return {**_box(lo, hi), "about_root": _box(rlo, rhi)}


def add_bounds(manifest: dict[str, Any], out: Path) -> dict[str, Any]:
    """``manifest`` with ``bounds`` on every set (and the training set), from the files under ``out``."""
    def with_bounds(st: dict[str, Any]) -> dict[str, Any]:
        return {**st, "bounds": set_bounds([out / s["file"] for s in st["stimuli"]])}

    sections = [{**sec, "sets": [with_bounds(st) for st in sec["sets"]]} for sec in manifest["sections"]]
    training = with_bounds(manifest["training"]) if manifest.get("training") else manifest.get("training")
    return {**manifest, "sections": sections, "training": training}
