"""Acclaim ASF/AMC (the CMU Motion Capture Database's format): positions against a forward kinematics written here
from the format's documentation (Acclaim Skeleton File Definition V1.10; the convention as the CMU/Wisconsin
notes give it: C the bone's axis rotation, M its dof rotation, world rotation L = L_parent C M C^-1, a bone starts
where its parent ends and ends at start + L length direction), with hand-built matrices, one bone and one frame
at a time; hand-worked rotations; finding the .asf; units; bad files as one line naming file and line."""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

import processing
from processing.errors import MotionError

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data" / "amc"
ASF, AMC = DATA / "07.asf", DATA / "07_01.amc"
sys.path.insert(0, str(DATA))
from make_amc import BONES  # noqa: E402  (the table the test files were written from)

INCH = 0.0254


def _axis_matrix(axis: str, degrees: float) -> np.ndarray:
    """Right-handed rotation about x, y or z by an angle in degrees (column vectors)."""
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def _static_euler(order: str, angles: list[float]) -> np.ndarray:
    """Rotations about the fixed axes, the first of ``order`` first: R = R_last ... R_first."""
    out = np.eye(3)
    for axis, angle in zip(order.lower(), angles, strict=True):
        out = _axis_matrix(axis, angle) @ out
    return out


def _read_amc(path: Path) -> list[dict[str, list[float]]]:
    frames: list[dict[str, list[float]]] = []
    for line in path.read_text().splitlines():
        tokens = line.split()
        if not tokens or tokens[0].startswith((":", "#")):
            continue
        if len(tokens) == 1:
            frames.append({})
        else:
            frames[-1][tokens[0]] = [float(v) for v in tokens[1:]]
    return frames


def reference_points(frames: list[dict[str, list[float]]], bones=BONES, length_unit: float = 0.45,
                     root_order: str = "TX TY TZ RX RY RZ") -> list[dict[str, np.ndarray]]:
    """Per frame, each bone's start (``name``) and end (``name_end``) in metres, and the root's place."""
    scale = INCH / length_unit
    order = root_order.split()
    out = []
    for frame in frames:
        root = dict(zip(order, frame["root"], strict=True))
        start = {"root": np.array([root["TX"], root["TY"], root["TZ"]]) * scale}
        world = {"root": _static_euler("".join(c[1] for c in order if c[0] == "R"),
                                       [root[c] for c in order if c[0] == "R"])}
        points = {"root": start["root"]}
        for name, parent, direction, length, axis, dof in bones:  # parents come first in the table
            c = _static_euler("XYZ", list(axis))
            names = dof.split()
            m = _static_euler("".join(d[1] for d in names), frame[name]) if names else np.eye(3)
            world[name] = world[parent] @ c @ m @ c.T
            begin = start[parent] if parent == "root" else points[f"{parent}_end"]
            d = np.round(np.array(direction) / np.linalg.norm(direction), 6)  # as the .asf writes it
            d = d / np.linalg.norm(d)  # the format gives the length apart: the direction's norm is no length
            points[name] = begin
            points[f"{name}_end"] = begin + world[name] @ (d * length * scale)
            start[name] = begin
        out.append(points)
    return out


def test_positions_match_the_documented_kinematics():
    m = processing.load(AMC)
    assert m.fps == 120.0 and m.n_frames == 120
    names = m.skeleton.joint_names
    assert names[0] == "root" and set(b[0] for b in BONES) <= set(names)
    ours = m.positions()
    ref = reference_points(_read_amc(AMC))
    for t in range(0, m.n_frames, 11):
        expected = np.array([ref[t][n] for n in names])
        np.testing.assert_allclose(ours[t], expected, atol=1e-9)
    # every bone's end, also of bones with children: where its children start
    for name, parent, *_ in BONES:
        if parent != "root":
            np.testing.assert_allclose(ours[:, names.index(name)],
                                       [r[f"{parent}_end"] for r in ref], atol=1e-9)


def test_one_bone_worked_by_hand(tmp_path):
    # a bone along +x, 0.45 file units = 1 inch; its axis turns its frame 90 degrees about z, so its local x
    # is world y; rx 90 is then a turn of 90 degrees about world y, which takes +x to -z
    asf = """:version 1.10
:units
  length 0.45
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    name arm
    direction 1 0 0
    length 0.45
    axis 0 0 90 XYZ
    dof rx
  end
:hierarchy
  begin
    root arm
  end
"""
    (tmp_path / "arm.asf").write_text(asf)
    (tmp_path / "arm_1.amc").write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 45 0 0 0 0\narm 90\n")
    m = processing.load(tmp_path / "arm_1.amc")
    assert m.skeleton.joint_names == ("root", "arm", "arm_end")
    # the root 45 file units = 100 inches up; the bone's end one inch along -z from its start
    np.testing.assert_allclose(m.positions()[0], [[0, 100 * INCH, 0], [0, 100 * INCH, 0], [0, 100 * INCH, -INCH]],
                               atol=1e-12)


def test_radians_and_the_roots_channel_order_give_the_same_motion(tmp_path):
    # the same motion written in radians (the bones' axis angles too), the root's channels in another order
    # (its rotations still x, y, z)
    asf = ASF.read_text().replace("angle deg", "angle rad").replace("order TX TY TZ RX RY RZ",
                                                                     "order TY RX RY TX RZ TZ")
    asf = "\n".join("     axis " + " ".join(repr(math.radians(float(v))) for v in line.split()[1:4]) + " XYZ"
                    if line.split()[:1] == ["axis"] and len(line.split()) == 5 else line
                    for line in asf.splitlines()) + "\n"
    (tmp_path / "07.asf").write_text(asf)
    lines = []
    for line in AMC.read_text().replace(":DEGREES", ":RADIANS").splitlines():
        tokens = line.split()
        if tokens and tokens[0] == "root":
            tx, ty, tz, rx, ry, rz = (float(v) for v in tokens[1:])
            line = "root " + " ".join(repr(v) for v in (ty, math.radians(rx), math.radians(ry), tx,
                                                         math.radians(rz), tz))
        elif len(tokens) > 1 and not tokens[0].startswith(("#", ":")):
            line = tokens[0] + " " + " ".join(repr(math.radians(float(v))) for v in tokens[1:])
        lines.append(line)
    (tmp_path / "07_01.amc").write_text("\n".join(lines) + "\n")
    m = processing.load(tmp_path / "07_01.amc")
    assert m.metadata["amc"]["angle"] == "rad"
    np.testing.assert_allclose(m.positions(), processing.load(AMC).positions(), atol=1e-9)


def test_the_roots_rotation_follows_its_order(tmp_path):
    # the file's root values read as TX TY TZ RZ RX RY: z first, then x, then y about the static axes
    (tmp_path / "07.asf").write_text(ASF.read_text().replace("order TX TY TZ RX RY RZ", "order TX TY TZ RZ RX RY"))
    shutil.copy(AMC, tmp_path / "07_01.amc")
    m = processing.load(tmp_path / "07_01.amc")
    ref = reference_points(_read_amc(AMC), root_order="TX TY TZ RZ RX RY")
    names = m.skeleton.joint_names
    np.testing.assert_allclose(m.positions()[::13], [[r[n] for n in names] for r in ref[::13]], atol=1e-9)
    assert np.abs(m.positions() - processing.load(AMC).positions()).max() > 0.01


def test_the_skeleton_file_is_found_beside_or_given(tmp_path):
    folder = tmp_path / "subject"
    folder.mkdir()
    shutil.copy(AMC, folder / "07_01.amc")
    with pytest.raises(MotionError, match=r"07_01\.amc: no skeleton file: 07\.asf is not beside it and the folder "
                                          r"holds 0 \.asf files; pass asf=PATH"):
        processing.load(folder / "07_01.amc")
    shutil.copy(ASF, folder / "other.asf")  # the only one in the folder
    assert processing.load(folder / "07_01.amc").metadata["amc"]["asf"] == str(folder / "other.asf")
    shutil.copy(ASF, folder / "second.asf")
    with pytest.raises(MotionError, match=r"holds 2 \.asf files \(other\.asf, second\.asf\)"):
        processing.load(folder / "07_01.amc")
    shutil.copy(ASF, folder / "07.asf")  # the subject's own wins
    assert processing.load(folder / "07_01.amc").metadata["amc"]["asf"] == str(folder / "07.asf")
    given = processing.load(folder / "07_01.amc", asf=folder / "second.asf", fps=60)
    assert given.metadata["amc"]["asf"] == str(folder / "second.asf") and given.fps == 60.0
    with pytest.raises(MotionError, match=r"an ASF file holds a skeleton, not motion"):
        processing.load(folder / "07.asf")


def test_units_follow_the_asf(tmp_path):
    (tmp_path / "07.asf").write_text(ASF.read_text().replace("length 0.45", "length 1.0"))
    shutil.copy(AMC, tmp_path / "07_01.amc")
    inches = processing.load(tmp_path / "07_01.amc")
    cmu = processing.load(AMC)
    np.testing.assert_allclose(inches.translation, cmu.translation * 0.45, atol=1e-12)
    np.testing.assert_allclose(inches.skeleton.offsets, cmu.skeleton.offsets * 0.45, atol=1e-12)
    femur = BONES[1][3] * INCH / 0.45  # lfemur's length in metres
    assert np.linalg.norm(cmu.skeleton.offsets[cmu.skeleton.index("ltibia")]) == pytest.approx(femur)
    metres = processing.load(AMC, units=0.01)
    np.testing.assert_allclose(metres.translation, cmu.translation * 0.01 / (INCH / 0.45), atol=1e-12)


def _bad_cases() -> dict[str, tuple[str, str, str]]:
    asf, amc = ASF.read_text(), AMC.read_text()
    amc_lines = amc.splitlines()
    femur_at = next(i for i, line in enumerate(amc_lines) if line.startswith("lfemur"))
    dropped = "\n".join(amc_lines[:femur_at] + amc_lines[femur_at + 1:]) + "\n"
    short = amc.replace(amc_lines[femur_at], amc_lines[femur_at].rsplit(" ", 1)[0], 1)
    nan = amc.replace(amc_lines[femur_at], "lfemur nan 0 0", 1)
    word = amc.replace(amc_lines[femur_at], "lfemur x 0 0", 1)
    asf_lines = asf.splitlines()
    dir_at = next(i for i, line in enumerate(asf_lines) if "direction" in line) + 1
    return {
        "missing bone line": ("amc", dropped, rf"line {femur_at - 1}: frame 1 has no line for 'lfemur'"),
        "too few values": ("amc", short, rf"line {femur_at + 1}: 'lfemur' has 2 values, its dof in 07.asf 3"),
        "NaN": ("amc", nan, rf"line {femur_at + 1}: NaN or infinite value"),
        "not a number": ("amc", word, rf"line {femur_at + 1}: a value that is not a number"),
        "unknown bone": ("amc", amc.replace("lfemur", "lfemurx", 1), rf"line {femur_at + 1}: 'lfemurx' is no bone"),
        "no frames": ("amc", ":FULLY-SPECIFIED\n:DEGREES\n", r"line 2: no frames"),
        "frame numbers": ("amc", amc.replace("\n2\n", "\n3\n", 1), r"line \d+: frame 3 follows frame 1"),
        "radians said, degrees meant": ("amc", amc.replace(":DEGREES", ":RADIANS"),
                                        r"line 3: :RADIANS but 07.asf says :units angle deg"),
        "direction of two numbers": ("asf", asf.replace(asf_lines[dir_at - 1], "     direction 0.1 0.2", 1),
                                     rf"07\.asf: line {dir_at}: direction needs 3 finite numbers"),
        "bad axis order": ("asf", asf.replace("axis 0 0 20  XYZ", "axis 0 0 20  XYY", 1),
                           r"07\.asf: line \d+: rotation order 'XYY'"),
        "translation dof": ("asf", asf.replace("dof rx ry rz", "dof rx ry tz", 1),
                            r"07\.asf: line \d+: dof 'rx ry tz': jitterlab reads rotations"),
        "orphan bone": ("asf", asf.replace("    root lhipjoint rhipjoint lowerback", "    root lhipjoint lowerback"),
                        r"07\.asf: line \d+: bone 'rhipjoint' does not hang from root"),
        "unknown parent": ("asf", asf.replace("    lfemur ltibia", "    lfemurx ltibia"),
                           r"07\.asf: line \d+: hierarchy names 'lfemurx'"),
        "zero length unit": ("asf", asf.replace("length 0.45", "length 0"),
                             r"07\.asf: line 6: :units length must be positive"),
    }


@pytest.mark.parametrize("case", list(_bad_cases()))
def test_a_bad_file_is_one_line_naming_the_file_and_the_line(tmp_path, case):
    which, text, message = _bad_cases()[case]
    shutil.copy(ASF, tmp_path / "07.asf")
    shutil.copy(AMC, tmp_path / "07_01.amc")
    (tmp_path / ("07.asf" if which == "asf" else "07_01.amc")).write_text(text)
    with pytest.raises(MotionError, match=message) as info:
        processing.load(tmp_path / "07_01.amc")
    assert "\n" not in str(info.value) and str(tmp_path) in str(info.value)
