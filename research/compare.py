"""The comparison table: % of noise left (MPJPE and AAE) by checkpoints and filters on one clip split.

    python -m research.compare --split test --noise final --seeds 0 1 2 3 4 \\
        --checkpoints models/thesis_lstm_mpjpe.pt models/deepmimic_lstm.pt --filters gaussian savgol butterworth

Every method sees the same noisy clips (one per clip and seed). A checkpoint runs as the ``"lstm"`` method does
(with its recorded post filter, if any); ``--hybrid METHOD`` adds a row per checkpoint with that filter after
the network instead.
"""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable, Sequence

from processing.motion import Motion
from processing.training.evaluation import percent_left

__all__ = ["noisy_test_pairs", "compare", "format_table", "main"]


def noisy_test_pairs(clips: Sequence[str], noise_model: str, seeds: Sequence[int]) -> list[tuple[Motion, Motion]]:
    """(noisy, clean) for every clip and seed, noise seeded by ``seed`` alone as ``jitterlab evaluate`` does."""
    import processing

    pairs: list[tuple[Motion, Motion]] = []
    for name in clips:
        clean = processing.load(name)
        pairs.extend((processing.noise.apply(clean, noise_model, seed=int(s)), clean) for s in seeds)
    return pairs


def compare(pairs: list[tuple[Motion, Motion]], methods: dict[str, Callable[[Motion], Motion]]) -> list[dict]:
    """One row per method: its name and :func:`percent_left` on ``pairs``."""
    return [{"method": name, **percent_left(pairs, fn)} for name, fn in methods.items()]


def format_table(rows: list[dict]) -> str:
    """A Markdown table of the rows of :func:`compare`, noisy input first."""
    lines = ["| method | MPJPE mm | % of noise | AAE mm/frame^2 | % of noise |", "|---|---:|---:|---:|---:|"]
    first = rows[0]
    lines.append(f"| noisy | {first['noisy_mpjpe_mm']:.2f} | 100.00 | {first['noisy_aae_mm']:.2f} | 100.00 |")
    lines += [f"| {r['method']} | {r['mpjpe_mm']:.2f} | {r['mpjpe_left_pct']:.2f} | {r['aae_mm']:.2f} | "
              f"{r['aae_left_pct']:.2f} |" for r in rows]
    return "\n".join(lines)


def _methods(checkpoints: Sequence[str], filters: Sequence[str], hybrid: str | None) -> dict:
    from processing import smooth

    methods: dict[str, Callable[[Motion], Motion]] = {}
    for path in checkpoints:
        methods[f"lstm {path}"] = functools.partial(smooth, method="lstm", checkpoint=path)
        if hybrid:
            from processing.smoothing.lstm.pipeline import held_filled
            from processing.training.checkpoint import load_cached
            from processing.training.infer import denoise

            def net_then_filter(m: Motion, p: str = path) -> Motion:
                ckpt = load_cached(p)
                ckpt.check_skeleton(m.skeleton)
                seen = held_filled(m, ckpt.model)
                return smooth(seen.replace(rotations=denoise(ckpt.net, ckpt.model, seen)), hybrid)

            methods[f"lstm {path} + {hybrid}"] = net_then_filter
    for name in filters:
        methods[f"{name} (default parameters)"] = functools.partial(smooth, method=name)
    return methods


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m research.compare", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--split", default="test", help="train, validation, test, all, or clip names (comma-separated)")
    parser.add_argument("--noise", default="final")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--checkpoints", nargs="*", default=[])
    parser.add_argument("--filters", nargs="*", default=["gaussian", "savgol", "butterworth", "bspline"])
    parser.add_argument("--hybrid", help="also run each checkpoint's network followed by this filter")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args(argv)
    import torch

    from processing.splits import resolve_clips

    torch.set_num_threads(args.threads)
    try:
        clips = resolve_clips(args.split.split(","))
        pairs = noisy_test_pairs(clips, args.noise, args.seeds)
        rows = compare(pairs, _methods(args.checkpoints, args.filters, args.hybrid))
    except (ValueError, FileNotFoundError) as exc:
        print(f"compare: error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.split} split ({', '.join(clips)}), noise {args.noise!r}, seeds {args.seeds}:\n")
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
