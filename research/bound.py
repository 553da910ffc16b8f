"""How far a filter after run removal can take the acceleration error: the learned smoother's AAE taken apart.

    python -m research.bound [--seeds 20] [--sets test unseen]

The default DeepMimic smoother is run removal (the network's distortion factors divided out) followed by linear
filters (``models/README.md``). On the final noise model each row below gives the AAE that is left, as % of the
*final noise's* AAE (the target's denominator, frame-weighted over clips x seeds, 95 % percentile-bootstrap CI
over cases as in :mod:`targets`):

* ``default`` the smoother as shipped;
* ``clean through its filters`` the clean clip through the same filters: what the filters take from real motion;
* ``runs removed exactly`` the same noise seed with the distortion runs switched off (jitter only; the draws are
  the same, so this is the final noise with perfect run removal) through the same filters;
* ``best filter per case`` the lowest AAE of :data:`GRID` (64 settings: Gaussian, Butterworth and both,
  Savitzky-Golay with and without Butterworth, One Euro, smoothing splines), chosen *per case
  with the clean clip known*, after the learned run removal;
* ``... runs removed exactly`` the same, on jitter only: no filter of the grid, after perfect run removal,
  tuned to each clip and seed by looking at the answer.

If the last row is above a target, no choice of these filters can reach it; only a smoother that knows more about
motion than a low-pass filter does (a learned prior on what the clean pose does next) could.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from processing.motion import Motion

__all__ = ["GRID", "jitter_only", "bound_rows", "main"]

# (name, [(method, params), ...]): the filters the per-case oracle chooses from (64). The low-pass pair the
# default ships, and three more families of the tuned baselines: local polynomials (Savitzky-Golay, which keep a
# quadratic to quartic trend and so take less from fast motion), the speed-adaptive One Euro filter and smoothing
# splines; so that the bound is not one family's. Not the B-spline (a smoothing spline on another basis) nor DES
# (one-sided: it lags, which costs both measures).
_Chain = list[tuple[str, dict[str, Any]]]
_AFTER_SAVGOL: list[tuple[str, _Chain]] = [("", []), (" + butterworth 6.0", [("butterworth", {"cutoff": 6.0})])]
GRID: list[tuple[str, _Chain]] = [
    *[(f"gaussian {s}", [("gaussian", {"sigma": s})]) for s in (0.5, 1.0, 1.5, 2.0, 3.0, 4.0)],
    *[(f"butterworth {c}", [("butterworth", {"cutoff": c})]) for c in (3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0)],
    *[(f"gaussian {s} + butterworth {c}", [("gaussian", {"sigma": s}), ("butterworth", {"cutoff": c})])
      for s in (1.0, 2.0) for c in (4.0, 6.0, 8.0, 12.0)],
    *[(f"savgol {w}/{o}{tail}", [("savgol", {"window_length": w, "polyorder": o}), *extra])
      for w in ("0.3s", "0.4s", "0.5s", "0.6s", "0.8s") for o in (2, 3, 4)
      for tail, extra in _AFTER_SAVGOL],
    *[(f"one_euro {m}/{b}", [("one_euro", {"min_cutoff": m, "beta": b})]) for m in (1.0, 2.0, 4.0)
      for b in (0.5, 2.0, 8.0)],
    *[(f"spline {s}", [("spline", {"s": s})]) for s in (0.005, 0.01, 0.02, 0.04)],
]


def jitter_only(params: dict[str, Any]) -> dict[str, Any]:
    """Noise parameters of the same draws with the distortion runs off (every run's factor 1).

    ``noise.apply`` draws the factors whatever their spread, so with ``distort_sd=0`` the seed gives the same
    jitter and the same runs, the runs scaling by exactly 1.
    """
    return {**params, "distort_sd": 0.0}


def _chain(filters: Sequence[tuple[str, dict[str, Any]]]) -> Callable[[Motion], Motion]:
    from processing.smoothing import smooth

    def run(m: Motion) -> Motion:
        for method, p in filters:
            m = smooth(m, method, **p)
        return m

    return run


def bound_rows(clips: Sequence[str], seeds: Sequence[int], params: dict[str, Any] | None = None,
               checkpoint: str = "auto") -> dict[str, np.ndarray]:
    """Per row, an array (cases, 4) as :func:`targets.case_table` gives: MPJPE x T, AAE x (T - 2), and the final
    noise's two, so that :func:`targets._pct` turns it into % of the final noise's error."""
    from processing.evaluation.cases import make_cases, score_motion
    from processing.smoothing.lstm import runtime
    from processing.smoothing.lstm.method import resolve_model
    from processing.smoothing.lstm.pipeline import denoise_with, held_filled

    params = dict(params or {})
    full = make_cases(list(clips), "final", list(seeds), noise_params=params)
    jitter = make_cases(list(clips), "final", list(seeds), noise_params=jitter_only(params))
    model = runtime.load_cached(resolve_model(checkpoint, full[0].clean.skeleton))
    if model.model.target != "scale":
        raise ValueError(f"{model.path}: the bound takes a run-removal (scale) smoother apart; this one is "
                         f"{model.model.target!r}")
    shipped = _chain([(f["method"], f.get("params", {})) for f in model.model.filters]
                     + ([(model.post_filter["method"], model.post_filter.get("params", {}))] if model.post_filter
                        else []))
    removal = model.model.model_copy(update={"filters": []})
    grid = [_chain(f) for _, f in GRID]
    rows: dict[str, list[tuple[float, ...]]] = {k: [] for k in (
        "default", "clean through its filters", "runs removed exactly", "best filter per case",
        "best filter per case, runs removed exactly")}
    for c, j in zip(full, jitter, strict=True):
        t = c.clean.n_frames
        den = (c.noise.mpjpe * t, c.noise.aae * (t - 2))

        def row(m: Motion, case: Any = c, t: int = t, den: tuple[float, float] = den) -> tuple[float, ...]:
            s = score_motion(m, case)
            return (s.mpjpe * t, s.aae * (t - 2), *den)

        seen = held_filled(c.noisy, removal)
        removed = seen.replace(rotations=denoise_with(model.run, removal, seen))
        rows["default"].append(row(shipped(removed)))
        rows["clean through its filters"].append(row(shipped(c.clean)))
        rows["runs removed exactly"].append(row(shipped(j.noisy)))
        rows["best filter per case"].append(min((row(g(removed)) for g in grid), key=lambda r: r[1]))
        rows["best filter per case, runs removed exactly"].append(min((row(g(j.noisy)) for g in grid),
                                                                      key=lambda r: r[1]))
    return {k: np.array(v) for k, v in rows.items()}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m research.bound", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=20, help="noise seeds 0 .. N-1 per clip")
    parser.add_argument("--checkpoint", default="auto", help="a run-removal smoother (default: the DeepMimic one)")
    parser.add_argument("--sets", nargs="+", default=["test", "unseen"], choices=["test", "unseen"])
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    from research.targets import _ci, _pct, deepmimic_sets

    sets = {k: v for k, v in deepmimic_sets().items() if k.split()[0] in args.sets}
    print("| clips | final noise, AAE left as % of the noise's [95 % CI] | MPJPE % |\n|---|---|---:|")
    try:
        for name, clips in sets.items():
            for label, table in bound_rows(clips, range(args.seeds), checkpoint=args.checkpoint).items():

                def pct_of(i: np.ndarray, t: np.ndarray = table) -> np.ndarray:
                    return _pct(t[i][None])[0]

                pct, ci = _pct(table[None])[0], _ci(pct_of, len(table))
                print(f"| {name}: {label} | {pct[1]:.1f} [{ci[1][0]:.1f}, {ci[1][1]:.1f}] | {pct[0]:.1f} |",
                      flush=True)
    except (ValueError, FileNotFoundError) as exc:
        print(f"bound: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
