"""The .glb characters: valid glTF, the Motion within the quantisation bound, readable, anonymous, grounded."""

from __future__ import annotations

import dataclasses
import json
import re
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

import processing
from processing.skeletons import DEEPMIMIC_HUMANOID, SMPL_BODY
from processing.stimuli import load_config
from processing.stimuli.character import SHOES, build_character, rest_positions
from processing.stimuli.gltf import motion_to_glb, stamp
from processing.stimuli.readback import read_glb
from processing.stimuli.variants import ground_truth, noisy, variant_motion

REPO = Path(__file__).resolve().parents[2]
VALIDATOR = REPO / "tests" / "stimuli" / "validate_gltf.mjs"
THREE_READBACK = REPO / "tests" / "stimuli" / "three_readback.mjs"
SMALL = REPO / "tests" / "stimuli" / "small.yaml"


@pytest.fixture(scope="module")
def built(small_bundle):
    out, _ = small_bundle  # small.yaml built once per session (tests/conftest.py), read only
    return load_config(SMALL), out, json.loads((out / "key.json").read_text())


def _motions(plan, set_id):
    """The Motion of every variant of a set, made the way the builder makes them."""
    s = next(x for x in plan.all_sets() if x.set_id == set_id)
    clip = processing.load(s.source)
    truth = ground_truth(s, clip, build_character(clip.skeleton))
    noisy_motion = noisy(s, truth)
    return {v.name: variant_motion(v, truth, noisy_motion) for v in s.variants}


def _files(key, out, set_id):
    return {info["variant"]: out / "stimuli" / f"{sid}.glb" for sid, info in key["stimuli"].items()
            if info["set_id"] == set_id}


def _json_chunk(path: Path) -> bytes:
    data = path.read_bytes()
    length, kind = struct.unpack_from("<II", data, 12)
    assert kind == 0x4E4F534A
    return data[20:20 + length]


def test_every_file_passes_the_khronos_validator(built):
    _, out, _ = built
    files = sorted(str(p) for p in (out / "stimuli").glob("*.glb"))
    assert len(files) == 36
    proc = subprocess.run(["node", str(VALIDATOR), *files], capture_output=True, text=True, cwd=REPO, timeout=300)
    reports = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(reports) == len(files), proc.stderr
    bad = [r for r in reports if r["errors"] or r["warnings"]]
    assert not bad, bad[:3]
    assert proc.returncode == 0


def test_validator_reports_a_broken_file(tmp_path):
    # The check above can fail: a file with a wrong accessor count is reported with errors.
    motion = processing.load("deepmimic/walk").slice(0, 10)
    data = bytearray(motion_to_glb(motion, build_character(motion.skeleton)))
    text = _json_chunk_bytes(data)
    doc = json.loads(text)
    doc["accessors"][0]["count"] += 10_000
    broken = json.dumps(doc, separators=(",", ":")).encode()
    broken += b" " * (-len(broken) % 4)
    rest = data[20 + len(text):]
    blob = struct.pack("<III", 0x46546C67, 2, 20 + len(broken) + len(rest)) + struct.pack(
        "<II", len(broken), 0x4E4F534A) + broken + rest
    path = tmp_path / "broken.glb"
    path.write_bytes(blob)
    proc = subprocess.run(["node", str(VALIDATOR), str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and json.loads(proc.stdout)["errors"] > 0


def _json_chunk_bytes(data: bytes) -> bytes:
    length = struct.unpack_from("<I", data, 12)[0]
    return bytes(data[20:20 + length])


# What quantisation may cost, from the format (not from what the writer happens to do): a normalised short is off
# by at most half a step, 0.5 / 32767 per component; a unit quaternion off by at most 2 * 0.5 / 32767 (four
# components) turns a joint by at most 2 * asin(3.05e-5) = 6.1e-5 rad, and a point 1.5 m down the chain (a hand or a
# foot from the root, summed over the joints between) moves by at most 6.1e-5 * 1.5 m = 0.092 mm. Vertex positions
# add half a grid step per axis (31 um / 2 * sqrt(3) = 0.027 mm for a person) and up to 0.3 m more lever.
COMPONENT = 0.5 / 32767 + 1e-7
JOINT_MM = 0.1
VERTEX_MM = 0.15


def _float_skinned(glb, motion, mesh, frame):
    """Vertex positions at ``frame`` skinned from the Motion and mesh in float, no quantisation (V, 3)."""
    ibm = np.tile(np.eye(4), (motion.n_joints, 1, 1))
    ibm[:, :3, 3] = -rest_positions(motion.skeleton)
    exact = dataclasses.replace(glb, rotations=motion.rotations.astype(np.float64),
                                translation=motion.translation.astype(np.float64),
                                positions=mesh.positions.astype(np.float64), inverse_bind=ibm)
    return exact.skinned(frame)


@pytest.mark.parametrize("set_id", ["jitter-1", "naturalness-2", "naturalness-3", "training"])
def test_animation_is_the_motion_within_the_quantisation_bound(built, set_id):
    plan, out, key = built
    motions = _motions(plan, set_id)
    files = _files(key, out, set_id)
    assert set(files) == set(motions)
    worst = {"joint": 0.0, "vertex": 0.0}
    for name, motion in motions.items():
        glb = read_glb(files[name])
        assert glb.joint_names == list(motion.skeleton.joint_names)
        assert glb.rotations.shape == motion.rotations.shape
        # Signed normalised shorts, decoded as glTF says: each component within half a step of the Motion's.
        assert np.abs(glb.rotations - motion.rotations).max() <= COMPONENT
        np.testing.assert_array_equal(glb.translation, motion.translation.astype(np.float32))  # float32 kept
        np.testing.assert_allclose(glb.times, np.arange(motion.n_frames) / motion.fps, atol=1e-6)
        np.testing.assert_allclose(glb.rest_translation, motion.skeleton.offsets, atol=1e-7)
        # Joint positions through the file's node tree against forward kinematics of the Motion, and the skinned
        # mesh against the float mesh skinned by the float Motion: at every frame.
        positions = motion.positions()
        mesh = build_character(motion.skeleton)
        for t in range(motion.n_frames):
            joint_mm = 1000 * np.linalg.norm(glb.joint_world(t)[:, :3, 3] - positions[t], axis=-1).max()
            vertex_mm = 1000 * np.linalg.norm(glb.skinned(t) - _float_skinned(glb, motion, mesh, t), axis=-1).max()
            worst = {"joint": max(worst["joint"], joint_mm), "vertex": max(worst["vertex"], vertex_mm)}
    assert worst["joint"] < JOINT_MM and worst["vertex"] < VERTEX_MM, worst
    assert worst["joint"] > 0, "quantised: not bit-exact"


def test_file_sizes_depend_on_the_layout_only():
    # Quantised, not entropy-coded: a file's size follows from the skeleton and the frame count (8 bytes a joint
    # a frame for rotations, 12 for the root, 4 for the time), never from the motion, so it tells no variant apart.
    walk = processing.load("deepmimic/walk")
    mesh = build_character(walk.skeleton)
    a = motion_to_glb(walk.tile(100 / 30), mesh)
    b = motion_to_glb(walk.tile(151 / 30), mesh)
    still = walk.tile(151 / 30)
    still = still.replace(rotations=np.broadcast_to(still.rotations[:1], still.rotations.shape).copy())
    assert len(motion_to_glb(still, mesh)) == len(b)
    assert abs(len(b) - len(a) - 51 * (walk.n_joints * 8 + 12 + 4)) <= 8  # the JSON's counts: a few digits more


def test_training_set_keeps_the_clips_own_frames(built):
    plan, _, _ = built
    truth = _motions(plan, "training")["ground_truth"]
    clip = processing.load("deepmimic/walk").slice(0, 30)
    np.testing.assert_array_equal(truth.rotations, clip.rotations)
    np.testing.assert_allclose(truth.translation[:, [0, 2]], clip.translation[:, [0, 2]])


def test_file_structure_one_mesh_one_material_one_skin_linear_channels(built):
    _, out, key = built
    path = _files(key, out, "jitter-1")["savgol"]
    glb = read_glb(path)
    doc = glb.document
    n = DEEPMIMIC_HUMANOID.n_joints
    assert len(doc.meshes) == 1 and len(doc.meshes[0].primitives) == 1 and len(doc.materials) == 1
    assert len(doc.skins) == 1 and len(doc.skins[0].joints) == n
    assert [doc.nodes[j].name for j in doc.skins[0].joints] == list(DEEPMIMIC_HUMANOID.joint_names)
    channels = doc.animations[0].channels
    assert sorted(c.target.path for c in channels) == ["rotation"] * n + ["translation"]
    assert {doc.animations[0].samplers[c.sampler].interpolation for c in channels} == {"LINEAR"}
    pbr = doc.materials[0].pbrMetallicRoughness
    assert pbr.metallicFactor == 0.0 and 0.3 < pbr.roughnessFactor < 0.9


def test_nothing_in_a_file_tells_the_variants_apart(built):
    _, out, key = built
    words = {"ground", "truth", "noisy", "noise", "bspline", "savgol", "des", "gaussian", "smooth", "broken",
             "method", "variant", "jitter", "natural", "mpjpe", "aae", "lstm", "small", "test"}
    for set_id in ("jitter-1", "naturalness-3"):
        files = _files(key, out, set_id)
        chunks = {name: _json_chunk(p) for name, p in files.items()}
        # Each file carries its own id; apart from that the JSON of all six files of a set is byte-identical,
        # and the files are the same size.
        for name, p in files.items():
            assert json.loads(chunks[name])["asset"]["extras"] == {"stimulus": p.stem}
        assert len({c.replace(p.stem.encode(), b"") for p, c in zip(files.values(), chunks.values(),
                                                                    strict=True)}) == 1
        assert len({p.stat().st_size for p in files.values()}) == 1
        doc = json.loads(next(iter(chunks.values())))
        strings = [v for part in ("meshes", "materials", "skins", "animations", "scenes", "asset")
                   for v in _strings(doc.get(part))]
        strings += [node.get("name", "") for node in doc["nodes"] if "mesh" in node]
        tokens = {t for s in strings for t in re.split(r"[^a-z]+", s.lower()) if t}
        assert not tokens & words, tokens & words


def _strings(value):
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield k
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)


def test_character_is_a_coloured_humanoid_of_human_size():
    for skeleton in (DEEPMIMIC_HUMANOID, SMPL_BODY):
        mesh = build_character(skeleton)
        height = mesh.positions[:, 1].max() - mesh.positions[:, 1].min()
        assert 1.4 < height < 2.0, (skeleton.name, height)
        width = np.ptp(mesh.positions[:, skeleton.lateral])
        assert width > 0.3, (skeleton.name, width)
        colours = {tuple(c) for c in mesh.colors[:, :3]}
        assert len(colours) >= 4
        assert mesh.colors[:, :3].mean() < 150, "not a white figure"
        # Every joint that moves a body part owns vertices: limbs, torso, head, hands and feet all follow.
        owned = set(np.unique(mesh.joints).tolist())
        for name in ("left_knee", "right_elbow", "left_ankle", "right_wrist"):
            assert skeleton.index(name) in owned, (skeleton.name, name)
        assert mesh.feet.sum() > 0
        np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)


def test_inverse_bind_matrices_turn_the_stored_grid_into_the_rest_pose(built):
    _, out, key = built
    glb = read_glb(_files(key, out, "training")["noisy"])
    rest = np.tile(np.eye(4), (DEEPMIMIC_HUMANOID.n_joints, 1, 1))
    rest[:, :3, 3] = rest_positions(DEEPMIMIC_HUMANOID)
    bind = rest @ glb.inverse_bind.astype(np.float64)
    # The same grid-to-metres map for every joint: a power-of-two scale and a shift, no rotation.
    np.testing.assert_allclose(bind, np.broadcast_to(bind[0], bind.shape), atol=1e-6)
    step = bind[0, 0, 0]
    assert np.log2(step) == np.round(np.log2(step)) and step < 1e-4
    np.testing.assert_allclose(bind[0, :3, :3], step * np.eye(3), atol=1e-12)
    # It puts the stored integers back on the character's float vertices, within half a step per axis.
    assert np.all(glb.positions == np.round(glb.positions)) and np.abs(glb.positions).max() <= 32767
    mesh = build_character(DEEPMIMIC_HUMANOID).positions
    metres = glb.positions.astype(np.float64) @ bind[0, :3, :3].T + bind[0, :3, 3]
    assert np.abs(metres - mesh).max() <= step / 2 + 1e-7


def test_five_seconds_at_30_fps_is_small():
    walk = processing.load("deepmimic/walk").tile(151 / 30)
    assert walk.n_frames == 151
    data = motion_to_glb(walk, build_character(walk.skeleton))
    assert len(data) < 105_000, len(data)  # float32 throughout: 144 KB


def test_ground_truth_stands_on_the_floor_and_variants_share_its_offset(built):
    plan, out, key = built
    files = _files(key, out, "jitter-1")
    truth = read_glb(files["ground_truth"])
    feet = np.all(truth.colors == np.array(SHOES, np.uint8), axis=1)
    lowest = min(truth.skinned(t)[feet, 1].min() for t in range(len(truth.times)))
    # Grounded on the float motion, read back quantised: within the vertex bound (0.016 mm measured after the loop
    # closure of Motion.tile, 0.01 mm before).
    assert abs(lowest) < VERTEX_MM / 1000
    noisy_glb = read_glb(files["noisy"])
    np.testing.assert_array_equal(noisy_glb.translation, truth.translation)


def test_a_cycles_set_loops_seamlessly(built):
    plan, _, _ = built
    truth = _motions(plan, "jitter-1")["ground_truth"]
    # The last keyframe is the first pose one stride on: same joint rotations, same height.
    np.testing.assert_allclose(np.abs(np.sum(truth.rotations[0, 1:] * truth.rotations[-1, 1:], axis=-1)), 1.0,
                               atol=1e-9)
    assert abs(truth.translation[0, 1] - truth.translation[-1, 1]) < 1e-9


def test_smpl_character_from_a_bedlam_file_validates(tmp_path, bedlam_path):
    motion = processing.load(bedlam_path).slice(0, 60)
    assert motion.skeleton.name == SMPL_BODY.name
    path = tmp_path / "smpl.glb"
    path.write_bytes(motion_to_glb(motion, build_character(motion.skeleton)))
    proc = subprocess.run(["node", str(VALIDATOR), str(path)], capture_output=True, text=True, timeout=120)
    report = json.loads(proc.stdout)
    assert report["errors"] == 0 and report["warnings"] == 0, report
    glb = read_glb(path)
    assert np.abs(glb.rotations - motion.rotations).max() <= COMPONENT


def test_stamp_sets_the_id_and_refuses_bad_input():
    motion = processing.load("deepmimic/walk").slice(0, 5)
    data = motion_to_glb(motion, build_character(motion.skeleton))
    stamped = stamp(data, "0123456789abcdef")
    assert len(stamped) == len(data)
    assert read_glb(stamped).document.asset.extras == {"stimulus": "0123456789abcdef"}
    with pytest.raises(ValueError, match="stimulus_id must be 16 lowercase hex digits"):
        stamp(data, "XYZ")
    with pytest.raises(ValueError, match="no stimulus stamp"):
        stamp(stamped, "0123456789abcdef")


def test_preview_draws_the_set_from_its_files(built, tmp_path):
    from matplotlib.image import imread

    from processing.stimuli.preview import render_set

    _, out, _ = built
    png = render_set(out, "jitter-1", tmp_path / "set.png", time_s=0.5, dpi=40)
    image = imread(png)
    assert image.shape[1] > 2 * image.shape[0], "six characters side by side"
    # Not blank: the characters' dark trousers and blue shirts are there.
    assert (image[..., :3].mean(axis=-1) < 0.3).mean() > 0.005
    with pytest.raises(ValueError, match="set_id: no set 'jitter-9'"):
        render_set(out, "jitter-9", tmp_path / "x.png")


def test_the_preview_command_writes_the_still_and_names_a_wrong_set(built, tmp_path, capsys):
    from jitterlab.cli import main as cli

    _, out, _ = built
    assert cli(["preview", str(out), "jitter-1", str(tmp_path / "cli.png"), "--time", "0.5"]) == 0
    assert (tmp_path / "cli.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli(["preview", str(out), "jitter-9", str(tmp_path / "none.png")]) == 2
    assert "set_id: no set 'jitter-9'" in capsys.readouterr().err
