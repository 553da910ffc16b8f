"""jitterlab's own `.npz`: a Motion that reads back exactly (every array stored as float64, no pickle)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from processing.errors import MotionError
from processing.motion import Motion
from processing.skeletons import SKELETONS, Skeleton

__all__ = ["NATIVE_FORMAT", "save_native", "motion_from_native"]

NATIVE_FORMAT = "jitterlab-motion/1"
_REQUIRED = ["rotations", "translation", "fps", "skeleton", "joint_names", "parents", "offsets", "fixed"]


def save_native(motion: Motion, path: str | Path) -> Path:
    """Write ``motion`` to ``path`` (``.npz`` is appended by numpy when missing)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    s = motion.skeleton
    np.savez(
        path,
        format=np.array(NATIVE_FORMAT),
        rotations=motion.rotations,
        translation=motion.translation,
        fps=np.array(motion.fps),
        skeleton=np.array(s.name),
        joint_names=np.array(s.joint_names),
        parents=s.parents,
        offsets=s.offsets,
        fixed=np.array(s.fixed),
        axes=np.array([s.forward, s.lateral]),
        ground_clearance=np.array(s.ground_clearance),
        source=np.array(motion.source),
        clip=np.array(motion.clip),
        loop=np.array(motion.loop),
        metadata=np.array(json.dumps(dict(motion.metadata), sort_keys=True, default=str)),
    )
    return path


def motion_from_native(path: Path, data: dict) -> Motion:
    missing = [k for k in _REQUIRED if data.get(k) is None]
    if missing:
        raise MotionError(path, f"native motion file lacks {', '.join(missing)}")
    try:
        skeleton = Skeleton(
            name=str(data["skeleton"]),
            joint_names=tuple(str(n) for n in data["joint_names"]),
            parents=data["parents"],
            offsets=data["offsets"],
            fixed=tuple(bool(f) for f in data["fixed"]),
            forward=int(data["axes"][0]) if data.get("axes") is not None else 2,
            lateral=int(data["axes"][1]) if data.get("axes") is not None else 0,
            ground_clearance=float(data["ground_clearance"]) if data.get("ground_clearance") is not None else 0.0,
        )
        builtin = SKELETONS.get(skeleton.name)
        if builtin is not None and builtin.same_as(skeleton):
            skeleton = builtin
        return Motion(
            rotations=data["rotations"],
            translation=data["translation"],
            fps=float(data["fps"]),
            skeleton=skeleton,
            source=str(data["source"]) if data.get("source") is not None else str(path),
            clip=str(data["clip"]) if data.get("clip") is not None else path.stem,
            loop=bool(data["loop"]) if data.get("loop") is not None else False,
            metadata=_metadata(data.get("metadata")),
        )
    except MotionError:
        raise
    except (ValueError, TypeError, IndexError) as exc:
        raise MotionError(path, f"invalid native motion: {exc}") from None


def _metadata(stored: object) -> dict:
    """What the original reader recorded (a JSON object), or {} for files written before it was kept."""
    if stored is None:
        return {}
    try:
        value = json.loads(str(stored))  # a JSONDecodeError is a ValueError: the caller names the file
    except RecursionError:
        raise ValueError("metadata is nested too deeply") from None
    if not isinstance(value, dict):
        raise ValueError("metadata must be a JSON object")
    return value
