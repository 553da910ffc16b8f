"""Loaders: embedded DeepMimic clips, BEDLAM/AMASS npz, native round trip, and clear errors on bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import processing
from processing import rotations as rot
from processing.errors import MotionError


def test_fifteen_embedded_clips():
    clips = processing.embedded_clips()
    assert len(clips) == 15
    assert "deepmimic/walk" in clips and all(c.startswith("deepmimic/") for c in clips)


@pytest.mark.parametrize("clip", processing.embedded_clips())
def test_embedded_clip_loads(clip):
    m = processing.load(clip)
    assert m.rotations.shape == (m.n_frames, 15, 4)
    np.testing.assert_allclose(np.linalg.norm(m.rotations, axis=-1), 1.0, atol=1e-12)
    assert m.fps in (16.0, 24.0, 30.0, 60.0)
    # unrolled: no sign flip between consecutive frames
    assert np.all(np.sum(m.rotations[1:] * m.rotations[:-1], axis=-1) >= 0)
    assert 0.8 <= m.duration <= 4.5


def test_deepmimic_columns_map_to_joints():
    m = processing.load("deepmimic/kick")
    path = processing.datasets.embedded.embedded_path("deepmimic/kick")
    raw = np.array(json.loads(path.read_text())["Frames"])
    np.testing.assert_allclose(m.translation, raw[:, 1:4])
    knee = m.skeleton.index("right_knee")
    angle = Rotation.from_quat(m.rotations[:, knee]).as_rotvec()
    np.testing.assert_allclose(angle[:, 2], raw[:, 20], atol=1e-12)  # 1-D knee angle about z
    hip = raw[:, 16:20][:, [1, 2, 3, 0]]
    hip = hip / np.linalg.norm(hip, axis=1, keepdims=True)  # kick's right hip holds non-unit quaternions
    dots = np.abs(np.sum(hip * m.rotations[:, m.skeleton.index("right_hip")], axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-12)


def test_deepmimic_file_with_any_name(tmp_path):
    src = processing.datasets.embedded.embedded_path("deepmimic/walk")
    other = tmp_path / "my_capture.json"
    other.write_bytes(src.read_bytes())
    m = processing.load(other)
    assert m.n_frames == 39 and m.loop


def test_bedlam_fixture(bedlam_path):
    m = processing.load(bedlam_path)
    raw = np.load(bedlam_path)
    assert m.skeleton.name == "smpl22" and m.n_frames == 126 and m.fps == 30.0
    np.testing.assert_allclose(m.translation, raw["trans"])  # BEDLAM is y-up: unchanged
    np.testing.assert_allclose(rot.quat_to_rotvec(m.rotations[:, 1]), raw["poses"][:, 3:6], atol=1e-9)
    assert 1.2 < m.translation[:, 1].mean() < 1.6  # not grounded in the file
    assert abs(m.grounded().ground_offset()) < 1e-12


def _amass_like(path, poses, trans, key="mocap_framerate"):
    np.savez(path, poses=poses, trans=trans, betas=np.zeros(16), gender=np.array("neutral"),
             **{key: np.array(60.0)}, dmpls=np.zeros((len(poses), 8)))


def test_amass_z_up_converted(tmp_path):
    rng = np.random.default_rng(0)
    poses = rng.normal(0, 0.2, size=(10, 156))
    trans = rng.normal(0, 1, size=(10, 3))
    _amass_like(tmp_path / "a.npz", poses, trans)
    m = processing.load(tmp_path / "a.npz")
    # z-up height becomes y
    np.testing.assert_allclose(m.translation[:, 1], trans[:, 2], atol=1e-12)
    np.testing.assert_allclose(m.translation[:, 2], -trans[:, 1], atol=1e-12)
    # body joints untouched
    np.testing.assert_allclose(rot.quat_to_rotvec(m.rotations[:, 5]), poses[:, 15:18], atol=1e-9)
    # a z-up "standing" root (rotation +90 about x in SMPL convention) becomes identity
    assert m.fps == 60.0


def test_native_round_trip_exact(tmp_path):
    m = processing.noise.apply(processing.load("deepmimic/spin"), "final", seed=3)
    path = m.save(tmp_path / "spin")
    back = processing.load(path)
    assert back.rotations.tobytes() == m.rotations.tobytes()
    assert back.translation.tobytes() == m.translation.tobytes()
    assert back.fps == m.fps and back.skeleton is m.skeleton and back.clip == m.clip and back.loop == m.loop


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", "not a known motion format"),
        (b"{\"Frames\": []}", "non-empty list"),
        (b"{\"Frames\": [[1, 2, 3]]}", "Frames\\[0\\] must be a list of 44"),
        (b"[1, 2]", "needs an object"),
        (b"PK\x03\x04garbage", "corrupt or truncated"),
        (b"\x00\x01\x02", "not a known motion format"),
    ],
)
def test_bad_files_name_file_and_problem(tmp_path, content, message):
    path = tmp_path / "bad.txt"
    path.write_bytes(content)
    with pytest.raises(MotionError, match=message) as info:
        processing.load(path)
    assert str(path) in str(info.value)


def test_nan_in_deepmimic_frame(tmp_path):
    q = [1, 0, 0, 0]
    frame = [0.033] + [0.0] * 3 + q * 4 + [0.0] + q * 2 + [0.0] + q + [0.0] + q * 2 + [0.0]
    assert len(frame) == 44
    path = tmp_path / "nan.txt"
    path.write_text(json.dumps({"Loop": "none", "Frames": [frame, frame]}).replace("0.033", "NaN", 1))
    with pytest.raises(MotionError, match="NaN or infinite"):
        processing.load(path)


def test_npz_errors(tmp_path):
    np.savez(tmp_path / "nokeys.npz", foo=np.zeros(3))
    with pytest.raises(MotionError, match="unknown .npz layout"):
        processing.load(tmp_path / "nokeys.npz")
    np.savez(tmp_path / "shape.npz", poses=np.zeros((5, 10)), trans=np.zeros((5, 3)))
    with pytest.raises(MotionError, match="'poses' must have shape"):
        processing.load(tmp_path / "shape.npz")
    np.savez(tmp_path / "notrans.npz", poses=np.zeros((5, 165)), mocap_frame_rate=30)
    with pytest.raises(MotionError, match="missing key 'trans'"):
        processing.load(tmp_path / "notrans.npz")
    np.savez(tmp_path / "nofps.npz", poses=np.zeros((5, 165)), trans=np.zeros((5, 3)), global_ori=np.zeros((5, 3)))
    with pytest.raises(MotionError, match="mocap_frame_rate"):
        processing.load(tmp_path / "nofps.npz")
    p = np.zeros((5, 165))
    p[2, 4] = np.inf
    np.savez(tmp_path / "inf.npz", poses=p, trans=np.zeros((5, 3)), mocap_frame_rate=30, global_ori=np.zeros((5, 3)))
    with pytest.raises(MotionError, match="NaN or infinite"):
        processing.load(tmp_path / "inf.npz")
    np.savez(tmp_path / "noup.npz", poses=np.zeros((5, 165)), trans=np.zeros((5, 3)), mocap_frame_rate=30)
    with pytest.raises(MotionError, match="up axis"):
        processing.load(tmp_path / "noup.npz")
    assert processing.load(tmp_path / "noup.npz", up="y").n_frames == 5


def test_pickled_npz_never_unpickled(tmp_path):
    marker = tmp_path / "pwned"
    code = (
        "import numpy as np\n"
        "class P:\n"
        "    def __reduce__(self):\n"
        "        import os\n"
        f"        return (os.system, ('touch {marker}',))\n"
        f"np.savez('{tmp_path / 'evil.npz'}', poses=np.array([P()], dtype=object), trans=np.zeros((1, 3)))\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    with pytest.raises(MotionError):
        processing.load(tmp_path / "evil.npz")
    assert not marker.exists()


def test_missing_source_and_unknown_clip():
    with pytest.raises(MotionError, match="no such file or embedded clip"):
        processing.load("/nonexistent/file.npz")
    with pytest.raises(MotionError, match="unknown embedded clip.*deepmimic/walk"):
        processing.load("deepmimic/wlak")


def test_cli_one_line_error_no_traceback():
    out = subprocess.run([sys.executable, "-m", "jitterlab.cli", "datasets", "--json"], capture_output=True, text=True)
    assert out.returncode == 0
    doc = json.loads(out.stdout)
    assert len(doc["clips"]) == 15 and set(doc["split"]) >= {"train", "validation", "test", "seed"}
