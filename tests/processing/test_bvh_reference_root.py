"""BVH files in the layout of the Bandai Namco Research Motion Dataset (and of Unity, MotionBuilder and Mixamo
exports): a reference node ``joint_Root`` above ``Hips``, 6 channels on every joint, the body's translation on
``Hips``. The files are written here from ``walk.bvh``; positions are checked against walk.bvh's own (which
test_bvh.py checks against bvhio) and against bvhio's forward kinematics of the new file itself."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import processing
from processing.errors import MotionError

with warnings.catch_warnings():  # PyGLM's notice about its own import name
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    import bvhio

REPO = Path(__file__).resolve().parents[2]
WALK = REPO / "tests" / "data" / "bvh" / "walk.bvh"
SIX = "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"


def bandai_layout(root_frames: np.ndarray | None = None, hips_offset: str = "0.8470 93.9840 -452.2250") -> str:
    """walk.bvh under a reference root ``joint_Root``, every joint with 6 channels (its offset repeated in the
    position channels below Hips), Hips' OFFSET unlike its position channels as in the dataset's files.

    ``root_frames`` (T, 6): joint_Root's channel values per frame (x, y, z cm; z, y, x degrees); zeros if None.
    """
    lines = WALK.read_text().splitlines()
    motion_at = lines.index("MOTION")
    head = lines[:motion_at]
    assert head[1] == "ROOT Hips" and head[3].strip() == "OFFSET 0.0000 95.0000 0.0000"
    body = ["JOINT Hips", head[2], f"  OFFSET {hips_offset}", *head[4:]]
    hierarchy = ["HIERARCHY", "ROOT joint_Root", "{", "  OFFSET 0 0 0", f"  {SIX}", *body, "}"]
    hierarchy = [h.replace("CHANNELS 3 Zrotation Yrotation Xrotation", SIX) for h in hierarchy]
    walk = processing.load(WALK, units="m")
    offsets = walk.skeleton.offsets
    frames = [line.split() for line in lines[motion_at + 3:]]
    root_frames = np.zeros((len(frames), 6)) if root_frames is None else root_frames
    rows = []
    for t, v in enumerate(frames):
        out = [f"{x:.6f}" for x in root_frames[t]] + v[:6]
        for j in range(1, walk.n_joints):
            out += [f"{x:.4f}" for x in offsets[j]] + v[6 + 3 * (j - 1): 9 + 3 * (j - 1)]
        rows.append(" ".join(out))
    return "\n".join([*hierarchy, *lines[motion_at:motion_at + 3], *rows]) + "\n"


def _write(tmp_path: Path, text: str, name: str = "clip.bvh") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def bvhio_positions(path: Path, names: tuple[str, ...], n_frames: int) -> np.ndarray:
    """(T, J, 3) world positions of the joints ``names`` by bvhio's own kinematics, centimetres to metres."""
    root = bvhio.readAsHierarchy(str(path))
    by_name = {j.Name: j for j, _, _ in root.layout()}
    out = []
    for frame in range(n_frames):
        root.loadPose(frame)
        out.append([list(by_name[n].PositionWorld) for n in names])
    return np.array(out) * 0.01


def test_a_static_reference_root_is_dropped_and_hips_carries_the_motion(tmp_path):
    path = _write(tmp_path, bandai_layout())
    m = processing.load(path)
    walk = processing.load(WALK)
    assert m.skeleton.joint_names == walk.skeleton.joint_names  # joint_Root is no joint of the body
    assert m.skeleton.parents[0] == -1 and m.n_frames == walk.n_frames
    # Hips' position channels, not its OFFSET (-452 cm along z), place the body
    np.testing.assert_allclose(m.translation, walk.translation, atol=1e-9)
    np.testing.assert_allclose(m.positions(), walk.positions(), atol=1e-9)
    np.testing.assert_allclose(m.positions(), bvhio_positions(path, m.skeleton.joint_names, m.n_frames), atol=5e-6)
    bvh = m.metadata["bvh"]
    assert bvh["reference_root"] == ["joint_Root"] and bvh["reference_root_moves"] is False
    assert bvh["units"] == "cm" and "End Sites" in bvh["units_reason"]
    again = processing.load(m.save(tmp_path / "native.npz"))  # the native file keeps what the reader said
    assert again.metadata == m.metadata and np.array_equal(again.rotations, m.rotations)


def test_a_moving_reference_root_is_composed_into_the_root_motion(tmp_path):
    t = np.arange(61) / 30.0
    root = np.zeros((61, 6))
    root[:, 0], root[:, 2] = 50 * t, -20 * t  # cm
    root[:, 4] = 40 * np.sin(2 * t)  # Yrotation, degrees: the whole body turns about the vertical
    root[:, 5] = 5 * t  # Xrotation
    path = _write(tmp_path, bandai_layout(root), "moving.bvh")
    m = processing.load(path)
    assert m.metadata["bvh"]["reference_root_moves"] is True
    ours = m.positions()
    np.testing.assert_allclose(ours, bvhio_positions(path, m.skeleton.joint_names, m.n_frames), atol=5e-6)
    # and it really moved: not the static file's motion
    assert np.abs(ours - processing.load(WALK).positions()).max() > 0.3


def test_animated_position_channels_below_hips_are_the_clear_error(tmp_path):
    text = bandai_layout()
    lines = text.splitlines()
    motion_at = lines.index("MOTION")
    row = lines[motion_at + 10].split()
    spine = 12  # joint_Root 0:6, Hips 6:12, Spine's Xposition at 12
    row[spine] = f"{float(row[spine]) + 3:.4f}"
    lines[motion_at + 10] = " ".join(row)
    with pytest.raises(MotionError, match=r"joint 'Spine': position channels change over the clip \(by up to 3"):
        processing.load(_write(tmp_path, "\n".join(lines) + "\n", "stretch.bvh"))


def test_a_single_child_root_without_position_channels_below_stays_a_joint(tmp_path):
    # Root -> A -> B, one frame: every node is static, but A has no translation of its own to take over
    text = """HIERARCHY
ROOT Root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT A
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.04
0 0 0 0 0 90 0 0 0
"""
    m = processing.load(_write(tmp_path, text, "chain.bvh"), units="m")
    assert m.skeleton.joint_names == ("Root", "A") and "reference_root" not in m.metadata["bvh"]


def test_auto_units_measure_the_end_sites(tmp_path):
    # joints span 60 cm (read alone, that is closest to a person in inches: 1.52 m); with the head's and the
    # foot's End Sites the rest pose spans 160 cm, a person in centimetres
    text = """HIERARCHY
ROOT Hips
{
  OFFSET 0 90 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 50 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 60 0
    }
  }
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -40 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
0 90 0 0 0 0 0 0 0 0 0 0
0 90 1 0 0 0 0 0 0 0 0 0
"""
    m = processing.load(_write(tmp_path, text, "short.bvh"))
    assert m.metadata["bvh"]["units"] == "cm"
    assert "spans 160 file units" in m.metadata["bvh"]["units_reason"]
    np.testing.assert_allclose(m.skeleton.offsets[1], [0.0, 0.5, 0.0])
    told = processing.load(_write(tmp_path, text, "short.bvh"), units="inch")
    assert told.metadata["bvh"]["units"] == "inch" and told.metadata["bvh"]["units_reason"] == "given"
