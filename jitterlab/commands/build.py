"""`jitterlab build CONFIG --out DIR`: a survey config to a bundle of glTF characters."""

from __future__ import annotations

import argparse

HELP = "build a survey's stimuli (.glb characters, manifest.json, key.json) from its YAML config"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="survey config, e.g. survey_configs/demo.yaml")
    parser.add_argument("--out", metavar="DIR", help="bundle folder to write, e.g. build/demo (not with --check)")
    parser.add_argument("--no-cache", action="store_true", help="rebuild every stimulus (ignore DIR/.cache)")
    parser.add_argument("--check", action="store_true",
                        help="only validate the config and report every problem at once; write nothing")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import time

    from processing.stimuli import build_bundle, load_config

    if args.out is None and not args.check:
        # ValueError, not UserError: the CLI prints either as one line, and this works under `python -m` too
        raise ValueError("--out DIR is required (or --check to only validate the config)")
    started = time.perf_counter()
    if args.check:
        return _check(args.config)
    plan = load_config(args.config)
    n_sets = len(plan.all_sets())
    result = build_bundle(plan, args.out, progress=not args.quiet, cache=not args.no_cache)
    print(
        f"wrote {result.n_stimuli} stimuli in {n_sets} sets to {result.out} "
        f"({result.bytes_total / 1e6:.1f} MB, {result.n_cached} from cache) in {time.perf_counter() - started:.1f} s"
    )
    return 0


def _check(config: str) -> int:
    """Every problem of the config, one line each with its key path; exit 2 if there is any."""
    import sys

    from processing.stimuli import ConfigErrors, load_config

    try:
        plan = load_config(config, all_errors=True)
    except ConfigErrors as exc:
        print(f"jitterlab build: {len(exc.errors)} problem{'s' if len(exc.errors) > 1 else ''} in {config}:",
              file=sys.stderr)
        for error in exc.errors:
            print(f"  {error}", file=sys.stderr)
        return 2
    sets = plan.all_sets()
    print(f"{config}: ok ({len(sets)} sets, {sum(len(s.variants) for s in sets)} stimuli)")
    return 0
