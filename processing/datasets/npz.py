"""`.npz` motion files: BEDLAM / AMASS (SMPL-X, SMPL-H, SMPL) and jitterlab's native format.

Files are opened with ``allow_pickle=False``: an untrusted file can never run pickled code.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from processing.datasets.native import NATIVE_FORMAT, motion_from_native
from processing.datasets.smpl import motion_from_smpl
from processing.errors import MotionError
from processing.motion import Motion

__all__ = ["load_npz", "read_npz"]


def read_npz(path: Path, keys: list[str] | None = None) -> dict[str, np.ndarray]:
    """All arrays (or the named ones) of an ``.npz`` file, read without pickle; errors name the file and key."""
    try:
        with np.load(path, allow_pickle=False) as data:
            names = list(data.files)
            wanted = names if keys is None else [k for k in keys if k in names]
            out = {}
            for key in wanted:
                try:
                    out[key] = data[key]
                except ValueError as exc:  # object arrays need pickle, which we never allow
                    if "allow_pickle" in str(exc):
                        out[key] = None
                    else:
                        raise MotionError(path, f"key {key!r} is corrupt ({exc})") from None
            out["__files__"] = np.array(names)
            return out
    except MotionError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as exc:
        raise MotionError(path, f"corrupt or truncated .npz file ({type(exc).__name__}: {exc})") from None


def load_npz(path: str | Path, **options: object) -> Motion:
    """Read a native or SMPL-family ``.npz`` file into a Motion."""
    path = Path(path)
    data = read_npz(path)
    files = set(data["__files__"].tolist())
    fmt = data.get("format")
    if fmt is not None and fmt.shape == () and str(fmt) == NATIVE_FORMAT:
        if options:
            raise ValueError(f"{path}: options {sorted(options)} do not apply to a native motion file")
        return motion_from_native(path, data)
    if "poses" in files:
        return motion_from_smpl(path, data, **options)
    raise MotionError(
        path, f"unknown .npz layout: expected 'poses' (BEDLAM/AMASS) or a jitterlab motion; keys: {sorted(files)}"
    )
