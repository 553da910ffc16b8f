"""A learned residual after the GCV spline: a prior of real motion, trained through the forward kinematics,
that takes the acceleration error below what the spline leaves. Round 19's lead for issue 25; since round 20
the network of the product's ``spline_prior`` filter (``processing/smoothing/prior.py``), which the DeepMimic
default ends in.

    python -m research.retarget --data DATASET-2/data --split research/bandai_dataset2_split.json \
        --clips 2612 --out-dir build/retarget
    python -m research.residual_prior train --retargeted build/retarget --half-rate --noise-seeds 2 \
        --embedded-seeds 40 --epochs 8 --width 16 --threads 1 --out build/prior.pt
    python -m research.residual_prior evaluate build/prior.pt [MORE.pt ...] --seeds 10 [--bandai-validation DIR]
    python -m research.residual_prior export build/prior.pt --out processing/models/deepmimic_prior.onnx \
        --licence "..."
    (round 19: ``train --bandai DATASET-2/data --split-file research/bandai_dataset2_split.json --clips 1200``)

``aae_budget`` shows that the AAE the shipped smoothers leave is mostly the real acceleration their spline takes
away, and that no per-channel choice of the spline's smoothing does better. Here a small per-channel network adds
a correction to the spline's output ``g``: a stack of dilated 1-D convolutions (:class:`Residual`) reads, for each
unrolled quaternion channel, the residual ``y - g`` and the spline's shape ``g - mean(g)``, both in units of the
residual's RMS (so the noise's level does not matter; :func:`processing.smoothing.prior.features`), and its
correction is scaled back. It is trained on windows of :data:`WINDOW` frames of the shipped pipeline's own input
(the checkpoint without its spline, so run removal and hold filling are the product's) with the loss taken *in
positions*: the joints' acceleration error plus ``--mpjpe-weight`` x their position error, through the forward
kinematics of each window's skeleton. Data: dataset-2's training clips (Bandai Namco, CC BY-NC 4.0) as they are
(``--bandai``, through ``bandai_lstm``'s pipeline) or moved onto the DeepMimic humanoid (``--retargeted``, the
output of ``research.retarget``, which reads the split's training part only; through the default's pipeline),
``--half-rate`` copies of half of them (faster motion per frame, as the 24-30 fps DeepMimic clips have), and
the embedded training clips (tiled to 5 s), ``--noise-seeds`` / ``--embedded-seeds`` seeded final-noise copies
of each; never a validation or test clip.

``evaluate`` prints, for the DeepMimic validation split (raw and tiled) and, when given, dataset-2 validation
clips, the spline's and the spline-plus-residual's % of the noise's MPJPE and AAE (given several networks, their
mean correction: :class:`Ensemble`) and their paired difference with its 95 % CI over clips x seeds
(``research.targets``). ``export`` writes the network as ONNX for ``spline_prior``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from processing import resources
from processing.motion import Motion
from research.residual_net import Ensemble, Residual, corrected, load_residual, quaternion_fk

__all__ = ["WINDOW", "Residual", "Ensemble", "load_residual", "corrected", "quaternion_fk", "rate_copies", "main"]

WINDOW = 64
_KEYS = ("F", "G", "X0", "TR", "OFF", "S")


def _features(y: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(2, T, C) features and the (C,) scale of channels ``y`` (T, C) and their spline ``g``: the product's
    (:func:`processing.smoothing.prior.features`), channel-last for cutting windows."""
    from processing.smoothing.prior import features

    f, scale = features(y, g)
    return f.transpose(1, 2, 0), scale


def _spline_input(clean: Motion, noisy: Motion, pipeline: tuple[str, float]) -> dict[str, Any]:
    """What the shipped pipeline's spline sees, its output, and the clean channels sign-aligned to it;
    ``pipeline``: the checkpoint without its spline and the spline's gamma (``aae_budget.without_spline``)."""
    from processing import rotations as rot
    from processing import smooth
    from processing.smoothing.gcv import gcv_spline

    no_filter, gamma = pipeline
    seen = smooth(noisy, "lstm", checkpoint=no_filter)
    q = rot.unroll(seen.rotations, axis=0)
    n = q.shape[0]
    y = q.reshape(n, -1)
    g = gcv_spline(y, seen.fps, gamma=gamma)
    f, scale = _features(y, g)
    x0 = clean.rotations * np.sign(np.sum(clean.rotations * q, axis=-1, keepdims=True))
    return {"seen": seen, "y": y, "F": f, "G": g, "X0": x0.reshape(n, -1), "S": scale}


def _windows(pairs: Iterable[tuple[Motion, Motion]], pipeline: tuple[str, float], stride: int) -> dict[str, Any]:
    """Windows of every (clean, noisy) pair, as tensors, and the skeleton's parents."""
    out: dict[str, list] = {k: [] for k in _KEYS}
    parents: list[int] = []
    for clean, noisy in pairs:
        s = _spline_input(clean, noisy, pipeline)
        parents = clean.skeleton.parents.tolist()
        for st in range(0, clean.n_frames - WINDOW + 1, stride):
            cut = slice(st, st + WINDOW)
            for k, v in (("F", s["F"][:, cut]), ("G", s["G"][cut]), ("X0", s["X0"][cut]),
                         ("TR", clean.translation[cut]), ("OFF", clean.skeleton.offsets), ("S", s["S"])):
                out[k].append(v)
    if not out["F"]:
        raise ValueError(f"no clip of at least {WINDOW} frames to train on")
    return {**{k: torch.from_numpy(np.array(v, dtype=np.float32)) for k, v in out.items()}, "parents": parents}


def _loss(net: Residual, d: dict[str, Any], idx: torch.Tensor, mpjpe_weight: float,
          teacher: torch.nn.Module | None = None) -> tuple[torch.Tensor, ...]:
    """The loss on windows ``idx`` against the clean pose, or with ``teacher`` against the teacher's output
    (distillation: a single network trained to give what a mean of networks gives)."""
    n, c = len(idx), d["F"].shape[-1]
    feats = d["F"][idx].permute(0, 3, 1, 2).reshape(-1, 2, WINDOW)

    def pose(model: torch.nn.Module) -> torch.Tensor:
        corr = model(feats).reshape(n, c, WINDOW).permute(0, 2, 1) * d["S"][idx][:, None, :]
        q = (d["G"][idx] + corr).reshape(n, WINDOW, c // 4, 4)
        return q / q.norm(dim=-1, keepdim=True)

    q = pose(net)
    if teacher is None:
        target = d["X0"][idx].reshape(q.shape)
    else:
        with torch.no_grad():
            target = pose(teacher)
    args = (d["TR"][idx], d["OFF"][idx], d["parents"])
    e = quaternion_fk(q, *args) - quaternion_fk(target, *args)
    acc = e[:, 2:] - 2.0 * e[:, 1:-1] + e[:, :-2]
    aae = torch.sqrt((acc ** 2).sum(-1) + 1e-12).mean()
    mpjpe = torch.sqrt((e ** 2).sum(-1) + 1e-12).mean()
    return aae + mpjpe_weight * mpjpe, aae, mpjpe


def _clip_sets(args: argparse.Namespace, folder: Path) -> list[tuple[list[Motion], tuple[str, float]]]:
    """The motion clips to train on, each list with the pipeline whose input it is: dataset-2's training clips
    (``--bandai``, the Bandai Namco skeleton's model) and clips retargeted onto the DeepMimic humanoid
    (``--retargeted``, the default's), with ``--half-rate`` (``--rates 2``) copies of every other clip of 128
    frames or more, and ``--rates K`` copies at 1/K of the frame rate (faster motion per frame) of those of 64 K
    frames or more."""
    from processing import load
    from processing.splits import dataset_files
    from research.aae_budget import without_spline

    rates = sorted(set(args.rates or []) | ({2} if args.half_rate else set()))
    if any(r < 2 for r in rates):
        raise ValueError(f"--rates must be integers of at least 2, got {args.rates}")
    found = []
    if args.bandai:
        if args.split_file is None:
            raise ValueError("--bandai needs --split-file (its 'train' list)")
        names = json.loads(args.split_file.read_text(encoding="utf-8"))["train"]
        chosen = np.random.default_rng(args.seed).choice(names, min(args.clips or len(names), len(names)),
                                                         replace=False)
        found.append(([load(str(args.bandai / f)) for f in chosen],
                      without_spline(resources.packaged("bandai_lstm.pt"), folder / "bandai")))
    if args.retargeted:
        files = dataset_files(str(args.retargeted))[: args.clips]
        found.append(([load(f) for f in files], without_spline(resources.packaged("deepmimic_lstm.pt"),
                                                               folder / "default")))
    if not found:
        raise ValueError("give --bandai or --retargeted (or both): clips to train on")
    return [(clips + rate_copies(clips, rates), pipe) for clips, pipe in found]


def rate_copies(clips: Sequence[Motion], rates: Iterable[int]) -> list[Motion]:
    """For each rate ``K``, every other clip of ``clips`` (the first, the third, ...) with every K-th frame at
    1/K of its frame rate: the same motion, K times faster per frame; only clips of at least ``K * WINDOW``
    frames, so that a copy still fills a window."""
    return [m.replace(rotations=m.rotations[::r], translation=m.translation[::r], fps=m.fps / r)
            for r in rates for m in clips[::2] if m.n_frames >= r * WINDOW]


def _training_sets(args: argparse.Namespace, folder: Path) -> list[dict[str, Any]]:
    from processing.evaluation.cases import prepare_clip
    from processing.noise import apply as apply_noise
    from processing.splits import default_split
    from research.aae_budget import without_spline

    sets = [_windows(((m, apply_noise(m, "final", seed=args.seed + 7919 * k + i))
                      for k in range(args.noise_seeds) for i, m in enumerate(clips)), pipe, WINDOW // 2)
            for clips, pipe in _clip_sets(args, folder)]
    if args.embedded_seeds:
        default = without_spline(resources.packaged("deepmimic_lstm.pt"), folder / "embedded")
        tiled = [prepare_clip(c, 5.0) for c in default_split().train]
        sets.append(_windows(((m, apply_noise(m, "final", seed=args.seed + 10_000 + 100 * i + k))
                              for i, m in enumerate(tiled) for k in range(args.embedded_seeds)), default, WINDOW))
    return sets


def train(args: argparse.Namespace) -> int:
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory(prefix="jitterlab-residual-") as tmp:
        sets = _training_sets(args, Path(tmp))
    net = load_residual(args.init)[0].train() if args.init else Residual(args.width)
    teacher = Ensemble([load_residual(p)[0] for p in args.teachers]) if args.teachers else None
    gen = torch.Generator().manual_seed(args.seed)
    parts = [torch.randperm(len(d["F"]), generator=gen) for d in sets]
    held = [p[: max(1, len(p) // 20)] for p in parts]  # windows held out of the updates, to watch the loss
    fit = [p[len(h):] for p, h in zip(parts, held, strict=True)]
    with torch.no_grad():
        start = [_loss(net, d, h, args.mpjpe_weight) for d, h in zip(sets, held, strict=True)]
    weight = [float(start[0][0] / s[0]) for s in start]  # each set's loss in units of the first's, untrained
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    steps = len(fit[0]) // args.batch + 1
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, 2e-3, total_steps=args.epochs * steps)
    t0 = time.perf_counter()
    for epoch in range(args.epochs):
        order = fit[0][torch.randperm(len(fit[0]), generator=gen)]
        for i in range(0, len(order), args.batch):
            loss = _loss(net, sets[0], order[i:i + args.batch], args.mpjpe_weight, teacher)[0]
            for d, f, w in zip(sets[1:], fit[1:], weight[1:], strict=True):
                pick = f[torch.randint(len(f), (args.batch // 2,), generator=gen)]
                loss = loss + w * _loss(net, d, pick, args.mpjpe_weight, teacher)[0]
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
        with torch.no_grad():
            now = [_loss(net, d, h, args.mpjpe_weight) for d, h in zip(sets, held, strict=True)]
        shares = [f"AAE {100 * float(n[1] / s[1]):.1f} % / MPJPE {100 * float(n[2] / s[2]):.1f} %"
                  for n, s in zip(now, start, strict=True)]
        print(f"epoch {epoch}, held-out windows, of the spline's: " + " | ".join(shares),
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"width": net.out.in_channels, "state": net.state_dict(),
                "args": {k: str(v) for k, v in vars(args).items()}}, args.out)
    print(f"wrote {args.out} ({sum(p.numel() for p in net.parameters())} weights)")
    return 0


def _case_rows(net: torch.nn.Module, clips: Sequence[str], seeds: Sequence[int], pipeline: tuple[str, float],
               tile: float) -> tuple[np.ndarray, np.ndarray]:
    """(cases, 4) rows as ``research.targets.case_table`` gives them, for the spline and the spline + residual."""
    from processing import rotations as rot
    from processing.evaluation.cases import make_cases, score_motion
    from processing.evaluation.conditions import conditions

    model, params = conditions()["final"]
    rows: list[list[list[float]]] = [[], []]
    for case in make_cases(list(clips), model, list(seeds), noise_params=params, tile_seconds=tile):
        s = _spline_input(case.clean, case.noisy, pipeline)
        n = case.clean.n_frames
        for k, channels in enumerate((s["G"], corrected(net, s["y"], s["G"]))):
            q = rot.normalise(channels.reshape(s["seen"].rotations.shape))
            sc = score_motion(s["seen"].replace(rotations=q), case)
            rows[k].append([sc.mpjpe * n, sc.aae * (n - 2), case.noise.mpjpe * n, case.noise.aae * (n - 2)])
    return np.array(rows[0]), np.array(rows[1])


def evaluate(args: argparse.Namespace) -> int:
    from processing.splits import dataset_files, default_split
    from research.aae_budget import without_spline
    from research.targets import _pct, paired_difference

    nets = [load_residual(path)[0] for path in args.model]
    net = nets[0] if len(nets) == 1 else Ensemble(nets)
    torch.set_num_threads(args.threads)
    print("| clips | tiling | spline MPJPE / AAE % | + residual MPJPE / AAE % | difference MPJPE [CI] | "
          "difference AAE [CI] |\n|---|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory(prefix="jitterlab-residual-") as tmp:
        runs = [("DeepMimic validation", list(default_split().validation), "deepmimic_lstm.pt", t)
                for t in ("raw", "tiled")]
        if args.bandai_validation:
            runs.append((f"{args.bandai_validation.name} (every file)", dataset_files(str(args.bandai_validation)),
                         "bandai_lstm.pt", "raw"))
        for label, clips, ckpt, tiling in runs:
            pipeline = without_spline(resources.packaged(ckpt), Path(tmp) / ckpt)
            spline, residual = _case_rows(net, clips, range(args.seeds), pipeline, 5.0 if tiling == "tiled" else 0.0)
            a, b = _pct(spline[None])[0], _pct(residual[None])[0]
            d, ci = paired_difference(residual, spline)
            print(f"| {label} | {tiling} | {a[0]:.1f} / {a[1]:.1f} | {b[0]:.1f} / {b[1]:.1f} | "
                  + " | ".join(f"{d[k]:+.2f} [{ci[k][0]:+.2f}, {ci[k][1]:+.2f}]" for k in range(2)) + " |",
                  flush=True)
    return 0


def export(args: argparse.Namespace) -> int:
    """Write a trained residual as the ONNX network of the product's ``spline_prior`` filter, its training
    command's arguments and its data's licence in the file's metadata (key ``jitterlab``)."""
    import warnings

    import onnx

    from processing.training.export import OPSET

    net, saved = load_residual(args.model)
    with warnings.catch_warnings():  # the TorchScript exporter's deprecation; tests compare the graph with torch
        warnings.simplefilter("ignore")
        torch.onnx.export(net, (torch.zeros(2, 2, WINDOW),), str(args.out), input_names=["features"],
                          output_names=["correction"], opset_version=OPSET, dynamo=False,
                          dynamic_axes={"features": {0: "channels", 2: "frames"},
                                        "correction": {0: "channels", 1: "frames"}})
    model = onnx.load(str(args.out))
    meta = {"format": "jitterlab-spline-prior/1", "weights": sum(p.numel() for p in net.parameters()),
            "training": saved.get("args", {}), "licence": args.licence}
    onnx.helper.set_model_props(model, {"jitterlab": json.dumps(meta, sort_keys=True)})
    onnx.save(model, str(args.out))
    print(f"wrote {args.out}")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m research.residual_prior", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train the residual on dataset-2's and the embedded training clips")
    t.add_argument("--bandai", type=Path, help="Bandai-Namco-Research-Motiondataset-2/data")
    t.add_argument("--split-file", type=Path, help="its split (only 'train' is read)")
    t.add_argument("--retargeted", type=Path,
                   help="a folder of clips moved onto the DeepMimic humanoid (`python -m research.retarget`)")
    t.add_argument("--clips", type=int, help="at most this many clips of each (dataset-2: a seeded draw)")
    t.add_argument("--half-rate", action="store_true", help="also every other clip at half its frame rate")
    t.add_argument("--rates", type=int, nargs="+", metavar="K",
                   help="also every other clip at 1/K of its frame rate, for each K (2: as --half-rate)")
    t.add_argument("--noise-seeds", type=int, default=1, help="noisy copies of each of those clips")
    t.add_argument("--embedded-seeds", type=int, default=20, help="noisy copies of each embedded training clip")
    t.add_argument("--epochs", type=int, default=12)
    t.add_argument("--batch", type=int, default=32)
    t.add_argument("--width", type=int, default=32)
    t.add_argument("--mpjpe-weight", type=float, default=0.1)
    t.add_argument("--init", type=Path, help="start from this trained residual (its width) instead of zero")
    t.add_argument("--teachers", type=Path, nargs="+", metavar="PRIOR.pt",
                   help="learn the mean correction of these trained residuals instead of the clean pose")
    t.add_argument("--seed", type=int, default=1000)
    t.add_argument("--threads", type=int, default=2)
    t.add_argument("--out", type=Path, required=True)
    e = sub.add_parser("evaluate", help="the spline against spline + residual on validation clips")
    e.add_argument("model", type=Path, nargs="+", help="a trained residual, or several: their mean correction")
    e.add_argument("--seeds", type=int, default=10)
    e.add_argument("--bandai-validation", type=Path, help="a folder of dataset-2 validation clips")
    e.add_argument("--threads", type=int, default=1)
    x = sub.add_parser("export", help="write a trained residual as the spline_prior filter's ONNX network")
    x.add_argument("model", type=Path)
    x.add_argument("--out", type=Path, required=True)
    x.add_argument("--licence", required=True, help="the licence of the data it learned from, recorded in the file")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return {"train": train, "evaluate": evaluate, "export": export}[args.command](args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"residual_prior: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
