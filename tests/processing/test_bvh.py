"""BVH files on their own skeleton: the loader against bvhio's own kinematics and hand-worked rotations, bad files
as one line naming file and line, and everything downstream (noise, filters, metrics, character, bundle)."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import processing
from processing.errors import MotionError
from processing.stimuli import build_bundle, load_config, parse_config
from processing.stimuli.character import SHOES, build_character
from processing.stimuli.config import ConfigError
from processing.stimuli.readback import read_glb

with warnings.catch_warnings():  # PyGLM's notice about its own import name
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    import bvhio

REPO = Path(__file__).resolve().parents[2]
WALK = REPO / "tests" / "data" / "bvh" / "walk.bvh"
CONFIG = REPO / "tests" / "stimuli" / "bvh.yaml"


def _chain(order: str, values: str, *, root_offset: str = "0 0 0", up_offset: str = "0 1 0") -> str:
    """Root -> A -> B, one frame; the root rotates with ``order``, A and B carry no rotation of their own."""
    return f"""HIERARCHY
ROOT Root
{{
  OFFSET {root_offset}
  CHANNELS 6 Xposition Yposition Zposition {order}
  JOINT A
  {{
    OFFSET {up_offset}
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT B
    {{
      OFFSET {up_offset}
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {{
        OFFSET 0 1 0
      }}
    }}
  }}
}}
MOTION
Frames: 1
Frame Time: 0.04
{values} 0 0 0 0 0 0
"""


def _write(tmp_path: Path, text: str, name: str = "clip.bvh") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_walk_keeps_the_files_skeleton_and_units_become_metres():
    m = processing.load(WALK)
    s = m.skeleton
    assert s.joint_names[:5] == ("Hips", "Spine", "Spine1", "Neck", "Head") and s.n_joints == 21
    assert s.parents[s.index("LeftLeg")] == s.index("LeftUpLeg")
    assert m.fps == 30.0 and m.n_frames == 61
    # centimetres told from the size: the file's LeftLeg offset is (0, -42, 0) cm
    np.testing.assert_allclose(s.offsets[s.index("LeftLeg")], [0.0, -0.42, 0.0])
    np.testing.assert_allclose(m.translation[0], [0.0, 0.97, 0.0])  # Xposition..: 0, 95 + 2 cos 0, 0 cm
    assert (s.lateral, s.forward) == (0, 2)  # Left* joints sit at +x
    np.testing.assert_allclose(processing.load(WALK, units="m").translation[0], [0.0, 97.0, 0.0])


def test_walk_positions_match_bvhios_own_forward_kinematics():
    m = processing.load(WALK)
    ours = m.positions()
    root = bvhio.readAsHierarchy(str(WALK))
    joints = [j for j, _, _ in root.layout()]
    order = [m.skeleton.index(j.Name) for j in joints]
    for frame in range(0, m.n_frames, 7):
        root.loadPose(frame)
        ref = np.array([list(j.PositionWorld) for j in joints]) * 0.01
        np.testing.assert_allclose(ours[frame, order], ref, atol=2e-6)  # bvhio works in float32


@pytest.mark.parametrize(("order", "expected_b"), [
    # R = Rz(90) Rx(90): Rx takes up (0,1,0) to (0,0,1), Rz leaves that: A at (0,0,1), B at (0,0,2)
    ("Zrotation Xrotation Yrotation", [0.0, 0.0, 2.0]),
    # R = Rx(90) Rz(90): Rz takes up to (-1,0,0), Rx leaves that
    ("Xrotation Zrotation Yrotation", [-2.0, 0.0, 0.0]),
])
def test_rotation_order_is_the_channel_order_intrinsic(tmp_path, order, expected_b):
    m = processing.load(_write(tmp_path, _chain(order, "0 0 0 90 90 0")), units="m")
    assert m.skeleton.joint_names == ("Root", "A", "B")  # the End Site is no joint
    np.testing.assert_allclose(m.positions()[0, 2], expected_b, atol=1e-12)


def test_a_z_up_file_is_turned_to_y_up(tmp_path):
    y_up = processing.load(_write(tmp_path, _chain("Zrotation Xrotation Yrotation", "1 2 3 0 0 0"), "y.bvh"),
                           units="m")
    z_up = processing.load(_write(tmp_path, _chain("Zrotation Xrotation Yrotation", "1 -3 2 0 0 0",
                                                   up_offset="0 0 1"), "z.bvh"), units="m", up="z")
    # the z-up file is the y-up one with (x, y, z) -> (x, -z, y): after turning, the same positions
    np.testing.assert_allclose(z_up.positions(), y_up.positions(), atol=1e-12)
    np.testing.assert_allclose(z_up.skeleton.offsets, y_up.skeleton.offsets, atol=1e-12)


def test_constant_position_channels_on_every_joint_become_the_offsets(tmp_path):
    # LaFAN1 writes 6 channels on every joint, the positions repeating the offsets
    text = WALK.read_text()
    lines = text.splitlines()
    motion_at = lines.index("MOTION")
    head = "\n".join(lines[:motion_at]).replace("CHANNELS 3 Zrotation", "CHANNELS 6 Xposition Yposition Zposition "
                                                                      "Zrotation")
    walk = processing.load(WALK)
    names = walk.skeleton.joint_names
    offsets = walk.skeleton.offsets * 100
    rows = []
    for line in lines[motion_at + 3:]:
        v = line.split()
        out = v[:6]
        for j in range(1, len(names)):
            out += [f"{x:.4f}" for x in offsets[j]] + v[6 + 3 * (j - 1): 9 + 3 * (j - 1)]
        rows.append(" ".join(out))
    lafan = "\n".join([head, *lines[motion_at:motion_at + 3], *rows]) + "\n"
    m = processing.load(_write(tmp_path, lafan))
    np.testing.assert_allclose(m.positions(), walk.positions(), atol=1e-9)
    stretchy = lafan.replace(rows[5], rows[5].replace(" -42.0000 ", " -45.0000 ", 1))
    assert stretchy != lafan
    with pytest.raises(MotionError, match=r"joint 'LeftLeg': position channels change over the clip"):
        processing.load(_write(tmp_path, stretchy, "stretchy.bvh"))


def _broken(text: str) -> dict[str, tuple[str, str]]:
    lines = text.splitlines()
    motion_at = lines.index("MOTION")
    first_frame = motion_at + 3  # index of the first frame line
    frame = lines[first_frame + 4].split()
    return {
        "missing MOTION": ("\n".join(lines[:motion_at]) + "\n",
                           rf"line {motion_at}: no MOTION section"),
        "wrong channel count": ("\n".join(lines[:first_frame + 4] + [" ".join(frame[:-1])] + lines[first_frame + 5:]),
                                rf"line {first_frame + 5}: {len(frame) - 1} values, but the hierarchy declares "
                                rf"{len(frame)} channels"),
        "NaN": ("\n".join(lines[:first_frame + 2] + [" ".join(["nan"] + frame[1:])] + lines[first_frame + 3:]),
                rf"line {first_frame + 3}: NaN or infinite value"),
        "not a number": ("\n".join(lines[:first_frame] + [" ".join(["x1"] + frame[1:])] + lines[first_frame + 1:]),
                         rf"line {first_frame + 1}: a frame holds something that is not a number"),
        "frame count": (text.replace("Frames: 61", "Frames: 62"),
                        rf"line {motion_at + 2}: 'Frames: 62' but 61 frame lines follow"),
        "offset of two numbers": (text.replace("OFFSET 0.0000 10.0000 0.0000", "OFFSET 0.0000 10.0000", 1),
                                  r"line 8: Offset must be a 3-part tuple"),
        "unclosed brace": (text.replace("  }\n", "\n", 1),
                           r"line \d+: MOTION follows a hierarchy with 1 unclosed '\{'"),
        "not BVH": ("HIERARCH\nROOT x\n", r"line 1: a BVH file starts with HIERARCHY"),
    }


@pytest.mark.parametrize("case", list(_broken(WALK.read_text())))
def test_a_bad_file_is_one_line_naming_the_file_and_the_line(tmp_path, case):
    text, message = _broken(WALK.read_text())[case]
    path = _write(tmp_path, text, "bad.bvh")
    with pytest.raises(MotionError, match=rf"^{str(path)}: {message}") as info:
        processing.load(path)
    assert "\n" not in str(info.value)


def test_the_cli_reports_a_bad_file_in_one_line_with_exit_2(tmp_path):
    path = _write(tmp_path, WALK.read_text().replace("Frames: 61", "Frames: 60"), "bad.bvh")
    config = CONFIG.read_text().replace("../data/bvh/walk.bvh", str(path))
    (tmp_path / "survey.yaml").write_text(config)
    proc = subprocess.run([sys.executable, "-m", "jitterlab", "build", str(tmp_path / "survey.yaml"), "--out",
                           str(tmp_path / "b")], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and f"{path}': line " in proc.stderr and "'Frames: 60'" in proc.stderr


def test_noise_filters_and_metrics_work_on_the_bvh_skeleton():
    clean = processing.load(WALK)
    noisy = processing.noise.apply(clean, "final", seed=0)
    assert noisy.skeleton is clean.skeleton and not np.allclose(noisy.rotations, clean.rotations)
    smoothed = processing.smooth(noisy, "savgol", window_length="0.5s", polyorder=3)
    assert processing.metrics.mpjpe(smoothed, clean) < processing.metrics.mpjpe(noisy, clean)
    assert processing.metrics.acceleration_error(smoothed, clean) < processing.metrics.acceleration_error(noisy,
                                                                                                           clean)


def test_the_character_is_built_from_the_bvh_bones():
    skeleton = processing.load(WALK).skeleton
    mesh = build_character(skeleton)
    followed = set(np.unique(mesh.joints).tolist())
    # every bone with a length gets a part: each joint but the toes (drawn with the foot) moves some vertices
    assert {skeleton.index(n) for n in ("Hips", "Head", "LeftForeArm", "RightHand", "LeftLeg", "RightFoot")} <= followed
    shoes = np.all(mesh.colors == np.array(SHOES, dtype=np.uint8), axis=1)
    assert set(np.unique(mesh.joints[shoes]).tolist()) == {skeleton.index("LeftFoot"), skeleton.index("RightFoot")}
    assert mesh.feet.sum() == shoes.sum() > 0


def test_a_bvh_survey_builds_and_its_ground_truth_reads_back(tmp_path):
    plan = load_config(CONFIG)
    build_bundle(plan, tmp_path / "b", cache=False)
    key = json.loads((tmp_path / "b" / "key.json").read_text())
    manifest = json.loads((tmp_path / "b" / "manifest.json").read_text())
    assert [s["frames"] for s in manifest["sections"][0]["sets"]] == [61, 40]
    truth_id = next(k for k, v in key["stimuli"].items() if v["set_id"] == "jitter-1" and v["is_ground_truth"])
    glb = read_glb(tmp_path / "b" / "stimuli" / f"{truth_id}.glb")
    clip = processing.load(WALK)
    assert glb.rotations.shape == (61, 21, 4)
    est = processing.forward_kinematics(clip.skeleton, glb.rotations.astype(float), glb.translation.astype(float))
    ref = clip.positions()
    ref[..., 1] -= ref[..., 1].min() - est[..., 1].min()  # the bundle grounds the clip: compare up to that lift
    assert processing.metrics.mpjpe(est, ref) < 0.1  # mm: rotations stored as normalised shorts
    savgol = next(v for v in key["stimuli"].values() if v["set_id"] == "jitter-1" and v["variant"] == "savgol")
    noisy = next(v for v in key["stimuli"].values() if v["set_id"] == "jitter-1" and v["is_noisy"])
    assert savgol["metrics"]["mpjpe_mm"] < noisy["metrics"]["mpjpe_mm"]


def test_a_config_says_how_to_read_a_bvh_clip(tmp_path):
    config = CONFIG.read_text().replace("../data/bvh/walk.bvh", str(WALK)).replace(
        f"{{clip: {WALK}, duration_s: 2,", f"{{clip: {WALK}, bvh: {{units: 0.02}}, duration_s: 2,")
    assert "bvh: {units: 0.02}" in config
    (tmp_path / "units.yaml").write_text(config)
    build_bundle(load_config(tmp_path / "units.yaml"), tmp_path / "b", cache=False)
    key = json.loads((tmp_path / "b" / "key.json").read_text())
    assert key["sets"]["jitter-1"]["bvh"] == {"units": 0.02, "up": "y"} and "bvh" not in key["sets"]["jitter-2"]
    sizes = {}
    for set_id in ("jitter-1", "jitter-2"):
        truth = next(k for k, v in key["stimuli"].items() if v["set_id"] == set_id and v["is_ground_truth"])
        glb = read_glb(tmp_path / "b" / "stimuli" / f"{truth}.glb")
        sizes[set_id] = float(np.ptp(glb.translation[:, 2]))  # metres walked along z in the set
    # 2 cm a unit instead of the 1 cm that auto chose: the same steps cover twice the distance per frame
    per_frame = {k: v / n for (k, v), n in zip(sizes.items(), (60, 39), strict=True)}
    assert per_frame["jitter-1"] == pytest.approx(2 * per_frame["jitter-2"], rel=1e-4)
    bad = config.replace(f"{WALK}, bvh:", "deepmimic/walk, bvh:")
    with pytest.raises(ConfigError, match=r"sections\[0\]\.sets\[0\]\.bvh: belongs to a BVH clip; 'deepmimic/walk'"):
        parse_config(bad.encode(), file="x.yaml", base_dir=CONFIG.parent)
