"""A still image of one set's characters, drawn from the .glb files alone (skin + animation), with matplotlib.

For the researcher: each character is labelled with its variant from ``key.json``. Usage::

    jitterlab preview build/demo jitter-1 docs/screenshots/set-characters.png --time 1.2
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from processing.stimuli.readback import GlbCharacter, read_glb

__all__ = ["render_set"]

_LIGHT = np.array([0.35, -0.55, 0.75])  # matplotlib axes (x, -z, y): from the front-left, above


def render_set(bundle: str | Path, set_id: str, out: str | Path, *, time_s: float = 1.0, dpi: int = 110) -> Path:
    """Draw the characters of ``set_id`` side by side at ``time_s`` seconds and save a PNG at ``out``.

    Characters are ordered ground truth, noisy, then the others by name; all are moved and turned alike, so
    that the ground truth stands in the middle of its floor and faces the camera.
    """
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d import Axes3D
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    bundle = Path(bundle)
    key = json.loads((bundle / "key.json").read_text())
    if set_id not in key["sets"]:
        raise ValueError(f"set_id: no set {set_id!r} in {bundle / 'key.json'} (sets: {', '.join(sorted(key['sets']))})")
    stimuli = [(sid, s) for sid, s in key["stimuli"].items() if s["set_id"] == set_id]
    stimuli.sort(key=lambda item: (not item[1]["is_ground_truth"], not item[1]["is_noisy"], item[1]["variant"]))
    fig = Figure(figsize=(2.2 * len(stimuli), 3.0))
    floor = _floor(1.2)
    characters = [read_glb(bundle / "stimuli" / f"{sid}.glb") for sid, _ in stimuli]
    frame = int(np.clip(round(time_s * _fps(characters[0])), 0, len(characters[0].times) - 1))
    # Every character gets the ground truth's turn and shift, so a distorted root or heading stays visible.
    turn, shift = _view_of(characters[0], frame)
    for k, ((_, info), character) in enumerate(zip(stimuli, characters, strict=True)):
        tri, col = _shaded(character, (character.skinned(frame) - shift) @ turn)
        # One axes per character (matplotlib draws a 3-D axes in a square), one collection per axes so that
        # its depth sort orders floor tiles and body triangles together.
        ax: Axes3D = fig.add_axes((k / len(stimuli), 0.1, 1 / len(stimuli), 0.9), projection="3d")
        ax.add_collection3d(Poly3DCollection(np.concatenate([floor[0], tri]),
                                             facecolors=np.concatenate([floor[1], col]), edgecolors="none"))
        ax.set_xlim(-0.9, 0.9)
        ax.set_ylim(-0.9, 0.9)
        ax.set_zlim(0.0, 1.8)
        ax.set_box_aspect((1.0, 1.0, 1.0), zoom=1.35)
        ax.view_init(elev=10, azim=-90)
        ax.set_axis_off()
        fig.text((k + 0.5) / len(stimuli), 0.06, f"{chr(65 + k)}: {info['variant']}", ha="center", fontsize=11)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi, facecolor="white")
    return out


def _fps(character: GlbCharacter) -> float:
    return 1.0 / float(character.times[1] - character.times[0]) if len(character.times) > 1 else 30.0


def _shaded(character: GlbCharacter, verts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles in matplotlib's z-up axes and their Lambert-shaded colours, shapes (F, 3, 3) and (F, 3)."""
    tri = verts[character.indices][..., [0, 2, 1]] * np.array([1.0, -1.0, 1.0])  # (x, y, z) -> (x, -z, y)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    light = _LIGHT / np.linalg.norm(_LIGHT)
    # The axis swap mirrors handedness, so outward normals point the other way: hence the minus sign.
    shade = 0.25 + 0.75 * np.clip(-normal @ light, 0.0, 1.0)
    # COLOR_0 is linear: shade in linear light, then encode for the screen (sRGB).
    linear = np.clip(character.colors[character.indices[:, 0], :3].astype(float) / 255.0 * shade[:, None], 0, 1)
    return tri, np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def _floor(span: float) -> tuple[np.ndarray, np.ndarray]:
    """A chequered floor of small tiles, as triangles (F, 3, 3) and colours (F, 3), in matplotlib's axes."""
    half = span / 2 + 0.3
    x, y = np.meshgrid(np.arange(-half, half - 1e-9, 0.25), np.arange(-half, half - 1e-9, 0.25), indexing="ij")
    x, y = x.ravel(), y.ravel()
    z = np.zeros_like(x)
    corners = [np.stack([x + dx, y + dy, z], axis=1) for dx, dy in ((0, 0), (0.25, 0), (0.25, 0.25), (0, 0.25))]
    tris = np.concatenate([np.stack(corners[:3], 1), np.stack([corners[0], corners[2], corners[3]], 1)])
    light = (np.round(x / 0.25) + np.round(y / 0.25)) % 2 == 0
    tone = np.where(light, 0.86, 0.76)
    tone = np.concatenate([tone, tone])
    return tris, np.stack([tone, tone, tone * 0.97], axis=1)


def _view_of(character: GlbCharacter, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """A rotation (3, 3), for row vectors, and a shift (3,) that put ``character`` over the origin at ``frame``,
    facing the camera at 25 degrees."""
    world = character.joint_world(frame)[:, :3, 3]
    names = character.joint_names
    lefts = [i for i, n in enumerate(names) if n.startswith("left_") and "hip" in n]
    rights = [i for i, n in enumerate(names) if n.startswith("right_") and "hip" in n]
    shift = np.array([world[0, 0], 0.0, world[0, 2]])
    if not (lefts and rights):
        return np.eye(3), shift
    forward = np.cross(world[lefts[0]] - world[rights[0]], [0.0, 1.0, 0.0])
    angle = np.radians(25.0) - np.arctan2(forward[0], forward[2])
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]), shift
