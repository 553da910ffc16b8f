"""Acclaim motion files (``.amc``, the CMU Motion Capture Database) on the skeleton of their ``.asf``.

An AMC file holds, after optional ``:FULLY-SPECIFIED`` / ``:DEGREES`` / ``:RADIANS`` lines, frames: a line with the
frame number, then one line per bone, ``name v1 v2 ...``, with the bone's ``dof`` values in the ASF's order (the
root's in its ``:root order``). Its skeleton is the ``.asf`` beside it: the subject's (``01_01.amc`` -> ``01.asf``)
or the only one in the folder, or the one passed as ``asf=``.

Forward kinematics, the Acclaim convention: a bone's local frame C is the rotation of its ``axis`` angles (about
the static axes, in the axis's order); its motion M is the rotation of its dof values (about C's axes, the static
axes in dof order); its world rotation is ``L = L_parent C M C^-1``; it starts where its parent ends and ends at
``start + L (length direction)``. The root is taken as a bone whose ``axis`` is its ``orientation`` (in
``:root axis`` order); its translation is its AMC position (the ASF's ``position`` where the AMC gives none).

As a :class:`Motion`: one joint per bone, at the bone's start, whose local rotation is ``C M C^-1`` and whose
offset is its parent's ``length direction``; a leaf bone's end is one more joint, ``<bone>_end``, without
rotation of its own. Lengths: a file length over ``:units length`` is in inches (CMU: 0.45), so metres per file
unit are ``0.0254 / length``; angles in ``:units angle``; 120 frames a second (CMU's rate) unless ``fps=``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from processing import rotations as rot
from processing.datasets.asf import AsfSkeleton, read_asf, read_lines
from processing.errors import MotionError
from processing.motion import Motion
from processing.skeletons import Skeleton, body_axes

__all__ = ["CMU_FPS", "INCH", "find_asf", "load_amc"]

CMU_FPS = 120.0  # mocap.cs.cmu.edu: "captured at 120 Hz"
INCH = 0.0254  # metres


def find_asf(amc: Path) -> Path:
    """The skeleton file of ``amc``: ``<subject>.asf`` beside it (the part of its name before ``_``), or the only
    ``.asf`` in its folder."""
    subject = amc.parent / f"{amc.stem.split('_')[0]}.asf"
    if subject.is_file():
        return subject
    found = sorted(p for p in amc.parent.iterdir() if p.suffix.lower() == ".asf" and p.is_file())
    if len(found) == 1:
        return found[0]
    listed = ", ".join(p.name for p in found[:4]) + (", ..." if len(found) > 4 else "")
    raise MotionError(amc, f"no skeleton file: {subject.name} is not beside it and the folder holds "
                      f"{len(found)} .asf files{f' ({listed})' if found else ''}; pass asf=PATH")


def load_amc(path: str | Path, asf: str | Path | None = None, fps: float = CMU_FPS,
             units: str | float = "asf") -> Motion:
    """Read an AMC file into a :class:`Motion` on its ASF skeleton.

    Parameters
    ----------
    path : str or Path
    asf : str or Path, optional
        The skeleton file; by default found beside ``path`` (:func:`find_asf`).
    fps : float
        Frames per second (AMC files do not say; CMU captured at 120).
    units : "asf" or float
        ``"asf"``: metres per file unit from the ASF's ``:units length`` (``0.0254 / length``); or a number of
        metres per file unit.

    Returns
    -------
    Motion
        Rotations (T, J, 4), translation (T, 3) metres y-up, ``metadata["amc"]`` saying which ASF, units and
        angles were used.
    """
    path = Path(path)
    if not (isinstance(fps, int | float) and not isinstance(fps, bool) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    scale = _scale(units)
    asf_path = Path(asf) if asf is not None else find_asf(path)
    if not asf_path.is_file():
        raise MotionError(path, f"skeleton file {asf_path} does not exist")
    try:
        skel = read_asf(asf_path)
    except MotionError as exc:  # named from the motion the user loaded, then the skeleton file and its line
        raise MotionError(path, f"skeleton file {exc}") from None
    scale = INCH / skel.length if scale is None else scale
    order = _joints(skel)
    values = _frames(path, skel, order)
    rotations, translation = _pose(skel, order, values)
    skeleton = _skeleton(skel, order, scale, path)
    meta = {"asf": str(asf_path), "metres_per_unit": scale, "angle": "deg" if skel.degrees else "rad",
            "units_reason": "given" if units != "asf" else f"ASF :units length {skel.length:g}: file length / "
            f"{skel.length:g} is inches", "fps": float(fps)}
    try:
        return Motion(rotations=rot.unroll(rot.normalise(rotations), axis=0), translation=translation * scale,
                      fps=fps, skeleton=skeleton, source=str(path), clip=path.stem, loop=False,
                      metadata={"amc": meta})
    except ValueError as exc:
        raise MotionError(path, str(exc)) from None


def _scale(units: str | float) -> float | None:
    if units == "asf":
        return None
    if isinstance(units, int | float) and not isinstance(units, bool) and math.isfinite(units) and units > 0:
        return float(units)
    raise ValueError(f"units must be 'asf' or metres per file unit, got {units!r}")


def _joints(skel: AsfSkeleton) -> list[tuple[str, str | None]]:
    """(bone, parent joint) in depth-first order from the root; ``("<bone>_end", bone)`` after each leaf bone
    that has a length."""
    out: list[tuple[str, str | None]] = []
    stack: list[tuple[str, str | None]] = [("root", None)]
    while stack:  # once per bone
        name, parent = stack.pop()
        out.append((name, parent))
        kids = skel.children.get(name, [])
        if not kids and name != "root" and skel.bones[name].length > 0:
            out.append((f"{name}_end", name))
        stack.extend((k, name) for k in reversed(kids))
    return out


def _channels(skel: AsfSkeleton, name: str) -> tuple[str, ...]:
    return tuple(c.lower() for c in skel.root_order) if name == "root" else skel.bones[name].dof


def _frames(path: Path, skel: AsfSkeleton, order: list[tuple[str, str | None]]) -> dict[str, np.ndarray]:
    """Each bone's AMC values (T, its dof count), every bone with dof present once in every frame."""
    lines = read_lines(path, "AMC")
    wanted = {n: len(_channels(skel, n)) for n, _ in order if n == "root" or n in skel.bones}
    wanted = {n: k for n, k in wanted.items() if k}
    rows: dict[str, list[list[str]]] = {n: [] for n in wanted}
    frame_line, number, n_frames = 0, None, 0
    for i, tokens in enumerate(lines, start=1):  # the text itself: one pass over its lines
        if not tokens:
            continue
        if tokens[0].startswith(":"):
            _header(path, skel, i, tokens[0], started=number is not None)
            continue
        if len(tokens) == 1 and re.fullmatch(r"-?[0-9]{1,18}", tokens[0]):
            _close_frame(path, rows, n_frames, frame_line)
            if number is not None and int(tokens[0]) != number + 1:
                raise MotionError(path, f"line {i}: frame {tokens[0]} follows frame {number}")
            number, frame_line, n_frames = int(tokens[0]), i, n_frames + 1
            continue
        if number is None:
            raise MotionError(path, f"line {i}: {tokens[0]!r} before the first frame number")
        name = tokens[0]
        if name not in wanted:
            known = "is no bone of" if name not in skel.bones and name != "root" else "has no dof in"
            raise MotionError(path, f"line {i}: {name!r} {known} {skel.path.name}")
        if len(rows[name]) == n_frames:
            raise MotionError(path, f"line {i}: a second line for {name!r} in frame {number}")
        if len(tokens) - 1 != wanted[name]:
            raise MotionError(path, f"line {i}: {name!r} has {len(tokens) - 1} values, its dof in "
                              f"{skel.path.name} {wanted[name]}")
        rows[name].append(tokens[1:])
    if n_frames == 0:
        raise MotionError(path, f"line {len(lines)}: no frames (a frame starts with its number on a line)")
    _close_frame(path, rows, n_frames, frame_line)
    return {n: _values(path, r, lines) for n, r in rows.items()}


def _header(path: Path, skel: AsfSkeleton, line: int, word: str, started: bool) -> None:
    if started:
        raise MotionError(path, f"line {line}: {word} after the first frame")
    said = {":DEGREES": True, ":RADIANS": False}.get(word.upper())
    if said is not None and said != skel.degrees:
        raise MotionError(path, f"line {line}: {word} but {skel.path.name} says :units angle "
                          f"{'deg' if skel.degrees else 'rad'}")


def _close_frame(path: Path, rows: dict[str, list[list[str]]], n_frames: int, frame_line: int) -> None:
    short = next((n for n, r in rows.items() if len(r) != n_frames), None)
    if n_frames and short is not None:
        raise MotionError(path, f"line {frame_line}: frame {n_frames} has no line for {short!r}")


def _values(path: Path, rows: list[list[str]], lines: list[list[str]]) -> np.ndarray:
    try:
        values = np.array(rows, dtype=np.float64)
    except ValueError:
        bad = next(r for r in rows if not _numeric(r))
        line = next(i for i, t in enumerate(lines, start=1) if t[1:] == bad)
        raise MotionError(path, f"line {line}: a value that is not a number") from None
    if not np.isfinite(values).all():
        bad = rows[int(np.argmin(np.isfinite(values).all(axis=1)))]
        line = next(i for i, t in enumerate(lines, start=1) if t[1:] == bad)
        raise MotionError(path, f"line {line}: NaN or infinite value")
    return values


def _numeric(tokens: list[str]) -> bool:
    try:
        np.array(tokens, dtype=np.float64)
    except ValueError:
        return False
    return True


def _euler(order: str, angles: np.ndarray, degrees: bool) -> Rotation:
    """Rotation about the static axes in ``order`` (``"XYZ"``: about x first), angles (..., len(order))."""
    return Rotation.from_euler(order.lower(), angles, degrees=degrees)


def _pose(skel: AsfSkeleton, order: list[tuple[str, str | None]],
          values: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations (T, J, 4) ``C M C^-1`` and the root's translation (T, 3) in file units."""
    n_frames = next(iter(values.values())).shape[0] if values else 1
    rotations = np.tile(rot.IDENTITY, (n_frames, len(order), 1))
    translation = np.tile(skel.root_position, (n_frames, 1))
    for j, (name, _) in enumerate(order):  # once per joint, vectorised over frames
        channels = _channels(skel, name) if name == "root" or name in skel.bones else ()
        if not channels:
            continue
        v = values[name]
        for k, axis in enumerate("xyz"):
            if f"t{axis}" in channels:
                translation[:, k] = v[:, channels.index(f"t{axis}")]
        turns = [c for c in channels if c.startswith("r")]
        if not turns:
            continue
        if name == "root":
            axis = _euler(skel.root_axis, skel.root_orientation, skel.degrees)
        else:
            axis = _euler(skel.bones[name].axis_order, skel.bones[name].axis, skel.degrees)
        motion = _euler("".join(c[1] for c in turns), v[:, [channels.index(c) for c in turns]], skel.degrees)
        rotations[:, j] = (axis * motion * axis.inv()).as_quat()
    return rotations, translation


def _skeleton(skel: AsfSkeleton, order: list[tuple[str, str | None]], scale: float, path: Path) -> Skeleton:
    names = [n for n, _ in order]
    index = {n: j for j, n in enumerate(names)}
    parents = np.array([-1 if p is None else index[p] for _, p in order])

    def vector(bone: str) -> np.ndarray:
        b = skel.bones.get(bone)
        return np.zeros(3) if b is None else b.direction * b.length * scale

    offsets = np.array([np.zeros(3) if p is None else vector(p) for _, p in order])
    fixed = tuple(n.endswith("_end") and n not in skel.bones or (n != "root" and n in skel.bones
                  and not skel.bones[n].dof) for n in names)
    rest = np.zeros_like(offsets)
    for j in range(1, len(names)):  # once per joint, at load time
        rest[j] = rest[parents[j]] + offsets[j]
    forward, lateral = body_axes(names, rest)
    return Skeleton(name=f"asf/{skel.path.stem}", joint_names=tuple(names), parents=parents, offsets=offsets,
                    fixed=fixed, forward=forward, lateral=lateral, ground_clearance=0.02)
