"""BVH motion capture (CMU, LaFAN1, Mixamo, ...) on the file's own skeleton.

The hierarchy (joint names, parents, offsets, channels, frame time) is read by the PyPI package ``bvhio``; the
MOTION block, a plain table of numbers, is read by numpy in one go and converted with scipy. What is kept:

- every ``ROOT``/``JOINT`` as a joint, with its name as written; ``End Site`` offsets are not joints;
- each joint's rotation order from its channel list: ``Zrotation Xrotation Yrotation`` is the intrinsic rotation
  ``R = Rz Rx Ry`` applied to column vectors, the BVH convention (scipy ``from_euler("ZXY", ..., degrees=True)``);
- the root's position channels as the root translation; a non-root joint's position channels must be constant
  (bone lengths are fixed here) and become its offset;
- units: BVH does not state them. ``units="auto"`` picks metres, centimetres, millimetres or inches, whichever
  makes the rest pose's height closest to a person's 1.7 m (ratio on a log scale); pass ``units=`` to say it;
- up axis: y, as BVH conventionally is; ``up="z"`` turns a z-up file to y-up (every offset, translation and local
  rotation is conjugated by -90 degrees about x, so the rest pose is y-up too).

A bad file is one :class:`processing.errors.MotionError` naming the file and the line.
"""

from __future__ import annotations

import itertools
import math
import re
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from processing import rotations as rot
from processing.errors import MotionError
from processing.motion import Motion
from processing.skeletons import Skeleton, body_axes

__all__ = ["UNITS", "load_bvh"]

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254}
_PERSON_M = 1.7
_MAX_BYTES = 512 * 1024 * 1024
_AXES = {"X": 0, "Y": 1, "Z": 2}
_Z_UP_TO_Y_UP = Rotation.from_euler("x", -90, degrees=True)


def load_bvh(path: str | Path, units: str | float = "auto", up: str = "y") -> Motion:
    """Read a BVH file into a :class:`Motion` on its own skeleton.

    Parameters
    ----------
    path : str or Path
    units : {"auto", "m", "cm", "mm", "inch"} or float
        Length unit of the file's offsets and positions, or metres per file unit.
    up : {"y", "z"}
        The file's up axis.

    Returns
    -------
    Motion
        Rotations (T, J, 4), translation (T, 3) metres y-up, ``fps = 1 / Frame Time``.
    """
    path = Path(path)
    if up not in ("y", "z"):
        raise ValueError(f"up must be 'y' or 'z', got {up!r}")
    lines = _lines(path)
    motion_at = _check_layout(path, lines)
    joints = _hierarchy(path)
    names, parents, offsets, channels = _flatten(joints)
    fps, frames = _frames(path, lines, motion_at, sum(len(c) for c in channels))
    rotations, translation, offsets = _convert(path, frames, names, channels, offsets)
    scale = _scale(path, units, offsets, parents)
    offsets, translation = offsets * scale, translation * scale
    if up == "z":
        turn = _Z_UP_TO_Y_UP.as_quat()
        offsets, translation = _Z_UP_TO_Y_UP.apply(offsets), _Z_UP_TO_Y_UP.apply(translation)
        rotations = rot.quat_multiply(rot.quat_multiply(turn, rotations), rot.quat_conjugate(turn))
    fixed = tuple(not any(c.endswith("rotation") for c in cs) for cs in channels)
    forward, lateral = body_axes(names, _rest(offsets, parents))
    skeleton = Skeleton(name=f"bvh/{path.stem}", joint_names=tuple(names), parents=np.array(parents),
                        offsets=offsets, fixed=fixed, forward=forward, lateral=lateral, ground_clearance=0.02)
    try:
        return Motion(rotations=rot.unroll(rot.normalise(rotations), axis=0), translation=translation, fps=fps,
                      skeleton=skeleton, source=str(path), clip=path.stem, loop=False)
    except ValueError as exc:
        raise MotionError(path, str(exc)) from None


def _lines(path: Path) -> list[str]:
    size = path.stat().st_size
    if size > _MAX_BYTES:
        raise MotionError(path, f"file of {size} bytes is too large for a BVH motion")
    try:
        return path.read_text(encoding="utf-8-sig").splitlines()
    except UnicodeDecodeError as exc:
        raise MotionError(path, f"is not UTF-8 text (byte {exc.start})") from None


def _check_layout(path: Path, lines: list[str]) -> int:
    """Index of the MOTION line; braces of the hierarchy balanced, MOTION, Frames and Frame Time present.

    bvhio's line reader loops for ever at the end of a file, so a truncated file is refused here first.
    """
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None or lines[first].split()[0] != "HIERARCHY":
        raise MotionError(path, f"line {1 if first is None else first + 1}: a BVH file starts with HIERARCHY")
    motion_at = next((i for i, line in enumerate(lines) if line.split()[:1] == ["MOTION"]), None)
    if motion_at is None:
        raise MotionError(path, f"line {len(lines)}: no MOTION section (the file ends inside the hierarchy)")
    depth = 0
    for i in range(first, motion_at):  # a few hundred hierarchy lines
        depth += lines[i].count("{") - lines[i].count("}")
        if depth < 0:
            raise MotionError(path, f"line {i + 1}: '}}' without a matching '{{'")
    if depth != 0:
        raise MotionError(path, f"line {motion_at + 1}: MOTION follows a hierarchy with {depth} unclosed '{{'")
    header = list(itertools.islice((line.split() for line in lines[motion_at + 1:] if line.strip()), 2))
    if len(header) < 2 or header[0][:1] != ["Frames:"] or header[1][:2] != ["Frame", "Time:"]:
        raise MotionError(path, f"line {motion_at + 2}: MOTION must be followed by 'Frames: N' and 'Frame Time: S'")
    return motion_at


def _hierarchy(path: Path):
    with warnings.catch_warnings():  # PyGLM's notice about its import name, not ours to act on
        warnings.simplefilter("ignore", PendingDeprecationWarning)
        import bvhio
    try:
        return bvhio.readAsBvh(str(path), loadKeyFrames=False)
    except SyntaxError as exc:
        raise MotionError(path, f"line {_error_line(path)}: {exc.args[0] if exc.args else exc}") from None
    except (ValueError, IndexError, OverflowError) as exc:
        raise MotionError(path, f"invalid BVH hierarchy ({exc})") from None


def _error_line(path: Path) -> int:
    """The line bvhio stopped at: its own count restarts in nested joints, so the hierarchy is read again through
    its reader on a file handle kept open, and the line is where the handle stands when the same error comes."""
    from bvhio.lib import Parser

    with path.open(encoding="utf-8-sig") as fh:
        try:
            Parser.parseLine(fh, 0)  # HIERARCHY, checked before
            _, tokens, info = Parser.parseLine(fh, 0)
            if tokens[0] != "ROOT":
                raise SyntaxError("ROOT", info)
            Parser._parseJoint(fh, Parser._deserializeJointName(tokens, info))
            return 0
        except SyntaxError:
            consumed = fh.tell()
    with path.open("rb") as fh:
        head = fh.read(consumed)
    return head.count(b"\n") + (0 if head.endswith(b"\n") else 1)


def _flatten(container) -> tuple[list[str], list[int], np.ndarray, list[list[str]]]:
    names: list[str] = []
    parents: list[int] = []
    offsets: list[tuple[float, float, float]] = []
    channels: list[list[str]] = []
    stack = [(container.Root, -1)]
    while stack:  # depth first, so every parent precedes its children as in the file
        joint, parent = stack.pop()
        names.append(joint.Name)
        parents.append(parent)
        offsets.append((joint.Offset.x, joint.Offset.y, joint.Offset.z))
        channels.append(list(joint.Channels))
        index = len(names) - 1
        stack.extend((child, index) for child in reversed(joint.Children))
    return names, parents, np.array(offsets, dtype=np.float64), channels


def _frames(path: Path, lines: list[str], motion_at: int, width: int) -> tuple[float, np.ndarray]:
    rows = [i for i in range(motion_at + 1, len(lines)) if lines[i].strip()]
    count_at, time_at, data = rows[0], rows[1], rows[2:]
    try:
        n_frames = int(lines[count_at].split()[1])
        frame_time = float(lines[time_at].split()[2])
    except (IndexError, ValueError):
        raise MotionError(path, f"line {count_at + 1}: 'Frames: N' and 'Frame Time: S' need a whole number and "
                          "a number") from None
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise MotionError(path, f"line {time_at + 1}: Frame Time must be a positive number of seconds, got "
                          f"{frame_time}")
    if n_frames < 1 or len(data) != n_frames:
        raise MotionError(path, f"line {count_at + 1}: 'Frames: {n_frames}' but {len(data)} frame lines follow")
    tokens = [lines[i].split() for i in data]
    wrong = next((k for k, t in enumerate(tokens) if len(t) != width), None)
    if wrong is not None:
        raise MotionError(path, f"line {data[wrong] + 1}: {len(tokens[wrong])} values, but the hierarchy declares "
                          f"{width} channels")
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError:
        bad = next(k for k, t in enumerate(tokens) if not _numbers(t))
        raise MotionError(path, f"line {data[bad] + 1}: a frame holds something that is not a number") from None
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        raise MotionError(path, f"line {data[int(np.argmin(finite))] + 1}: NaN or infinite value")
    fps = 1.0 / frame_time
    if abs(fps - round(fps)) < 1e-3 * fps:  # 0.0333333 s is 30 fps
        fps = float(round(fps))
    return fps, values


def _numbers(tokens: list[str]) -> bool:
    try:
        np.array(tokens, dtype=np.float64)
    except ValueError:
        return False
    return True


def _convert(path: Path, frames: np.ndarray, names: list[str], channels: list[list[str]],
             offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n_frames, n_joints = frames.shape[0], len(names)
    rotations = np.tile(rot.IDENTITY, (n_frames, n_joints, 1))
    translation = np.zeros((n_frames, 3))
    offsets = offsets.copy()
    start = 0
    by_order: dict[str, list[tuple[int, list[int]]]] = {}
    for j, cs in enumerate(channels):  # one pass over the joints, none over frames
        unknown = [c for c in cs if not re.fullmatch(r"[XYZ](position|rotation)", c)]
        if unknown:
            raise MotionError(path, f"joint {names[j]!r}: unknown channel {unknown[0]!r}")
        cols = {c: start + k for k, c in enumerate(cs)}
        start += len(cs)
        position = [cols.get(f"{a}position") for a in "XYZ"]
        if any(c is not None for c in position):
            values = np.stack([frames[:, c] if c is not None else np.full(n_frames, offsets[j, k])
                               for k, c in enumerate(position)], axis=1)
            if j == 0:
                translation = values
            else:
                spread = float(np.abs(values - values[0]).max())
                if spread > 1e-6 * max(1.0, float(np.abs(values).max())):
                    raise MotionError(path, f"joint {names[j]!r}: position channels change over the clip (by up "
                                      f"to {spread:g} file units); jitterlab keeps bone lengths fixed")
                offsets[j] = values[0]
        order = "".join(c[0] for c in cs if c.endswith("rotation"))
        if order:
            by_order.setdefault(order, []).append((j, [cols[f"{a}rotation"] for a in order]))
    for order, entries in by_order.items():  # usually one order for the whole file: one scipy call
        js = [j for j, _ in entries]
        angles = frames[:, [c for _, cols in entries for c in cols]].reshape(n_frames * len(js), len(order))
        quats = Rotation.from_euler(order, angles, degrees=True).as_quat()
        rotations[:, js] = quats.reshape(n_frames, len(js), 4)
    if channels and not any(c.endswith("position") for c in channels[0]):
        translation = np.tile(offsets[0], (n_frames, 1))
    offsets[0] = 0.0  # the root's place is its translation
    return rotations, translation, offsets


def _rest(offsets: np.ndarray, parents: list[int]) -> np.ndarray:
    pos = np.zeros_like(offsets)
    for j in range(1, len(parents)):  # once per joint, at load time
        pos[j] = pos[parents[j]] + offsets[j]
    return pos


def _scale(path: Path, units: str | float, offsets: np.ndarray, parents: list[int]) -> float:
    if isinstance(units, str) and units in UNITS:
        return UNITS[units]
    if isinstance(units, int | float) and not isinstance(units, bool) and math.isfinite(units) and units > 0:
        return float(units)
    if units != "auto":
        raise ValueError(f"units must be 'auto', one of {', '.join(UNITS)} or metres per unit, got {units!r}")
    rest = _rest(offsets, parents)
    height = float(np.ptp(rest, axis=0).max())
    if height <= 0:
        raise MotionError(path, "every offset is zero, so the skeleton's size (and units) cannot be told")
    return min(UNITS.values(), key=lambda s: abs(math.log(height * s / _PERSON_M)))
