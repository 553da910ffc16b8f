"""`jitterlab datasets`: the embedded clips."""

from __future__ import annotations

import argparse
import json

HELP = "List the embedded motion clips (name, frames, fps, seconds, looping) and the default data split."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--split-seed", type=int, default=0, help="seed of the train/validation/test split")


def run(args: argparse.Namespace) -> int:
    import processing
    from processing.splits import default_split

    split = default_split(args.split_seed)
    role = {c: name for name in ("train", "validation", "test") for c in split[name]}
    rows = []
    for name in processing.embedded_clips():
        m = processing.load(name)
        rows.append(
            {"name": name, "frames": m.n_frames, "fps": m.fps, "seconds": round(m.duration, 3),
             "loop": m.loop, "joints": m.n_joints, "split": role.get(name, "")}
        )
    if args.json:
        print(json.dumps({"clips": rows, "split": split.to_dict()}, indent=2))
        return 0
    print(f"{'clip':<26}{'frames':>7}{'fps':>7}{'seconds':>9}  {'loop':<5} split (seed {args.split_seed})")
    for r in rows:
        print(f"{r['name']:<26}{r['frames']:>7}{r['fps']:>7g}{r['seconds']:>9.2f}  {'yes' if r['loop'] else 'no':<5} "
              f"{r['split']}")
    print(f"{len(rows)} clips, DeepMimic humanoid skeleton ({rows[0]['joints']} joints), from the pybullet package")
    return 0
