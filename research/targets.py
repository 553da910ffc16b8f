"""The default learned smoother against its targets: % of the noise's error left, with 95 % CIs, per condition.

    python -m research.targets [--skeleton deepmimic_humanoid] [--seeds 20] [--out FILE.md]
    python -m research.targets --sets --clips DATASET-1/data --tile raw --checkpoint bandai_lstm.onnx \
        --also thesis=thesis.pt --conditions final "preset 3dpw-spin"

For each clip set (the test split; clips no model, tuning or selection saw: pybullet's five walker clips for
the DeepMimic humanoid, the BEDLAM fixture when given with ``--bedlam``) and each noise condition (the final
model, the initial model, lost frames, jitter twice as strong, distortion sd 0.5), every case is one clip and
one noise seed (looping clips tiled to 5 s, as ``jitterlab evaluate`` does, with ``--tile tiled``; as they
are with ``--tile raw``). ``--clips DIR`` adds every motion file of a folder (a BVH dataset) as a set;
``--also NAME=CKPT`` adds more learned smoothers, each its own row against the same filters and cases; the
fitted noise presets are conditions too (``"preset 3dpw-spin"``). A method's figure is the
frame-weighted % of the noise's MPJPE (and AAE) left over all cases; its 95 % CI is the percentile bootstrap over
cases (``scipy.stats.bootstrap``, 2000 resamples, seeded), so clips and seeds both vary. "best filter" is, per
condition and measure, the lowest of the tuned filters (every method and weight of ``models/tune.json``), and
"learned - best" is the paired difference (the same resampled cases for both), with its CI. ``--baseline CKPT``
adds the paired difference of the learned smoother and another checkpoint (a previous default, say:
``git show REV:models/deepmimic_lstm.onnx > old.onnx``) on the same cases.

Targets (the final model): MPJPE <= 75 %, AAE <= 10 %; every condition: learned - best filter <= 1 point.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from processing import resources
from processing.evaluation.conditions import CONDITIONS
from processing.motion import Motion

__all__ = ["case_table", "summarise", "deepmimic_sets", "paired_difference", "main"]

_WALKER = ("0walk_forward", "turn_left0", "turn_left1", "turn_right0", "turn_right1")


def _filters(tune_path: Path) -> dict[str, Callable[[Motion], Motion]]:
    from processing import smooth

    results = json.loads(tune_path.read_text(encoding="utf-8"))["results"]
    from functools import partial

    out: dict[str, Callable[[Motion], Motion]] = {}
    for method, by_weight in results.items():
        for weight, r in by_weight.items():
            out[f"{method} w={weight}"] = partial(smooth, method=method, **r["mean_error"]["params"])
    return out


def case_table(clips: Sequence[str], seeds: Sequence[int], methods: dict[str, Callable[[Motion], Motion]],
               model: str, params: dict[str, Any], tile_seconds: float | None = None) -> dict[str, np.ndarray]:
    """Per method, an array (cases, 4): its MPJPE and AAE, and the noise's, per case (clip-major)."""
    from processing.evaluation.cases import DEFAULT_TILE_SECONDS, make_cases, score_motion

    cases = make_cases(list(clips), model, list(seeds), noise_params=params,
                       tile_seconds=DEFAULT_TILE_SECONDS if tile_seconds is None else tile_seconds)
    table = {}
    for name, fn in methods.items():
        rows = []
        for c in cases:
            s = score_motion(fn(c.noisy), c)
            rows.append((s.mpjpe * s.n_frames, s.aae * (s.n_frames - 2), c.noise.mpjpe * s.n_frames,
                         c.noise.aae * (s.n_frames - 2)))
        table[name] = np.array(rows)
    return table


def _pct(rows: np.ndarray, axis: int = -1) -> np.ndarray:
    return 100 * np.stack([rows[..., 0].sum(axis) / rows[..., 2].sum(axis),
                           rows[..., 1].sum(axis) / rows[..., 3].sum(axis)], axis=-1)


def _ci(stat: Callable[[np.ndarray], np.ndarray], n: int, seed: int = 0) -> np.ndarray:
    """(2 measures, 2 bounds) percentile-bootstrap 95 % CI of ``stat`` over the case indices."""
    from scipy.stats import bootstrap

    res = bootstrap((np.arange(n),), lambda i: stat(i.astype(np.int64)).T, vectorized=False, n_resamples=2000,
                    method="percentile", random_state=np.random.default_rng(seed))
    return np.stack([res.confidence_interval.low, res.confidence_interval.high], axis=-1)


def deepmimic_sets() -> dict[str, list[str]]:
    """The DeepMimic humanoid's clip sets: the test split, and pybullet's walker clips (never seen by any model,
    tuning or choice)."""
    import pybullet_data

    from processing.splits import default_split

    walker = Path(pybullet_data.getDataPath()) / "data" / "motions" / "walker"
    return {"test split": list(default_split()["test"]),
            "unseen (pybullet walker)": [str(walker / f"{w}.txt") for w in _WALKER]}


def paired_difference(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``a`` minus ``b`` in % of the noise's MPJPE and AAE over the same cases (arrays (cases, 4) as
    :func:`case_table` gives), and its (2 measures, 2 bounds) 95 % CI, both resampled together."""
    if a.shape != b.shape:
        raise ValueError(f"a and b must hold the same cases, got shapes {a.shape} and {b.shape}")
    return _pct(a[None])[0] - _pct(b[None])[0], _ci(lambda i: _pct(a[i][None])[0] - _pct(b[i][None])[0], len(a))


def summarise(table: dict[str, np.ndarray], learned: str) -> dict[str, dict[str, Any]]:
    """Figures and CIs of ``learned`` and of the best filter per measure, and their paired difference."""
    n = len(table[learned])
    filters = [k for k in table if k != learned]
    pct = {k: _pct(v[None])[0] for k, v in table.items()}
    best = [min(filters, key=lambda k: pct[k][i]) for i in range(2)]
    out: dict[str, dict[str, Any]] = {"learned": {"pct": pct[learned],
                                                       "ci": _ci(lambda i: _pct(table[learned][i][None])[0], n)}}
    for i, measure in enumerate(("mpjpe", "aae")):
        b = best[i]

        def diff(idx: np.ndarray, b: str = b, i: int = i) -> np.ndarray:
            d = _pct(table[learned][idx][None])[0] - _pct(table[b][idx][None])[0]
            return np.array([d[i], d[i]])

        out[f"best_{measure}"] = {"method": b, "pct": pct[b][i], "diff": pct[learned][i] - pct[b][i],
                                  "diff_ci": _ci(diff, n)[0]}
    return out


def _sets(args: argparse.Namespace) -> dict[str, list[str]]:
    """The clip sets asked for: the skeleton's test split and unseen clips, and ``--clips`` folders."""
    from processing.splits import dataset_files, default_split

    sets: dict[str, list[str]] = {}
    if args.skeleton == "deepmimic_humanoid":
        sets = {**deepmimic_sets(), "validation split": list(default_split()["validation"])}
    else:
        sets = {"test split (retargeted)": ["smpl:" + c for c in default_split()["test"]],
                "validation split (retargeted)": ["smpl:" + c for c in default_split()["validation"]]}
        if args.bedlam:
            sets["unseen (BEDLAM fixture)"] = [str(args.bedlam)]
    sets = {k: v for k, v in sets.items() if k.split()[0] in args.sets}
    for spec in args.clips or []:
        sets[f"clips {Path(spec).name or spec} (every file)"] = dataset_files(spec)
    return sets


def _row(set_name: str, tile: str, cond: str, name: str, s: dict[str, dict[str, Any]]) -> str:
    lr, ci = s["learned"]["pct"], s["learned"]["ci"]
    bm, ba = s["best_mpjpe"], s["best_aae"]
    return (f"| {set_name} | {tile} | {cond} | {name} | {lr[0]:.1f} [{ci[0][0]:.1f}, {ci[0][1]:.1f}] | "
            f"{lr[1]:.1f} [{ci[1][0]:.1f}, {ci[1][1]:.1f}] | {bm['pct']:.1f} ({bm['method']}) | "
            f"{bm['diff']:+.1f} [{bm['diff_ci'][0]:+.1f}, {bm['diff_ci'][1]:+.1f}] | "
            f"{ba['pct']:.1f} ({ba['method']}) | "
            f"{ba['diff']:+.1f} [{ba['diff_ci'][0]:+.1f}, {ba['diff_ci'][1]:+.1f}] |")


def _parser() -> argparse.ArgumentParser:
    from processing.evaluation.conditions import conditions

    parser = argparse.ArgumentParser(prog="python -m research.targets", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--skeleton", default="deepmimic_humanoid", choices=["deepmimic_humanoid", "smpl22"])
    parser.add_argument("--seeds", type=int, default=20, help="noise seeds 0 .. N-1 per clip")
    parser.add_argument("--checkpoint", default="auto", help="the learned smoother (default: the skeleton's)")
    parser.add_argument("--also", nargs="+", default=[], metavar="NAME=CKPT",
                        help="more learned smoothers, each a row of its own beside the same filters and cases")
    parser.add_argument("--tune", type=Path, default=resources.packaged("tune.json"))
    parser.add_argument("--bedlam", type=Path, help="a BEDLAM SMPL-X .npz to evaluate the SMPL model on")
    parser.add_argument("--conditions", nargs="+", default=list(CONDITIONS), choices=list(conditions()))
    parser.add_argument("--sets", nargs="*", default=["test", "unseen"], choices=["test", "unseen", "validation"],
                        help="clip sets: the test split, clips never seen (walker / BEDLAM), the validation split "
                             "(for choices: which model 'auto' picks); none with --clips only")
    parser.add_argument("--clips", nargs="+", metavar="DIR_OR_GLOB",
                        help="also every motion file of these folders or globs (a set each), e.g. a BVH dataset")
    parser.add_argument("--tile", nargs="+", default=["tiled"], choices=["raw", "tiled"],
                        help="raw: clips as they are; tiled: looping clips tiled to 5 s (as `jitterlab evaluate`)")
    parser.add_argument("--baseline", help="another checkpoint (.onnx or .pt): adds learned - baseline, paired")
    parser.add_argument("--out", type=Path, help="also write the Markdown table here")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from functools import partial

    from processing import smooth
    from processing.evaluation.cases import DEFAULT_TILE_SECONDS
    from processing.evaluation.conditions import conditions

    learned = {"learned": args.checkpoint, **dict(a.split("=", 1) for a in args.also)}
    methods: dict[str, Callable[[Motion], Motion]] = {
        name: partial(smooth, method="lstm", checkpoint=ckpt) for name, ckpt in learned.items()}
    methods.update(_filters(args.tune))
    extra = ""
    if args.baseline:
        methods["baseline"] = lambda m: smooth(m, "lstm", checkpoint=args.baseline)
        extra = " learned - baseline, MPJPE [CI] | learned - baseline, AAE [CI] |"
    lines = ["| clips | tiling | noise | model | MPJPE % [95 % CI] | AAE % [95 % CI] | best filter MPJPE % | "
             "model - best, MPJPE [CI] | best filter AAE % | model - best, AAE [CI] |" + extra,
             "|---|---|---|---|---:|---:|---:|---:|---:|---:|" + ("---:|---:|" if extra else "")]
    seeds = list(range(args.seeds))
    every = conditions()
    try:
        for set_name, names in _sets(args).items():
            clips = _smpl_files(names) if names[0].startswith("smpl:") else names
            for tile, cond in ((t, c) for t in args.tile for c in args.conditions):
                model, params = every[cond]
                table = case_table(clips, seeds, methods, model, params,
                                   tile_seconds=DEFAULT_TILE_SECONDS if tile == "tiled" else 0.0)
                baseline = table.pop("baseline", None)
                rows = {name: table.pop(name) for name in learned}
                for name, cases in rows.items():
                    line = _row(set_name, tile, cond, name, summarise({**table, "learned": cases}, "learned"))
                    if baseline is not None and name == "learned":
                        d, dci = paired_difference(cases, baseline)
                        line += "".join(f" {d[k]:+.2f} [{dci[k][0]:+.2f}, {dci[k][1]:+.2f}] |" for k in range(2))
                    print(line if len(lines) > 2 else "\n".join([*lines, line]), flush=True)
                    lines.append(line)
    except (ValueError, FileNotFoundError) as exc:
        print(f"targets: error: {exc}", file=sys.stderr)
        return 2
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return 0


def _smpl_files(names: list[str]) -> list[str]:
    """Retargeted clips saved as native files (make_cases loads clips by name or path), in a temporary folder."""
    import tempfile

    from processing.training.smpl_data import load_smpl

    folder = Path(tempfile.mkdtemp(prefix="jitterlab-smpl-"))
    return [str(load_smpl(n).save(folder / (n.split("/")[-1] + ".npz"))) for n in names]


if __name__ == "__main__":
    sys.exit(main())
