"""The embedded default data: the DeepMimic humanoid clips that the PyPI package `pybullet` ships.

They are read from the installed package (``pybullet_data/data/motions/humanoid3d_*.txt``), never copied into
this repository. ``pybullet_data`` is imported alone, so pybullet's physics module is never loaded.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from processing.errors import MotionError
from processing.motion import Motion

__all__ = ["EMBEDDED_PREFIX", "embedded_clips", "embedded_path", "load_embedded"]

EMBEDDED_PREFIX = "deepmimic/"
_PATTERN = "humanoid3d_*.txt"


@lru_cache(maxsize=1)
def _motions_dir() -> Path:
    try:
        import pybullet_data
    except ImportError:  # pragma: no cover - pybullet is a dependency
        problem = "the embedded clips need the `pybullet` package (pip install pybullet)"
        raise MotionError("deepmimic", problem) from None
    return Path(pybullet_data.getDataPath()) / "data" / "motions"


def embedded_clips() -> list[str]:
    """Names of the embedded clips, sorted: ``deepmimic/backflip``, ``deepmimic/cartwheel``, ..."""
    return sorted(EMBEDDED_PREFIX + p.stem.removeprefix("humanoid3d_") for p in _motions_dir().glob(_PATTERN))


def embedded_path(name: str) -> Path:
    """File of an embedded clip; an unknown name is a MotionError that lists the known ones."""
    short = name.removeprefix(EMBEDDED_PREFIX)
    path = _motions_dir() / f"humanoid3d_{short}.txt"
    if not name.startswith(EMBEDDED_PREFIX) or not path.is_file():
        raise MotionError(name, f"unknown embedded clip; known: {', '.join(embedded_clips())}")
    return path


@lru_cache(maxsize=32)
def load_embedded(name: str) -> Motion:
    """An embedded clip as a Motion (cached: Motions are immutable)."""
    from processing.datasets.deepmimic import load_deepmimic

    motion = load_deepmimic(embedded_path(name))
    return motion.replace(source=name, clip=name)
