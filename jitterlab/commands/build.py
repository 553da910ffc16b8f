"""`jitterlab build CONFIG --out DIR`: a survey config to a bundle of glTF characters."""

from __future__ import annotations

import argparse

HELP = "build a survey's stimuli (.glb characters, manifest.json, key.json) from its YAML config"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="survey config, e.g. survey_configs/demo.yaml")
    parser.add_argument("--out", metavar="DIR", help="bundle folder to write, e.g. build/demo (not with --check)")
    parser.add_argument("--no-cache", action="store_true", help="rebuild every stimulus (ignore DIR/.cache)")
    parser.add_argument("--check", action="store_true", help="only validate the config; write nothing")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import time

    from processing.stimuli import build_bundle, load_config

    if args.out is None and not args.check:
        # ValueError, not UserError: the CLI prints either as one line, and this works under `python -m` too
        raise ValueError("--out DIR is required (or --check to only validate the config)")
    started = time.perf_counter()
    plan = load_config(args.config)
    n_sets = len(plan.all_sets())
    if args.check:
        print(f"{args.config}: ok ({n_sets} sets, {sum(len(s.variants) for s in plan.all_sets())} stimuli)")
        return 0
    result = build_bundle(plan, args.out, progress=not args.quiet, cache=not args.no_cache)
    print(
        f"wrote {result.n_stimuli} stimuli in {n_sets} sets to {result.out} "
        f"({result.bytes_total / 1e6:.1f} MB, {result.n_cached} from cache) in {time.perf_counter() - started:.1f} s"
    )
    return 0
