"""`jitterlab train-lstm`: train an LSTM smoother and write its .pt checkpoint."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

HELP = "train an LSTM smoother (thesis model or jitterlab's default) and write a .pt checkpoint"

_PRESETS = ("default", "smpl", "any", "conv", "perjoint", "thesis")  # processing.training.presets.PRESETS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, type=Path, help="checkpoint to write (.pt)")
    parser.add_argument("--default", action="store_true",
                        help="train the default DeepMimic-humanoid model (models/README.md); other options refine it")
    parser.add_argument("--preset", choices=_PRESETS, default=None,
                        help="start from jitterlab's default DeepMimic model, its SMPL twin (trained on the embedded "
                             "clips retargeted to SMPL), the any-skeleton model (any: --clips DIR adds a folder of "
                             "motion-capture files to its embedded and SMPL clips), the previous defaults (conv, "
                             "perjoint), or the thesis's (causal, axis-angle, 2 x 330)")
    parser.add_argument("--config", type=Path, help="YAML file with `model:`, `train:` and `post_filter:` sections")
    parser.add_argument("--train-clips", nargs="+", metavar="CLIP",
                        help="clip names or .npz/.txt paths to train on (default: the embedded split's train)")
    parser.add_argument("--validation-clips", nargs="+", metavar="CLIP", help="clips for early stopping and metrics")
    parser.add_argument("--clips", metavar="DIR_OR_GLOB",
                        help="a dataset folder or glob of motion files: train on its train part, validate on its "
                             "validation part (training streamed in shards of clips; with --preset any, added to "
                             "the preset's clips)")
    parser.add_argument("--split-file", metavar="FILE", help="with --clips: the split as JSON (as for evaluate)")
    parser.add_argument("--split-seed", type=int, default=0, help="with --clips: seed of the 60/20/20 rule (0)")
    parser.add_argument("--seed", type=int, help="random seed (default 0)")
    parser.add_argument("--epochs", type=int, help="most epochs")
    parser.add_argument("--patience", type=int,
                        help="stop after this many epochs without a better validation criterion")
    parser.add_argument("--seq-len", type=int, help="frames per window")
    parser.add_argument("--acc-weight", type=float, help="weight of the acceleration term of the loss")
    parser.add_argument("--hidden-size", type=int, help="LSTM hidden size")
    parser.add_argument("--noise", help="noise model for training pairs (initial, final, dropout)")
    parser.add_argument("--init", metavar="CKPT",
                        help="start from this checkpoint's weights (.pt of the same network), e.g. to train the "
                             "any-skeleton model further on your own skeleton's clips")
    parser.add_argument("--threads", type=int,
                        help="torch CPU threads (default 1: faster than 2 on a shared 2-core machine)")
    parser.add_argument("--post-filter", metavar="METHOD",
                        help="a smoothing method run after the network (the hybrid), e.g. gaussian; 'none' for none")
    parser.add_argument("--grid", action="store_true",
                        help="the thesis's search (3.4.4): train every --seq-lens x --acc-weights model, keep the best "
                             "for MPJPE at --out and the best for AAE at --out-aae")
    parser.add_argument("--seq-lens", type=int, nargs="+", metavar="N", help="grid values of seq_len (default 5 10 20)")
    parser.add_argument("--acc-weights", type=float, nargs="+", metavar="W",
                        help="grid values of acc_weight (default 0.25 0.75)")
    parser.add_argument("--out-aae", type=Path, help="with --grid: where the best model for AAE goes "
                                                     "(default: --out with _aae before .pt)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _load_yaml(path: Path) -> dict[str, Any]:
    import yaml

    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such config file") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if data is None:
        return {}
    if not isinstance(data, dict) or set(data) - {"preset", "model", "train", "post_filter"}:
        raise ValueError(f"{path}: expected a mapping with keys preset, model, train, post_filter")
    return data


def resolve_configs(args: argparse.Namespace) -> tuple[Any, Any, dict[str, Any] | None]:
    """(ModelConfig, TrainConfig, post_filter) from the preset, then the YAML file, then the options."""
    from processing.smoothing.lstm.config import ModelConfig
    from processing.training.config import TrainConfig
    from processing.training.presets import preset

    file = _load_yaml(args.config) if args.config else {}
    if args.default and (args.preset not in (None, "default") or args.config):
        raise ValueError("--default trains the default model; it cannot be combined with --preset or --config")
    preset_name = args.preset or file.get("preset") or "default"
    model, train, post = preset(preset_name)
    where = str(args.config) if args.config else "config"
    model = ModelConfig.from_dict({**model.to_dict(), **file.get("model", {})}, where=f"{where}: model")
    train_d = {**train.to_dict(), **file.get("train", {})}
    post = file.get("post_filter", post)
    options = {"train_clips": args.train_clips, "validation_clips": args.validation_clips, "seed": args.seed,
               "epochs": args.epochs, "patience": args.patience, "acc_weight": args.acc_weight,
               "threads": args.threads, "init": args.init}
    train_d.update({k: v for k, v in options.items() if v is not None})
    if args.clips is not None:  # a dataset folder or glob: its split's train and validation parts
        if args.train_clips or args.validation_clips:
            raise ValueError("give --clips DIR or --train-clips/--validation-clips, not both")
        from processing.splits import training_parts

        parts = training_parts(args.clips, args.split_file, args.split_seed)
        if model.any_skeleton:  # the folder's clips join the preset's (embedded clips, SMPL retargets)
            parts = (list(train_d["train_clips"]) + parts[0], list(train_d["validation_clips"]) + parts[1])
        train_d["train_clips"], train_d["validation_clips"] = parts
    elif args.split_file is not None:
        raise ValueError("--split-file needs --clips to be one dataset folder or glob")
    if args.noise is not None:
        train_d["noise"] = {"model": args.noise, "params": {}}
    train = TrainConfig.from_dict(train_d, where=f"{where}: train")
    model_options = {"seq_len": args.seq_len, "hidden_size": args.hidden_size}
    model = ModelConfig.from_dict({**model.to_dict(), **{k: v for k, v in model_options.items() if v is not None}})
    if args.post_filter is not None:
        post = None if args.post_filter == "none" else {"method": args.post_filter, "params": {}}
    if post is not None and (not isinstance(post, dict) or not isinstance(post.get("method"), str)):
        raise ValueError(f"{where}: post_filter must be null or a mapping with a 'method' name, got {post!r}")
    return model, train, post


def _bar(args: argparse.Namespace, total: int, desc: str) -> Any:
    import sys

    from tqdm import tqdm

    return tqdm(total=total, unit="epoch", file=sys.stderr, disable=args.quiet, desc=desc, dynamic_ncols=True)


def _summary(path: Path, result: Any) -> str:
    from processing.training.train import describe

    info = describe(result)
    line = (f"wrote {path}: {info['epochs']} epochs (best {info['best_epoch']}) in {info['seconds']} s; validation "
            f"MPJPE {info['mpjpe_left_pct']}% and AAE {info['aae_left_pct']}% of the noise left")
    m = result.metrics
    if "hybrid_mpjpe_left_pct" in m:
        line += f"; with the post filter {m['hybrid_mpjpe_left_pct']:.2f}% and {m['hybrid_aae_left_pct']:.2f}%"
    return line


def _run_grid(args: argparse.Namespace, model: Any, train_cfg: Any, post: Any) -> int:
    from processing.training import checkpoint, grid

    seq_lens = args.seq_lens or grid.DEFAULT_SEQ_LENS
    acc_weights = args.acc_weights or grid.DEFAULT_ACC_WEIGHTS
    out_aae = args.out_aae or args.out.with_name(args.out.stem + "_aae.pt")
    if out_aae.suffix != ".pt":
        raise ValueError(f"--out-aae must end in .pt, got {str(out_aae)!r}")
    n = len(seq_lens) * len(acc_weights)
    bar = _bar(args, n * train_cfg.epochs, "grid")
    current = [-1]

    def progress(i: int, total: int, r: Any) -> None:
        if i != current[0]:
            current[0] = i
            bar.reset(total=n * train_cfg.epochs)
            bar.update(i * train_cfg.epochs)  # early stopping skips epochs; count whole models done
        bar.set_postfix_str(f"model {i + 1}/{total} epoch {r.epoch} val {r.validation_loss:.3g}")
        bar.update(1)

    try:
        found = grid.search(model, train_cfg, seq_lens, acc_weights, progress=progress)
    finally:
        bar.close()
    print("seq_len  acc_weight  epochs  MPJPE % of noise  AAE % of noise   (validation clips)")
    for row in found.table():
        print(f"{row['seq_len']:7d}  {row['acc_weight']:10.2f}  {row['epochs']:6d}  {row['mpjpe_left_pct']:16.2f}"
              f"  {row['aae_left_pct']:14.2f}")
    print(_summary(checkpoint.save(args.out, found.best_mpjpe, post_filter=post), found.best_mpjpe))
    print(_summary(checkpoint.save(out_aae, found.best_aae, post_filter=post), found.best_aae))
    return 0


def run(args: argparse.Namespace) -> int:
    from processing.training import checkpoint
    from processing.training.epochs import resolve_split
    from processing.training.train import train

    if args.out.suffix != ".pt":
        raise ValueError(f"--out must end in .pt, got {str(args.out)!r}")
    model, train_cfg, post = resolve_configs(args)
    resolve_split(train_cfg)  # a half-given split fails before the progress bar starts
    if post is not None:
        from processing.smoothing import get

        get(post["method"])  # an unknown filter fails now, not after training
    if args.grid:
        return _run_grid(args, model, train_cfg, post)
    bar = _bar(args, train_cfg.epochs, "train-lstm")

    def progress(r: Any) -> None:
        bar.set_postfix_str(f"train {r.train_loss:.3g} val {r.validation_loss:.3g} "
                            f"criterion {r.criterion:.4g} best {r.best_criterion:.4g}")
        bar.update(1)

    try:
        result = train(model, train_cfg, progress=progress, post_filter=post)
    finally:
        bar.close()
    print(_summary(checkpoint.save(args.out, result, post_filter=post), result))
    return 0
