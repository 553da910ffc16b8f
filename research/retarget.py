"""Does more motion of its own skeleton help the DeepMimic default? Bandai Namco clips moved onto the humanoid.

    python -m research.retarget --data DATASET-2/data --split research/bandai_dataset2_split.json \
        --clips 600 --out-dir build/retarget --train build/retarget/rt600.pt

The DeepMimic default's scale network learns from 9 training clips. This script moves clips of Bandai Namco's
dataset-2 (training part of the split only; dataset-1 is never read) onto the DeepMimic humanoid's 15 joints,
writes them as native ``.npz`` files, and with ``--train`` trains preset ``default`` on the 9 embedded training
clips (64 noisy copies each per epoch, as the preset has it) plus one copy of every retargeted clip, validated on
the embedded validation split as the preset is. Compare the result with ``python -m research.targets --sets
validation --tile raw tiled --checkpoint OUT.pt --baseline processing/models/deepmimic_lstm.onnx``.

Retargeting matches world bone directions, computed from the source's joint positions (so the source's rest
pose and joint orients do not matter): the pelvis frame from the spine's direction (up) and the hip-to-hip line
(right), the chest's from the neck and the shoulder line, the neck's from the head; a thigh or upper arm points
along its bone, turned about it so that its hinge axis (DeepMimic's z) is the normal of the plane of the limb's
two bones (the body's right axis where the limb is nearly straight, blended in below 20 degrees of bend); the
knee and elbow are DeepMimic's 1-degree-of-freedom hinges about z (the bend in that plane); the foot points
along Foot -> Toes, lifted by :data:`FOOT_PITCH`; the wrists stay fixed. Twist about a straight limb cannot be
seen in positions and goes to the child (the foot) instead. The root translation is scaled by the ratio of leg
lengths. Models trained on these clips carry dataset-2's licence, CC BY-NC 4.0.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from processing.motion import Motion

__all__ = ["BANDAI", "FOOT_PITCH", "retarget", "main"]

# DeepMimic part -> the source joint at it (Bandai Namco's names).
BANDAI: dict[str, str] = {
    "pelvis": "Hips", "chest": "Chest", "neck": "Neck", "head": "Head",
    **{f"{side}_{part}": f"{name}_{s}" for side, s in (("left", "L"), ("right", "R"))
       for part, name in (("hip", "UpperLeg"), ("knee", "LowerLeg"), ("ankle", "Foot"), ("toe", "Toes"),
                          ("shoulder", "UpperArm"), ("elbow", "LowerArm"), ("wrist", "Hand"))},
}
# Radians the foot is lifted from the Foot -> Toes line, which on Bandai Namco's skeleton points down and forward
# where DeepMimic's foot is level: the mean ankle pitch of dataset-2_walk_normal_001 against DeepMimic's walk.
FOOT_PITCH = 0.64
# Below this bend a limb's plane is ill-defined and the body's right axis takes over as its hinge axis.
_STRAIGHT = np.sin(np.radians(20.0))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def _frame(y: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    """Rotation matrices (T, 3, 3) with columns x, y, z: ``y`` exact, ``z`` the hint made orthogonal to it."""
    y = _unit(y)
    z = _unit(z_hint - np.sum(z_hint * y, -1, keepdims=True) * y)
    return np.stack([np.cross(y, z), y, z], axis=-1)


def _hinge_axis(upper: np.ndarray, lower: np.ndarray, fallback: np.ndarray, sign: float) -> np.ndarray:
    """The limb plane's normal (T, 3), ``sign`` giving DeepMimic's bend direction, blended into ``fallback``."""
    normal = np.cross(upper, lower) * sign
    bend = np.linalg.norm(normal, axis=-1, keepdims=True) / np.maximum(
        np.linalg.norm(upper, axis=-1, keepdims=True) * np.linalg.norm(lower, axis=-1, keepdims=True), 1e-9)
    w = np.clip(bend / _STRAIGHT, 0.0, 1.0)
    return _unit(w * _unit(normal) + (1.0 - w) * _unit(fallback))


def _limb(upper: np.ndarray, lower: np.ndarray, right: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray]:
    """World frame (T, 3, 3) of a limb's upper bone (rest: along -y) and its hinge angle (T,) about z."""
    frame = _frame(-upper, _hinge_axis(upper, lower, right, sign))
    local = np.einsum("tji,tj->ti", frame, _unit(lower))  # the lower bone in the upper bone's frame
    return frame, np.arctan2(local[:, 0], -local[:, 1])


def _about_z(angle: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(np.outer(angle, [0.0, 0.0, 1.0])).as_matrix()


def retarget(motion: Motion, joints: Mapping[str, str] = BANDAI) -> Motion:
    """``motion`` on the DeepMimic humanoid.

    Parameters
    ----------
    motion : Motion, any skeleton with the joints ``joints`` names, y up
    joints : DeepMimic part (``pelvis``, ``chest``, ``neck``, ``head``, ``left_hip`` ... ``right_wrist``, the
        ``_toe`` of each foot) -> the source joint at it

    Returns
    -------
    Motion on ``DEEPMIMIC_HUMANOID``, the same frames and rate, rotations (T, 15, 4)
    """
    from processing import rotations as rot
    from processing.skeletons import DEEPMIMIC_HUMANOID as DM

    missing = sorted(set(joints.values()) - set(motion.skeleton.joint_names))
    if missing:
        raise ValueError(f"{motion.clip or 'motion'}: no joint(s) {missing} to retarget from")
    positions = motion.positions()

    def at(part: str) -> np.ndarray:
        return positions[:, motion.skeleton.joint_names.index(joints[part])]

    hips_right = at("right_hip") - at("left_hip")
    shoulders_right = at("right_shoulder") - at("left_shoulder")
    world = {"root": _frame(at("chest") - at("pelvis"), hips_right),
             "chest": _frame(at("neck") - at("chest"), shoulders_right),
             "neck": _frame(at("head") - at("neck"), shoulders_right)}
    for side in ("left", "right"):
        thigh, knee = _limb(at(f"{side}_knee") - at(f"{side}_hip"), at(f"{side}_ankle") - at(f"{side}_knee"),
                            hips_right, -1.0)
        world[f"{side}_hip"], world[f"{side}_knee"] = thigh, thigh @ _about_z(knee)
        axis = world[f"{side}_knee"][..., 2]
        foot = _frame(np.cross(axis, _unit(at(f"{side}_toe") - at(f"{side}_ankle"))), axis)
        world[f"{side}_ankle"] = foot @ _about_z(np.full(len(foot), FOOT_PITCH))
        arm, elbow = _limb(at(f"{side}_elbow") - at(f"{side}_shoulder"), at(f"{side}_wrist") - at(f"{side}_elbow"),
                           shoulders_right, 1.0)
        world[f"{side}_shoulder"], world[f"{side}_elbow"] = arm, arm @ _about_z(elbow)
        world[f"{side}_wrist"] = world[f"{side}_elbow"]
    local = np.stack([world[n] if p < 0 else np.swapaxes(world[DM.joint_names[p]], -1, -2) @ world[n]
                      for n, p in zip(DM.joint_names, DM.parents, strict=True)], axis=1)
    q = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_quat().reshape(len(positions), DM.n_joints, 4)
    q[:, np.asarray(DM.fixed)] = (0.0, 0.0, 0.0, 1.0)
    leg = float(sum(np.linalg.norm(DM.offsets[DM.index(j)]) for j in ("right_knee", "right_ankle")))
    source_leg = float(np.linalg.norm(at("right_knee") - at("right_hip"), axis=-1).mean()
                       + np.linalg.norm(at("right_ankle") - at("right_knee"), axis=-1).mean())
    return Motion(rotations=rot.unroll(rot.normalise(q), axis=0), translation=at("pelvis") * (leg / source_leg),
                  fps=motion.fps, skeleton=DM, source=motion.source, clip=f"retargeted {motion.clip}", loop=False)


def _write(data: Path, split: Path, n_clips: int, seed: int, out_dir: Path) -> list[str]:
    import processing
    from processing.datasets.native import save_native

    train = json.loads(split.read_text(encoding="utf-8"))["train"]
    if not 1 <= n_clips <= len(train):
        raise ValueError(f"--clips must be 1 to {len(train)} (the split's training part), got {n_clips}")
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in sorted(np.random.default_rng(seed).choice(len(train), size=n_clips, replace=False)):
        target = out_dir / (Path(train[i]).stem + ".npz")
        save_native(retarget(processing.load(str(data / train[i]))), target)
        paths.append(str(target))
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m research.retarget", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True, help="Bandai-Namco-Research-Motiondataset-2/data")
    parser.add_argument("--split", type=Path, required=True, help="its split (JSON); only 'train' is read")
    parser.add_argument("--clips", type=int, default=600, help="how many training clips to move (seeded draw)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out-dir", type=Path, required=True, help="where the retargeted .npz files go")
    parser.add_argument("--train", type=Path, help="also train preset default on them and write this .pt")
    args = parser.parse_args(argv)
    try:
        paths = _write(args.data, args.split, args.clips, args.seed, args.out_dir)
        print(f"retarget: {len(paths)} clips in {args.out_dir}")
        if args.train:
            from processing.splits import default_split
            from processing.training import checkpoint
            from processing.training.presets import preset
            from processing.training.train import train

            model, cfg, post = preset("default")
            split = default_split()
            # One copy per clip and epoch; the embedded clips named 64 times keep the preset's 64 copies.
            cfg = cfg.replace(train_clips=list(split["train"]) * cfg.noise_copies + paths,
                              validation_clips=list(split["validation"]), noise_copies=1)
            result = train(model, cfg, post_filter=post)
            checkpoint.save(args.train, result, post_filter=post)
            print(f"retarget: wrote {args.train}: {result.metrics['best_criterion']:.2f} against "
                  f"{result.metrics['initial_criterion']:.2f} untrained (validation MPJPE % + AAE %)")
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"retarget: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
