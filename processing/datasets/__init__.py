"""Readers for motion sources, one module per format, and `load`, which picks the right one."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from processing.datasets.embedded import EMBEDDED_PREFIX, embedded_clips, load_embedded
from processing.errors import MotionError
from processing.motion import Motion

__all__ = ["load", "embedded_clips", "EMBEDDED_PREFIX"]

_ZIP_MAGIC = b"PK\x03\x04"


def load(source: str | Path, **options: Any) -> Motion:
    """Read a motion.

    Parameters
    ----------
    source : str or Path
        An embedded clip name such as ``"deepmimic/walk"``; a BEDLAM or AMASS ``.npz`` (SMPL-X poses (T, 165) or
        SMPL-H poses (T, 156), reduced to the 22 SMPL body joints); a native jitterlab ``.npz``; a BVH file
        (``.bvh`` or starting with ``HIERARCHY``, on its own skeleton); an Acclaim ``.amc`` (the CMU Motion Capture
        Database) on the ``.asf`` beside it; or a DeepMimic motion file (JSON with 44 numbers a frame, whatever
        its name).
    **options
        Passed to the format's reader, e.g. ``up="z"`` for an SMPL file whose axes cannot be told from its keys,
        ``units="cm"`` for a BVH file (see :func:`processing.datasets.bvh.load_bvh`), ``asf=``, ``fps=`` for an
        AMC file (see :func:`processing.datasets.amc.load_amc`).

    Returns
    -------
    Motion

    Raises
    ------
    MotionError (a ValueError) naming the source and the problem: missing file, unknown or corrupt format,
    missing keys, wrong shapes, non-finite values.
    """
    name = str(source)
    if isinstance(source, str) and source.startswith(EMBEDDED_PREFIX) and not Path(source).exists():
        return load_embedded(source)
    path = Path(source)
    if not path.exists():
        known = ", ".join(embedded_clips()[:3])
        raise MotionError(name, f"no such file or embedded clip (embedded clips look like {known}, ...)")
    if not path.is_file():
        raise MotionError(name, "is not a file")
    try:
        with path.open("rb") as fh:
            head = fh.read(4)
    except OSError as exc:
        raise MotionError(name, f"cannot be read ({exc.strerror})") from None
    if head == _ZIP_MAGIC:
        from processing.datasets.npz import load_npz

        return load_npz(path, **options)
    if path.suffix.lower() == ".bvh" or head == b"HIER":
        from processing.datasets.bvh import load_bvh

        return load_bvh(path, **options)
    if path.suffix.lower() == ".amc":
        from processing.datasets.amc import load_amc

        return load_amc(path, **options)
    if path.suffix.lower() == ".asf":
        raise MotionError(name, "an ASF file holds a skeleton, not motion: load an .amc file beside it")
    from processing.datasets.deepmimic import load_deepmimic

    return load_deepmimic(path, **options)
