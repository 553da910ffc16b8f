"""Command-line options shared by `jitterlab tune` and `jitterlab evaluate` (clips, noise, seeds)."""

from __future__ import annotations

import argparse
from typing import Any


def add_case_arguments(parser: argparse.ArgumentParser, *, clips: str, seeds: list[int]) -> None:
    parser.add_argument("--clips", nargs="+", default=[clips], metavar="CLIP",
                        help=f"embedded names, paths, or split names train/validation/test/all (default: {clips})")
    parser.add_argument("--split-seed", type=int, default=0, help="seed of the train/validation/test split (0)")
    parser.add_argument("--noise", default="final", help="noise model: initial, final or dropout (final)")
    parser.add_argument("--noise-param", action="append", default=[], metavar="NAME=VALUE",
                        help="override a noise parameter, e.g. distort_sd=0.5 (repeatable)")
    parser.add_argument("--seeds", nargs="+", type=int, default=seeds, metavar="SEED",
                        help=f"noise seeds, each used on every clip (default: {' '.join(map(str, seeds))})")
    parser.add_argument("--tile-seconds", type=float, default=5.0,
                        help="tile looping clips shorter than this many seconds (0: never; default 5)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def noise_params(items: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key:
            raise ValueError(f"--noise-param {item!r}: expected NAME=VALUE")
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    return out


def case_config(args: argparse.Namespace, clips: list[str]) -> dict[str, Any]:
    """What a result records about its cases, so the same options reproduce it."""
    return {"clips": clips, "split_seed": args.split_seed,
            "noise": {"model": args.noise, "params": noise_params(args.noise_param)},
            "seeds": list(args.seeds), "tile_seconds": args.tile_seconds}
