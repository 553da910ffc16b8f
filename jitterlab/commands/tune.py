"""`jitterlab tune`: the thesis's parameter analysis and the mean-error search, written as JSON."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from jitterlab.commands._smoothing_args import add_case_arguments, case_config, noise_params, resolve_cases

HELP = ("Tune smoothing parameters on the training clips (thesis grid searches and a mean-error optimiser) "
        "and write the result JSON that `jitterlab evaluate` and `jitterlab build` read.")
DEFAULT_OUT = "tune.json"  # in a checkout, --out processing/models/tune.json updates the shipped one


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_case_arguments(parser, clips="train", seeds=[0])
    parser.add_argument("--validation-clips", nargs="+", default=["validation"], metavar="CLIP",
                        help="clips that score the chosen parameters (default: the validation split)")
    parser.add_argument("--methods", nargs="+", default=None, metavar="METHOD",
                        help="methods to tune (default: all classical methods)")
    parser.add_argument("--weights", nargs="+", type=float, default=[0.75, 0.5, 0.25], metavar="W",
                        help="weights w of MPJPE in w MPJPE + (1 - w) AAE (default: 0.75 0.5 0.25)")
    parser.add_argument("--no-thesis-strategies", action="store_true",
                        help="skip the thesis's standard and adaptive grid searches")
    parser.add_argument("--out", default=DEFAULT_OUT,
                        help=f"result file (default: {DEFAULT_OUT} in the current folder)")


def run(args: argparse.Namespace) -> int:
    from processing.evaluation.engine import Engine, Progress
    from processing.evaluation.stream import CaseSet, NoiseSpec
    from processing.splits import default_split, is_dataset
    from processing.tuning import tune
    from processing.tuning.search import SPACES

    methods = args.methods or list(SPACES)
    train_clips, dataset = resolve_cases(args, args.clips, "train")
    if dataset is not None and args.validation_clips == ["validation"]:
        val_clips, _ = resolve_cases(args, args.clips, "validation")  # the same dataset's validation part
    else:
        if len(args.validation_clips) == 1 and is_dataset(args.validation_clips[0]):
            raise ValueError("--validation-clips takes clips; a dataset's validation part comes with --clips DIR")
        val_clips, _ = resolve_cases(args, args.validation_clips, "validation")
    overlap = sorted(set(train_clips) & set(val_clips))
    if overlap:
        raise ValueError(f"--clips and --validation-clips share {', '.join(overlap[:5])}: validation must be unseen")
    spec = NoiseSpec.of(args.noise, noise_params(args.noise_param), args.tile_seconds)
    train = CaseSet(tuple(train_clips), tuple(args.seeds), spec)
    val = CaseSet(tuple(val_clips), tuple(args.seeds), spec)
    config = {**case_config(args, train_clips, dataset), "validation_clips": val_clips}
    if dataset is None:
        config["split"] = default_split(args.split_seed).to_dict()
    engine = Engine(args.workers, args.scheduler)
    progress = Progress("tune", len(train), enabled=not args.no_progress)
    try:
        with engine:
            result = tune(train, val, methods=methods, weights=args.weights, config=config,
                          thesis_strategies=not args.no_thesis_strategies, engine=engine, progress=progress,
                          on_stage=lambda s: progress.bar.set_description_str(f"tune: {s}"))
    finally:
        progress.close()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    _print_summary(result)
    print(f"wrote {out}")
    return 0


def _print_summary(result: dict) -> None:
    head = f"{'method':<12}{'w':>5}  {'search':<14}{'train MPJPE%':>13}{'AAE%':>8}{'valid MPJPE%':>14}{'AAE%':>8}"
    print(head + "  params")
    for method, by_weight in result["results"].items():
        for w, entry in by_weight.items():
            for strategy, e in entry.items():
                tr, va = e["train"], e["validation"]
                va_m = f"{va['mpjpe_pct']:>14.2f}{va['aae_pct']:>8.2f}" if va else f"{'(invalid)':>22}"
                params = ", ".join(f"{k}={v}" for k, v in e["params"].items())
                row = f"{method:<12}{w:>5}  {strategy:<14}{tr['mpjpe_pct']:>13.2f}{tr['aae_pct']:>8.2f}{va_m}"
                print(f"{row}  {params}")
