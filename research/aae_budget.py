"""Where the acceleration error a learned smoother leaves comes from: its spline's bias, its jitter, and the
best any per-channel smoothing could do.

    python -m research.aae_budget [--sets validation] [--seeds 5] [--condition final]
    python -m research.aae_budget --sets --clips DIR --checkpoint processing/models/bandai_lstm.pt

The shipped learned smoothers end in one GCV spline on the unrolled quaternion channels (``spline_gcv``, or
``spline_prior``: the spline, then a learned correction). For each case (clip x noise seed, clips as they
are, no tiling) this runs the checkpoint's pipeline without that filter (``research.swap_config`` with
``filters: []``), so ``y`` is what the spline sees, and splits the spline's error:

- **spline**: the spline at the ``lam`` GCV picks per channel (the checkpoint's output where it ends in
  ``spline_gcv``; ``spline_prior`` adds its correction to this);
- **bias**: the same linear smoother (each channel's ``lam`` kept) applied to the clean channels, i.e. the real
  motion the spline smooths away;
- **jitter**: the clean channels plus the smoothed noise, i.e. the noise the spline lets through;
- **oracle lam (values) / (acceleration)**: per channel the ``lam`` of a 73-point grid that is closest to the
  clean channel (sum of squares of the values, or of their second differences): the best any choice of
  smoothing per channel can reach, an upper bound for every rule that picks ``lam`` from the data.

Each figure is the frame-weighted % of the noise's MPJPE and AAE left (positions, as ``research.targets``).
The two parts do not add up: the AAE is a mean of norms. Clips longer than one spline piece (512 frames, where
the spline blends pieces) are left out and counted.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from processing import resources
from processing.evaluation.conditions import conditions

__all__ = ["budget", "main", "without_spline"]

ROWS = ("spline", "bias", "jitter", "oracle lam (values)", "oracle lam (acceleration)")
_GRID = np.exp(np.linspace(-6.0, 12.0, 73))


def without_spline(checkpoint: Path, folder: Path) -> tuple[str, float]:
    """The checkpoint's pipeline with its filters removed (an .onnx in ``folder``) and its spline's gamma."""
    from processing.training import checkpoint as ck
    from research import swap_config

    filters = ck.load(checkpoint).model.filters
    if [f["method"] for f in filters] not in (["spline_gcv"], ["spline_prior"]):
        raise ValueError(f"{checkpoint}: its filters must be one spline_gcv or spline_prior, "
                         f"got {[f['method'] for f in filters]}")
    out = folder / "no_filter.pt"
    with contextlib.redirect_stdout(io.StringIO()):  # its "wrote ..." names a temporary file
        written = swap_config.main([str(checkpoint), str(out), "--model", '{"filters": []}'])
    if written != 0:
        raise ValueError(f"{checkpoint}: could not write it without its filters")
    from processing.smoothing import get

    default = next(p.default for p in get(filters[0]["method"]).params if p.name == "gamma")
    return str(out.with_suffix(".onnx")), float(filters[0].get("params", {}).get("gamma", default))


def _versions(y: np.ndarray, clean: np.ndarray, gamma: float) -> dict[str, np.ndarray]:
    """Each row's channels (T, C) from what the spline sees ``y`` and the sign-aligned clean channels."""
    from processing.smoothing.gcv import gcv_lam
    from processing.smoothing.spline import demmler_reinsch

    shipped, lam = gcv_lam(y, gamma)
    d, u = demmler_reinsch(y.shape[0])
    keep = 1.0 / (1.0 + lam[None, :] * d[:, None])  # (T, C): each channel's shrink per basis vector

    def smoother(v: np.ndarray) -> np.ndarray:
        return u @ (keep * (u.T @ v))

    on_grid = np.einsum("ij,gj,jc->gic", u, 1.0 / (1.0 + _GRID[:, None] * d[None]), u.T @ y)  # (G, T, C)
    err = on_grid - clean[None]
    cols = np.arange(y.shape[1])
    best_values = np.sum(err ** 2, axis=1).argmin(axis=0)
    best_acc = np.sum(np.diff(err, 2, axis=1) ** 2, axis=1).argmin(axis=0)
    return {"spline": shipped, "bias": smoother(clean), "jitter": clean + smoother(y - clean),
            "oracle lam (values)": on_grid[best_values, :, cols].T,
            "oracle lam (acceleration)": on_grid[best_acc, :, cols].T}


def budget(clips: Sequence[str], seeds: Sequence[int], condition: str, checkpoint: Path) -> dict[str, dict]:
    """Per clip (and ``"all"``): per row, ``[mpjpe, aae, noise mpjpe, noise aae]`` frame-weighted sums; and
    ``"left out"``, the clips too long for one spline piece."""
    from processing import rotations as rot
    from processing import smooth
    from processing.evaluation.cases import make_cases, score_motion
    from processing.smoothing.gcv import CHUNK_FRAMES

    model, params = conditions()[condition]
    sums: dict[str, dict] = {"all": {r: np.zeros(4) for r in ROWS}, "left out": {}}
    with tempfile.TemporaryDirectory(prefix="jitterlab-budget-") as tmp:
        no_filter, gamma = without_spline(checkpoint, Path(tmp))
        for case in make_cases(list(clips), model, list(seeds), noise_params=params, tile_seconds=0.0):
            if case.clean.n_frames > CHUNK_FRAMES:
                sums["left out"][case.clip] = case.clean.n_frames
                continue
            seen = smooth(case.noisy, "lstm", checkpoint=no_filter)
            q = rot.unroll(seen.rotations, axis=0)
            clean = case.clean.rotations * np.sign(np.sum(case.clean.rotations * q, axis=-1, keepdims=True))
            n = q.shape[0]
            noise = np.array([case.noise.mpjpe * n, case.noise.aae * (n - 2)])
            per_clip = sums.setdefault(case.clip, {r: np.zeros(4) for r in ROWS})
            for row, channels in _versions(q.reshape(n, -1), clean.reshape(n, -1), gamma).items():
                s = score_motion(seen.replace(rotations=rot.normalise(channels.reshape(q.shape))), case)
                figures = np.concatenate([[s.mpjpe * n, s.aae * (n - 2)], noise])
                per_clip[row] += figures
                sums["all"][row] += figures
    return sums


def _table(sums: dict[str, dict]) -> str:
    lines = ["| clips | " + " | ".join(f"{r}: MPJPE / AAE %" for r in ROWS) + " |",
             "|---|" + "---:|" * len(ROWS)]
    for clip, rows in sums.items():
        if clip == "left out" or not rows["spline"][2]:
            continue
        cells = [f"{100 * v[0] / v[2]:.1f} / {100 * v[1] / v[3]:.1f}" for v in (rows[r] for r in ROWS)]
        lines.append(f"| {clip} | " + " | ".join(cells) + " |")
    if sums["left out"]:
        lines.append(f"\nLeft out (longer than one spline piece): {', '.join(sorted(sums['left out']))}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    from processing.splits import dataset_files, default_split

    parser = argparse.ArgumentParser(prog="python -m research.aae_budget", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sets", nargs="*", default=["validation"], choices=["train", "validation", "test"],
                        help="splits of the embedded clips (choices are made on train and validation only)")
    parser.add_argument("--clips", nargs="+", default=[], metavar="DIR_OR_GLOB", help="also these motion files")
    parser.add_argument("--seeds", type=int, default=5, help="noise seeds 0 .. N-1 per clip")
    parser.add_argument("--condition", default="final", choices=list(conditions()))
    parser.add_argument("--checkpoint", type=Path, default=resources.packaged("deepmimic_lstm.pt"))
    args = parser.parse_args(argv)
    clips = [c for s in args.sets for c in getattr(default_split(), s)]
    try:
        clips += [f for spec in args.clips for f in dataset_files(spec)]
        table = _table(budget(clips, range(args.seeds), args.condition, args.checkpoint)) if clips else None
    except (ValueError, FileNotFoundError) as exc:
        parser.exit(2, f"aae_budget: error: {exc}\n")
    if table is None:
        parser.exit(2, "aae_budget: error: no clips: give --sets or --clips\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
