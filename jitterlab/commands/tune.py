"""`jitterlab tune`: the thesis's parameter analysis and the mean-error search, written as JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from jitterlab.commands._smoothing_args import add_case_arguments, case_config, noise_params
from jitterlab.project import project_file

HELP = ("Tune smoothing parameters on the training clips (thesis grid searches and a mean-error optimiser) "
        "and write the result JSON that `jitterlab evaluate` and `jitterlab build` read.")
DEFAULT_OUT = "models/tune.json"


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
    parser.add_argument("--out", default=str(project_file(DEFAULT_OUT)), help=f"result file (default: {DEFAULT_OUT})")


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from processing.evaluation import make_cases
    from processing.splits import default_split, resolve_clips
    from processing.tuning import tune
    from processing.tuning.search import SPACES

    methods = args.methods or list(SPACES)
    train_clips = resolve_clips(args.clips, seed=args.split_seed)
    val_clips = resolve_clips(args.validation_clips, seed=args.split_seed)
    overlap = sorted(set(train_clips) & set(val_clips))
    if overlap:
        raise ValueError(f"--clips and --validation-clips share {', '.join(overlap)}: validation must be unseen")
    params = noise_params(args.noise_param)
    train = make_cases(train_clips, args.noise, args.seeds, noise_params=params, tile_seconds=args.tile_seconds)
    val = make_cases(val_clips, args.noise, args.seeds, noise_params=params, tile_seconds=args.tile_seconds)
    config = {**case_config(args, train_clips), "validation_clips": val_clips,
              "split": default_split(args.split_seed).to_dict()}
    # disable=None: no bar when stderr is not a terminal (logs, CI)
    with tqdm(desc="tune", unit=" smoothings", file=sys.stderr, disable=True if args.no_progress else None,
              leave=False, mininterval=0.5) as bar:
        result = tune(train, val, methods=methods, weights=args.weights, config=config,
                      thesis_strategies=not args.no_thesis_strategies,
                      on_stage=bar.set_postfix_str, on_evaluation=bar.update)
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
