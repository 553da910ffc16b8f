"""`.npz` motion files: BEDLAM / AMASS (SMPL-X, SMPL-H, SMPL) and jitterlab's native format.

Files are opened with ``allow_pickle=False``: an untrusted file can never run pickled code.
"""

from __future__ import annotations

import math
import tokenize
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from processing.datasets.native import NATIVE_FORMAT, motion_from_native
from processing.datasets.smpl import motion_from_smpl
from processing.errors import MotionError
from processing.motion import Motion

__all__ = ["load_npz", "read_npz"]

# Uncompressed bytes one file may hold: real BEDLAM / AMASS files are under 100 MB, and a few kB of zip can
# declare gigabytes (a zip bomb, or a .npy header claiming a huge shape that numpy would allocate up front).
MAX_UNCOMPRESSED_BYTES = 2 * 1024**3


def _check_members(path: Path) -> None:
    """Refuse members that are not .npy arrays or that declare more data than they hold, before numpy reads them."""
    with zipfile.ZipFile(path) as zf:
        infos = zf.infolist()
        total = sum(info.file_size for info in infos)
        if total > MAX_UNCOMPRESSED_BYTES:
            raise MotionError(path, f"uncompresses to {total} bytes, over the limit of {MAX_UNCOMPRESSED_BYTES}")
        for info in infos:
            with zf.open(info) as fh:
                try:
                    version = np.lib.format.read_magic(fh)
                    read_header = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, _, dtype = read_header(fh)
                    declared = math.prod(shape) * dtype.itemsize
                # numpy's header parser lets tokenizer errors through; a damaged deflate stream raises zlib.error
                except (ValueError, OverflowError, TypeError, SyntaxError, tokenize.TokenError, zlib.error,
                        EOFError) as exc:
                    raise MotionError(path, f"member {info.filename!r} is not a valid .npy array ({exc})") from None
                held = info.file_size - fh.tell()
                if not dtype.hasobject and declared > held:
                    raise MotionError(
                        path, f"member {info.filename!r} declares shape {shape} ({declared} bytes) but holds {held}"
                    )


def read_npz(path: Path, keys: list[str] | None = None) -> dict[str, np.ndarray]:
    """All arrays (or the named ones) of an ``.npz`` file, read without pickle; errors name the file and key."""
    try:
        _check_members(path)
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
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError, OverflowError) as exc:
        raise MotionError(path, f"corrupt or truncated .npz file ({type(exc).__name__}: {exc})") from None


def load_npz(path: str | Path, **options: Any) -> Motion:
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
