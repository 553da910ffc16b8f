"""Command-line options shared by `jitterlab tune` and `jitterlab evaluate` (clips, noise, seeds)."""

from __future__ import annotations

import argparse
from typing import Any


def add_case_arguments(parser: argparse.ArgumentParser, *, clips: str, seeds: list[int]) -> None:
    parser.add_argument("--clips", nargs="+", default=[clips], metavar="CLIP",
                        help="embedded names, paths, split names train/validation/test/all, or one dataset: a "
                             f"folder or glob of motion files, streamed (default: {clips})")
    parser.add_argument("--split-seed", type=int, default=0,
                        help="seed of the train/validation/test split (of the embedded clips or of a dataset; 0)")
    parser.add_argument("--split-file", default=None, metavar="FILE",
                        help="a dataset's split as JSON {\"train\": [paths], \"validation\": [...], \"test\": "
                             "[...]}, paths relative to the folder (default: the seeded 60/20/20 rule)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="run on a local Dask cluster of N worker processes (default: in-process)")
    parser.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                        help="run on an existing Dask cluster")
    parser.add_argument("--noise", default="final", help="noise model: initial, final or dropout (final)")
    parser.add_argument("--noise-param", action="append", default=[], metavar="NAME=VALUE",
                        help="override a noise parameter, e.g. distort_sd=0.5 (repeatable)")
    parser.add_argument("--seeds", nargs="+", type=int, default=seeds, metavar="SEED",
                        help=f"noise seeds, each used on every clip (default: {' '.join(map(str, seeds))})")
    parser.add_argument("--tile-seconds", type=float, default=5.0,
                        help="tile looping clips shorter than this many seconds (0: never; default 5)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def resolve_cases(args: argparse.Namespace, items: list[str], part: str) -> tuple[list[str], dict | None]:
    """Clips from ``items``; a single folder or glob is a dataset, of which ``part`` of its split is taken.

    Returns the clips and, for a dataset, what the result records about it (source, split file or seed).
    """
    from processing.splits import dataset_split, is_dataset, resolve_clips

    if len(items) == 1 and is_dataset(items[0]):
        split = dataset_split(items[0], args.split_file, args.split_seed)
        clips = [c for name in ("train", "validation", "test") for c in split[name]] if part == "all" else list(
            split[part])
        if not clips:
            raise ValueError(f"{items[0]}: the {part} part of its split is empty")
        return clips, {"source": items[0], "part": part, "split_file": args.split_file,
                       "split_seed": args.split_seed, "files": sum(len(split[n]) for n in ("train", "validation",
                                                                                             "test"))}
    if args.split_file is not None:
        raise ValueError("--split-file needs --clips to be one dataset folder or glob")
    return resolve_clips(items, seed=args.split_seed), None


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


def case_config(args: argparse.Namespace, clips: list[str], dataset: dict | None = None) -> dict[str, Any]:
    """What a result records about its cases, so the same options reproduce it (not where it ran)."""
    return {"clips": clips, "split_seed": args.split_seed, **({"dataset": dataset} if dataset else {}),
            "noise": {"model": args.noise, "params": noise_params(args.noise_param)},
            "seeds": list(args.seeds), "tile_seconds": args.tile_seconds}
