"""Acclaim skeleton files (``.asf``: the CMU Motion Capture Database's skeletons), read into plain data.

The format is the Acclaim Skeleton File Definition V1.10 (M. Schafer, Acclaim ATG, 1995): keywords start with a
colon; ``#`` starts a comment; commas and parentheses are whitespace. What is read:

- ``:units``: ``length`` (a length in the file divided by it is in the skeleton's local unit, inches: CMU writes
  0.45) and ``angle`` (``deg`` or ``rad``; degrees when the section is missing); ``mass`` is not needed;
- ``:root``: ``order`` (the root's channels in the AMC, e.g. ``TX TY TZ RX RY RZ``), ``axis`` (the Euler order
  of ``orientation``), ``position``, ``orientation``;
- ``:bonedata``: per ``begin``/``end`` block ``name``, ``direction`` (the bone's direction in the rest pose, world
  frame; only its direction counts, ``length`` gives its length), ``length``, ``axis ax ay az ORDER`` (the
  bone's local frame as Euler angles about the static axes in ORDER), ``dof`` (a subset of ``rx ry rz``, the
  order of the bone's values in the AMC); ``id``, ``limits``, ``bodymass``, ``cofmass`` are not needed;
- ``:hierarchy``: ``begin``, lines ``parent child child ...`` from ``root``, ``end``.

A bad file is one :class:`processing.errors.MotionError` naming the file and the line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from processing.errors import MotionError

__all__ = ["AsfBone", "AsfSkeleton", "read_asf", "read_lines"]

_MAX_BYTES = 16 * 1024 * 1024
_ROOT_CHANNELS = ("TX", "TY", "TZ", "RX", "RY", "RZ")
_ROTATION_DOFS = ("rx", "ry", "rz")


@dataclass
class AsfBone:
    """One bone: unit ``direction`` (3,), ``length`` and ``axis`` (3,) in file units and file angles."""

    name: str
    line: int
    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis_order: str = "XYZ"
    dof: tuple[str, ...] = ()
    seen: set[str] = field(default_factory=set)


@dataclass
class AsfSkeleton:
    """The parsed file: bones in file order, each bone's parent name ("root" for the root's children)."""

    path: Path
    length: float = 1.0
    degrees: bool = True
    root_order: tuple[str, ...] = _ROOT_CHANNELS
    root_axis: str = "XYZ"
    root_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    root_orientation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bones: dict[str, AsfBone] = field(default_factory=dict)
    parent: dict[str, str] = field(default_factory=dict)
    children: dict[str, list[str]] = field(default_factory=dict)


def read_lines(path: Path, what: str) -> list[list[str]]:
    """Each line's tokens, comments dropped, commas and parentheses as whitespace (line ``i`` is ``i + 1``)."""
    try:
        size = path.stat().st_size
        if size > _MAX_BYTES * (16 if what == "AMC" else 1):
            raise MotionError(path, f"file of {size} bytes is too large for an {what} file")
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MotionError(path, f"is not text (byte {exc.start})") from None
    except OSError as exc:
        raise MotionError(path, f"cannot be read ({exc.strerror})") from None
    return [re.sub(r"[,()]", " ", line.split("#", 1)[0]).split() for line in text.splitlines()]


def _numbers(path: Path, line: int, tokens: list[str], count: int, what: str) -> np.ndarray:
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError:
        values = np.array([])
    if values.shape != (count,) or not np.isfinite(values).all():
        raise MotionError(path, f"line {line}: {what} needs {count} finite number{'s' * (count > 1)}, got "
                          f"{' '.join(tokens) or 'nothing'}")
    return values


def _order(path: Path, line: int, token: str) -> str:
    order = token.upper()
    if sorted(order) != ["X", "Y", "Z"]:
        raise MotionError(path, f"line {line}: rotation order {token!r} is not an order of X, Y and Z")
    return order


def _units(skel: AsfSkeleton, line: int, tokens: list[str]) -> None:
    key = tokens[0].lower()
    if key == "length":
        value = float(_numbers(skel.path, line, tokens[1:], 1, ":units length")[0])
        if value <= 0:
            raise MotionError(skel.path, f"line {line}: :units length must be positive, got {value:g}")
        skel.length = value
    elif key == "angle":
        if len(tokens) != 2 or tokens[1].lower() not in ("deg", "rad"):
            raise MotionError(skel.path, f"line {line}: :units angle must be deg or rad")
        skel.degrees = tokens[1].lower() == "deg"


def _root(skel: AsfSkeleton, line: int, tokens: list[str]) -> None:
    key, rest = tokens[0].lower(), tokens[1:]
    if key == "order":
        order = tuple(t.upper() for t in rest)
        if not order or len(set(order)) != len(order) or not set(order) <= set(_ROOT_CHANNELS):
            raise MotionError(skel.path, f"line {line}: :root order takes distinct channels of "
                              f"{' '.join(_ROOT_CHANNELS)}, got {' '.join(rest) or 'nothing'}")
        skel.root_order = order
    elif key == "axis":
        skel.root_axis = _order(skel.path, line, rest[0] if len(rest) == 1 else "")
    elif key == "position":
        skel.root_position = _numbers(skel.path, line, rest, 3, ":root position")
    elif key == "orientation":
        skel.root_orientation = _numbers(skel.path, line, rest, 3, ":root orientation")


def _bone_line(skel: AsfSkeleton, bone: AsfBone, line: int, tokens: list[str]) -> None:
    key, rest = tokens[0].lower(), tokens[1:]
    if key in bone.seen and key in ("name", "direction", "length", "axis", "dof"):
        raise MotionError(skel.path, f"line {line}: bone {bone.name!r} has a second {key!r}")
    bone.seen.add(key)
    if key == "name":
        if len(rest) != 1:
            raise MotionError(skel.path, f"line {line}: a bone's name is one word")
        bone.name = rest[0]
    elif key == "direction":
        bone.direction = _numbers(skel.path, line, rest, 3, "direction")
    elif key == "length":
        bone.length = float(_numbers(skel.path, line, rest, 1, "length")[0])
        if bone.length < 0:
            raise MotionError(skel.path, f"line {line}: a bone's length must not be negative")
    elif key == "axis":
        if len(rest) != 4:
            raise MotionError(skel.path, f"line {line}: axis needs three angles and an order, e.g. 0 0 0 XYZ")
        bone.axis, bone.axis_order = _numbers(skel.path, line, rest[:3], 3, "axis"), _order(skel.path, line, rest[3])
    elif key == "dof":
        dof = tuple(t.lower() for t in rest)
        odd = [d for d in dof if d not in _ROTATION_DOFS]
        if odd or len(set(dof)) != len(dof):
            raise MotionError(skel.path, f"line {line}: dof {' '.join(rest)!r}: jitterlab reads rotations rx ry rz, "
                              "each once (bone lengths and places are fixed here)")
        bone.dof = dof


def _finish_bone(skel: AsfSkeleton, bone: AsfBone) -> None:
    missing = [k for k in ("name", "direction", "length") if k not in bone.seen]
    if missing:
        raise MotionError(skel.path, f"line {bone.line}: bone block lacks {', '.join(missing)}")
    norm = float(np.linalg.norm(bone.direction))
    if norm == 0 and bone.length > 0:
        raise MotionError(skel.path, f"line {bone.line}: bone {bone.name!r} has a length but a zero direction")
    if bone.name == "root" or bone.name in skel.bones:
        raise MotionError(skel.path, f"line {bone.line}: a second bone named {bone.name!r}")
    bone.direction = bone.direction / norm if norm > 0 else bone.direction
    skel.bones[bone.name] = bone


def _hierarchy(skel: AsfSkeleton, line: int, tokens: list[str]) -> None:
    parent, kids = tokens[0], tokens[1:]
    if parent != "root" and parent not in skel.bones:
        raise MotionError(skel.path, f"line {line}: hierarchy names {parent!r}, which is no bone of :bonedata")
    for kid in kids:
        if kid not in skel.bones:
            raise MotionError(skel.path, f"line {line}: hierarchy names {kid!r}, which is no bone of :bonedata")
        if kid in skel.parent:
            raise MotionError(skel.path, f"line {line}: bone {kid!r} has a second parent")
        skel.parent[kid] = parent
        skel.children.setdefault(parent, []).append(kid)


def read_asf(path: str | Path) -> AsfSkeleton:
    """Parse an ASF file; every bone must hang from ``root`` through ``:hierarchy``."""
    path = Path(path)
    lines = read_lines(path, "ASF")
    skel = AsfSkeleton(path=path)
    section, bone, block = "", None, False
    for i, tokens in enumerate(lines, start=1):  # a few hundred lines
        if not tokens:
            continue
        if tokens[0].startswith(":"):
            if bone is not None:
                raise MotionError(path, f"line {i}: {tokens[0]} inside a bone's begin/end block")
            section, block = tokens[0].lower(), False
            continue
        if section == ":units":
            _units(skel, i, tokens)
        elif section == ":root":
            _root(skel, i, tokens)
        elif section == ":bonedata":
            if tokens[0].lower() == "begin" and bone is None:
                bone = AsfBone(name="", line=i)
            elif tokens[0].lower() == "end" and bone is not None:
                _finish_bone(skel, bone)
                bone = None
            elif bone is None:
                raise MotionError(path, f"line {i}: {tokens[0]!r} outside a bone's begin/end block")
            else:
                _bone_line(skel, bone, i, tokens)
        elif section == ":hierarchy":
            if tokens[0].lower() in ("begin", "end"):
                block = tokens[0].lower() == "begin"
            elif block:
                _hierarchy(skel, i, tokens)
    if bone is not None:
        raise MotionError(path, f"line {bone.line}: bone block without 'end'")
    _check_tree(skel, len(lines))
    return skel


def _check_tree(skel: AsfSkeleton, n_lines: int) -> None:
    if not skel.bones:
        raise MotionError(skel.path, f"line {n_lines}: no :bonedata bones (is this an ASF file?)")
    reached, stack = set(), ["root"]
    while stack:  # walks the tree once; a cycle cannot be reached from root, so it shows as unreached bones
        name = stack.pop()
        reached.add(name)
        stack.extend(skel.children.get(name, []))
    lost = [b for b in skel.bones if b not in reached]
    if lost:
        raise MotionError(skel.path, f"line {skel.bones[lost[0]].line}: bone {lost[0]!r} does not hang from root "
                          "in :hierarchy")
