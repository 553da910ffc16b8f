"""DeepMimic humanoid motion files: JSON ``{"Loop": "wrap" | "none", "Frames": [[44 numbers], ...]}``.

Layout of a frame (xbpeng/DeepMimic README; bullet3 ``humanoid_pose_interpolator.py``): duration, root position
(3), root rotation (w, x, y, z), then chest, neck, right hip as quaternions, right knee as one angle about z,
right ankle and right shoulder as quaternions, right elbow as one angle, and the same for the left side.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from processing import rotations as rot
from processing.errors import MotionError
from processing.motion import Motion
from processing.skeletons import DEEPMIMIC_HUMANOID

__all__ = ["load_deepmimic", "FRAME_WIDTH"]

FRAME_WIDTH = 44
_MAX_BYTES = 64 * 1024 * 1024  # a real clip is under 200 kB; refuse to parse a file that could exhaust memory

# (joint name, first column, kind): kind 4 = quaternion w, x, y, z; kind 1 = angle about the joint's z axis.
_COLUMNS = [
    ("chest", 8, 4),
    ("neck", 12, 4),
    ("right_hip", 16, 4),
    ("right_knee", 20, 1),
    ("right_ankle", 21, 4),
    ("right_shoulder", 25, 4),
    ("right_elbow", 29, 1),
    ("left_hip", 30, 4),
    ("left_knee", 34, 1),
    ("left_ankle", 35, 4),
    ("left_shoulder", 39, 4),
    ("left_elbow", 43, 1),
]


def _frames(path: Path) -> tuple[np.ndarray, bool]:
    size = path.stat().st_size
    if size > _MAX_BYTES:
        raise MotionError(path, f"file of {size} bytes is too large for a DeepMimic motion")
    try:
        doc = json.loads(path.read_bytes())
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, bad UTF-8, integers over 4300 digits
        raise MotionError(path, f"not a known motion format (not an .npz, and not DeepMimic JSON: {exc})") from None
    if not isinstance(doc, dict) or "Frames" not in doc:
        raise MotionError(path, "DeepMimic JSON needs an object with a 'Frames' list")
    raw = doc["Frames"]
    if not isinstance(raw, list) or not raw:
        raise MotionError(path, "'Frames' must be a non-empty list of frames")
    bad = next((i for i, f in enumerate(raw) if not isinstance(f, list) or len(f) != FRAME_WIDTH), None)
    if bad is not None:
        raise MotionError(path, f"Frames[{bad}] must be a list of {FRAME_WIDTH} numbers")
    try:
        frames = np.array(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer beyond float64's range
        raise MotionError(path, "'Frames' must hold numbers only (within float64's range)") from None
    if not np.all(np.isfinite(frames)):
        row = int(np.flatnonzero(~np.all(np.isfinite(frames), axis=1))[0])
        raise MotionError(path, f"Frames[{row}] holds NaN or infinite values")
    loop = doc.get("Loop", "none")
    if loop not in ("wrap", "none"):
        raise MotionError(path, f"'Loop' must be 'wrap' or 'none', got {loop!r}")
    return frames, loop == "wrap"


def _quaternions(block: np.ndarray, path: Path, joint: str) -> np.ndarray:
    xyzw = block[:, [1, 2, 3, 0]]
    # A component near float64's limit overflows the norm to inf: the unit-quaternion check downstream names it.
    with np.errstate(over="ignore"):
        norm = np.linalg.norm(xyzw, axis=-1)
    if np.any(norm < 1e-9):
        raise MotionError(path, f"{joint} holds a zero quaternion")
    # Several shipped clips hold non-unit quaternions (kick's right hip by up to 0.417): normalise them.
    return rot.normalise(xyzw)


def load_deepmimic(path: str | Path) -> Motion:
    """Read a DeepMimic humanoid clip into a Motion on :data:`DEEPMIMIC_HUMANOID` (15 joints)."""
    path = Path(path)
    frames, loop = _frames(path)
    durations = frames[:, 0]
    positive = durations[durations > 0]
    if positive.size == 0:
        raise MotionError(path, "no frame has a positive duration, so the frame rate is unknown")
    # One clip (roll) has a single frame of double length; the median is the clip's frame period.
    with np.errstate(over="ignore"):  # checked just below
        fps = float(1.0 / np.median(positive))
    if not np.isfinite(fps):
        raise MotionError(path, f"frame duration {np.median(positive)!r} s is too small for a frame rate")
    # Durations are written with 4 to 6 decimals (0.016666): 60.0024 fps means 60.
    if abs(fps - round(fps)) < 1e-3 * fps:
        fps = float(round(fps))
    skel = DEEPMIMIC_HUMANOID
    rotations = np.tile(rot.IDENTITY, (frames.shape[0], skel.n_joints, 1))
    rotations[:, 0] = _quaternions(frames[:, 4:8], path, "root")
    for joint, col, kind in _COLUMNS:
        j = skel.index(joint)
        if kind == 4:
            rotations[:, j] = _quaternions(frames[:, col : col + 4], path, joint)
        else:
            half = frames[:, col] / 2.0
            rotations[:, j, 2] = np.sin(half)
            rotations[:, j, 3] = np.cos(half)
    return Motion(
        rotations=rot.unroll(rotations, axis=0),
        translation=frames[:, 1:4],
        fps=fps,
        skeleton=skel,
        source=str(path),
        clip=path.stem.removeprefix("humanoid3d_"),
        loop=loop,
    )
