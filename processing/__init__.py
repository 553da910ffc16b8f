"""The offline stage of jitterlab: load motion, forward kinematics, noise, smoothing, metrics.

>>> import processing
>>> m = processing.load("deepmimic/walk")
>>> noisy = processing.noise.apply(m, "final", seed=0)
>>> processing.metrics.mpjpe(noisy, m)  # doctest: +SKIP
"""

from __future__ import annotations

from typing import Any

from processing import metrics, noise, rotations
from processing.datasets import embedded_clips, load
from processing.errors import MotionError
from processing.motion import Motion, forward_kinematics
from processing.skeletons import DEEPMIMIC_HUMANOID, SMPL_BODY, Skeleton, get_skeleton

__all__ = [
    "Motion",
    "MotionError",
    "Skeleton",
    "SMPL_BODY",
    "DEEPMIMIC_HUMANOID",
    "embedded_clips",
    "forward_kinematics",
    "get_skeleton",
    "load",
    "metrics",
    "noise",
    "rotations",
    "smooth",
]


def smooth(motion: Motion, method: str, **params: Any) -> Motion:
    """Smooth ``motion`` with a registered method; see :mod:`processing.smoothing`."""
    from processing.smoothing import smooth as _smooth

    return _smooth(motion, method, **params)
