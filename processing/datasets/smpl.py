"""BEDLAM and AMASS SMPL-family poses, reduced to the 22 SMPL body joints.

Layouts (docs/formats.md sections 1 and 2): ``poses`` is (T, 165) for SMPL-X (55 joints), (T, 156)
for SMPL-H (52) or (T, 72) for SMPL (24), axis-angle, root first, the 21 body joints next. BEDLAM is y-up; AMASS
is z-up and is turned to y-up by a rotation of -90 degrees about x applied to root orientation and translation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from processing import rotations as rot
from processing.errors import MotionError
from processing.motion import Motion
from processing.skeletons import SMPL_BODY

__all__ = ["motion_from_smpl", "detect_up"]

_POSE_WIDTHS = {165: "SMPL-X", 156: "SMPL-H", 72: "SMPL"}
_BODY = 22
_Z_UP_TO_Y_UP = Rotation.from_euler("x", -90, degrees=True)


def detect_up(files: set[str]) -> str | None:
    """'y' for BEDLAM's keys, 'z' for AMASS's, None when the keys do not tell."""
    if {"global_ori", "motion_info"} & files:
        return "y"
    if {"root_orient", "pose_body", "dmpls", "mocap_framerate"} & files:
        return "z"
    return None


def _real(value: np.ndarray) -> bool:
    # np.number would admit complex values, whose imaginary part float() or a cast would drop or choke on.
    return np.issubdtype(value.dtype, np.integer) or np.issubdtype(value.dtype, np.floating)


def _describe(value: np.ndarray | None) -> str:
    return "an object array" if value is None else f"shape {value.shape} dtype {value.dtype}"


def _scalar(data: dict, key: str, path: Path) -> float:
    value = data[key]
    if value is None or value.size != 1 or not _real(value):
        raise MotionError(path, f"key {key!r} must be one real number, got {_describe(value)}")
    number = float(value.reshape(()))
    if not np.isfinite(number) or number <= 0:
        raise MotionError(path, f"key {key!r} must be a positive frame rate, got {number}")
    return number


def motion_from_smpl(path: Path, data: dict, up: str | None = None, fps: float | None = None) -> Motion:
    """A Motion on :data:`SMPL_BODY` from the arrays of a BEDLAM or AMASS file.

    Parameters
    ----------
    up : {'y', 'z'}, optional
        The file's up axis; by default told from its keys (BEDLAM: y, AMASS: z).
    fps : float, optional
        Frame rate for files without ``mocap_frame_rate`` / ``mocap_framerate``.
    """
    files = set(data["__files__"].tolist())
    poses = data.get("poses")
    if poses is None or poses.ndim != 2 or poses.shape[1] not in _POSE_WIDTHS:
        shape = None if poses is None else poses.shape
        raise MotionError(path, f"'poses' must have shape (T, 165), (T, 156) or (T, 72); got {shape}")
    if not np.issubdtype(poses.dtype, np.floating) or poses.shape[0] < 1:
        raise MotionError(path, "'poses' must be a non-empty float array")
    if "trans" not in files or data.get("trans") is None:
        raise MotionError(path, "missing key 'trans' (root translation)")
    if not _real(data["trans"]):
        raise MotionError(path, f"'trans' must be a real number array, got dtype {data['trans'].dtype}")
    trans = np.asarray(data["trans"], dtype=np.float64)
    if trans.shape != (poses.shape[0], 3):
        raise MotionError(path, f"'trans' must have shape ({poses.shape[0]}, 3), got {trans.shape}")
    if not (np.all(np.isfinite(poses)) and np.all(np.isfinite(trans))):
        raise MotionError(path, "'poses' or 'trans' holds NaN or infinite values")
    if fps is None:
        key = next((k for k in ("mocap_frame_rate", "mocap_framerate") if k in files), None)
        if key is None:
            raise MotionError(path, "missing key 'mocap_frame_rate' or 'mocap_framerate' (or pass fps=)")
        fps = _scalar(data, key, path)
    up = up or detect_up(files)
    if up not in ("y", "z"):
        raise MotionError(path, "cannot tell the up axis from the keys; pass up='y' (BEDLAM) or up='z' (AMASS)")
    body = poses[:, : _BODY * 3].astype(np.float64).reshape(-1, _BODY, 3)
    quats = rot.rotvec_to_quat(body)
    if up == "z":
        root = _Z_UP_TO_Y_UP * Rotation.from_quat(quats[:, 0])
        quats[:, 0] = root.as_quat(canonical=True)
        trans = _Z_UP_TO_Y_UP.apply(trans)
    return Motion(
        rotations=rot.unroll(quats, axis=0),
        translation=trans,
        fps=fps,
        skeleton=SMPL_BODY,
        source=str(path),
        clip=path.stem,
        loop=False,
    )
