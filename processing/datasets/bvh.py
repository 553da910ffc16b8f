"""BVH motion capture (CMU, LaFAN1, Mixamo, ...) on the file's own skeleton.

The hierarchy (joint names, parents, offsets, channels, frame time) is read by the PyPI package ``bvhio``; the
MOTION block, a plain table of numbers, is read by numpy in one go and converted with scipy. What is kept:

- every ``ROOT``/``JOINT`` as a joint, with its name as written; ``End Site`` offsets are not joints;
- each joint's rotation order from its channel list: ``Zrotation Xrotation Yrotation`` is the intrinsic rotation
  ``R = Rz Rx Ry`` applied to column vectors, the BVH convention (scipy ``from_euler("ZXY", ..., degrees=True)``);
- a reference root: a chain of nodes above the body that each have one child with position channels of its own
  and either never move or hand the translation to that child (Bandai Namco's ``joint_Root`` above ``Hips``; the
  ``Armature``/``Reference`` nodes of Unity, MotionBuilder and Mixamo exports) is no joint: its motion, moving or
  not, is composed into the body's root rotation and translation, and ``metadata["bvh"]["reference_root"]``
  names the nodes dropped;
- the body root's position channels as the root translation; any other joint's position channels must be
  constant (bone lengths are fixed here) and become its offset, whatever its OFFSET line says;
- units: BVH does not state them. ``units="auto"`` picks metres, centimetres, millimetres or inches, whichever
  makes the rest pose's extent, joints and End Sites, closest to a person's 1.7 m (ratio on a log scale); what it
  picked and why is ``metadata["bvh"]["units"]`` and ``["units_reason"]``; pass ``units=`` to say it;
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
    names, parents, offsets, channels, ends = _flatten(joints)
    fps, frames = _frames(path, lines, motion_at, sum(len(c) for c in channels))
    rotations, positions, static = _convert(path, frames, names, channels, offsets)
    body = _reference_chain(parents, channels, static, positions)
    dropped = names[:body]
    offsets = _fixed_bones(path, names, channels, positions, body)
    root_rotation, translation = _compose_root(rotations, positions, body)
    rotations = rotations[:, body:].copy()
    rotations[:, 0] = root_rotation
    names, offsets, ends = names[body:], offsets[body:].copy(), ends[body:]
    parents = [p - body if p >= body else -1 for p in parents[body:]]
    offsets[0] = 0.0  # the root's place is its translation
    scale, units_info = _scale(path, units, offsets, parents, ends)
    offsets, translation = offsets * scale, translation * scale
    if up == "z":
        turn = _Z_UP_TO_Y_UP.as_quat()
        offsets, translation = _Z_UP_TO_Y_UP.apply(offsets), _Z_UP_TO_Y_UP.apply(translation)
        rotations = rot.quat_multiply(rot.quat_multiply(turn, rotations), rot.quat_conjugate(turn))
    fixed = tuple(not any(c.endswith("rotation") for c in cs) for cs in channels[body:])
    forward, lateral = body_axes(names, _rest(offsets, parents))
    skeleton = Skeleton(name=f"bvh/{path.stem}", joint_names=tuple(names), parents=np.array(parents),
                        offsets=offsets, fixed=fixed, forward=forward, lateral=lateral, ground_clearance=0.02)
    reference = {"reference_root": dropped,
                 "reference_root_moves": bool(body and not static[:body].all())} if body else {}
    try:
        return Motion(rotations=rot.unroll(rot.normalise(rotations), axis=0), translation=translation, fps=fps,
                      skeleton=skeleton, source=str(path), clip=path.stem, loop=False,
                      metadata={"bvh": {**units_info, **reference, "up": up}})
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


def _flatten(container) -> tuple[list[str], list[int], np.ndarray, list[list[str]], list[np.ndarray | None]]:
    """Names, parents, offsets (J, 3), channels and, for each joint without children, its End Site's offset."""
    names: list[str] = []
    parents: list[int] = []
    offsets: list[tuple[float, float, float]] = []
    channels: list[list[str]] = []
    ends: list[np.ndarray | None] = []
    stack = [(container.Root, -1)]
    while stack:  # depth first, so every parent precedes its children as in the file
        joint, parent = stack.pop()
        names.append(joint.Name)
        parents.append(parent)
        offsets.append((joint.Offset.x, joint.Offset.y, joint.Offset.z))
        channels.append(list(joint.Channels))
        # bvhio keeps an End Site on every joint (a default one where the file has none): a leaf's is the file's
        ends.append(None if joint.Children else np.array([joint.EndSite.x, joint.EndSite.y, joint.EndSite.z]))
        index = len(names) - 1
        stack.extend((child, index) for child in reversed(joint.Children))
    return names, parents, np.array(offsets, dtype=np.float64), channels, ends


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
    """Each joint's local rotation (T, J, 4) and local position (T, J, 3), its position channels where it has
    them and its OFFSET where not, and which joints' channels stay constant over the clip (J,)."""
    n_frames, n_joints = frames.shape[0], len(names)
    rotations = np.tile(rot.IDENTITY, (n_frames, n_joints, 1))
    positions = np.broadcast_to(offsets, (n_frames, n_joints, 3)).copy()
    static = np.ones(n_joints, dtype=bool)
    start = 0
    by_order: dict[str, list[tuple[int, list[int]]]] = {}
    for j, cs in enumerate(channels):  # one pass over the joints, none over frames
        unknown = [c for c in cs if not re.fullmatch(r"[XYZ](position|rotation)", c)]
        if unknown:
            raise MotionError(path, f"joint {names[j]!r}: unknown channel {unknown[0]!r}")
        cols = {c: start + k for k, c in enumerate(cs)}
        start += len(cs)
        static[j] = all(_spread(frames[:, c]) == 0.0 for c in cols.values())
        for k, axis in enumerate("XYZ"):
            if f"{axis}position" in cols:
                positions[:, j, k] = frames[:, cols[f"{axis}position"]]
        order = "".join(c[0] for c in cs if c.endswith("rotation"))
        if order:
            by_order.setdefault(order, []).append((j, [cols[f"{a}rotation"] for a in order]))
    for order, entries in by_order.items():  # usually one order for the whole file: one scipy call
        js = [j for j, _ in entries]
        angles = frames[:, [c for _, cols in entries for c in cols]].reshape(n_frames * len(js), len(order))
        quats = Rotation.from_euler(order, angles, degrees=True).as_quat()
        rotations[:, js] = quats.reshape(n_frames, len(js), 4)
    return rotations, positions, static


def _spread(values: np.ndarray) -> float:
    """How far ``values`` (T, ...) stray from their first frame; 0.0 within float text's rounding."""
    spread = float(np.abs(values - values[0]).max())
    return 0.0 if spread <= 1e-6 * max(1.0, float(np.abs(values).max())) else spread


def _reference_chain(parents: list[int], channels: list[list[str]], static: np.ndarray,
                     positions: np.ndarray) -> int:
    """Index of the body's root: the first joint below the chain of reference nodes that the file starts with.

    A node is a reference node (Bandai Namco's ``joint_Root``, the ``Armature``/``Reference`` node of Unity,
    MotionBuilder and Mixamo exports) when it has exactly one child joint, that child has position channels of its
    own, and either the node never moves or the child's position channels change: either way the body's root
    motion is the composition of the chain, and the node is no bone of the body's. A single-child root whose child
    has no position channels is a body joint, and stays.
    """
    body = 0
    while True:
        children = [j for j, p in enumerate(parents) if p == body]
        if len(children) != 1 or not any(c.endswith("position") for c in channels[children[0]]):
            return body
        child = children[0]
        if not (static[body] or _spread(positions[:, child]) > 0):
            return body
        body = child


def _compose_root(rotations: np.ndarray, positions: np.ndarray, body: int) -> tuple[np.ndarray, np.ndarray]:
    """World rotation (T, 4) and position (T, 3) of joint ``body`` at the end of the chain 0 -> 1 -> ... -> body
    (depth-first order puts a single-child chain at the first indices)."""
    world = Rotation.from_quat(rotations[:, 0])
    where = positions[:, 0].copy()
    for j in range(1, body + 1):  # the chain's length: one or two nodes
        where = where + world.apply(positions[:, j])
        world = world * Rotation.from_quat(rotations[:, j])
    return world.as_quat(), where


def _fixed_bones(path: Path, names: list[str], channels: list[list[str]], positions: np.ndarray,
                 body: int) -> np.ndarray:
    """The (J, 3) offsets below the body's root: position channels must equal one value over the clip."""
    offsets = positions[0].copy()
    for j in range(body + 1, len(names)):  # once per joint, vectorised over frames
        if any(c.endswith("position") for c in channels[j]):
            spread = _spread(positions[:, j])
            if spread > 0:
                raise MotionError(path, f"joint {names[j]!r}: position channels change over the clip (by up "
                                  f"to {spread:g} file units); jitterlab keeps bone lengths fixed")
    return offsets


def _rest(offsets: np.ndarray, parents: list[int]) -> np.ndarray:
    pos = np.zeros_like(offsets)
    for j in range(1, len(parents)):  # once per joint, at load time
        pos[j] = pos[parents[j]] + offsets[j]
    return pos


def _scale(path: Path, units: str | float, offsets: np.ndarray, parents: list[int],
           ends: list[np.ndarray | None]) -> tuple[float, dict]:
    """Metres per file unit, and what was chosen and why (for the motion's metadata)."""
    if isinstance(units, str) and units in UNITS:
        return UNITS[units], {"units": units, "units_reason": "given"}
    if isinstance(units, int | float) and not isinstance(units, bool) and math.isfinite(units) and units > 0:
        return float(units), {"units": float(units), "units_reason": "given (metres per file unit)"}
    if units != "auto":
        raise ValueError(f"units must be 'auto', one of {', '.join(UNITS)} or metres per unit, got {units!r}")
    rest = _rest(offsets, parents)
    tips = [rest[j] + e for j, e in enumerate(ends) if e is not None]
    points = np.concatenate([rest, np.array(tips).reshape(-1, 3)])
    height = float(np.ptp(points, axis=0).max())
    if height <= 0:
        raise MotionError(path, "every offset is zero, so the skeleton's size (and units) cannot be told")
    name = min(UNITS, key=lambda u: abs(math.log(height * UNITS[u] / _PERSON_M)))
    reason = (f"auto: the rest pose (joints and End Sites) spans {height:.4g} file units, {height * UNITS[name]:.3g}"
              f" m in {name}, the unit nearest a person's {_PERSON_M} m")
    return UNITS[name], {"units": name, "units_reason": reason}
