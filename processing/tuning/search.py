"""The better search the thesis's discussion asks for: the parameter set with the lowest *mean* error.

For each method and weight ``w`` the objective is the mean over the training cases of the normalised weighted
error ``w MPJPE / MPJPE_noise + (1 - w) AAE / AAE_noise`` (see :meth:`Errors.normalised`). A coarse grid over
a wide space finds the basin; a scipy optimiser then refines the continuous parameters from the best grid
point (``minimize_scalar`` bounded for one, Nelder-Mead with bounds for several). The result is the best set
evaluated, so it is never worse than the grid.

Time-like parameters are searched in seconds (``"0.45s"``) so that one value means the same on 16 fps and
60 fps clips; the Savitzky-Golay window is then an odd number of frames per clip, a step function of the
seconds, which no continuous optimiser can refine, so its fine grid (every 0.05 s) is searched exhaustively.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from processing.tuning.objective import Evaluator

__all__ = ["SPACES", "Dim", "mean_error_search", "space"]

SIGNIFICANT = 4  # evaluated values are rounded to this many digits, so the recorded value is the one scored


@dataclass(frozen=True)
class Dim:
    """One searched parameter: its grid and how the optimiser may move it.

    ``scale``: ``"log"`` or ``"linear"`` (continuous, refined by the optimiser), ``"int"`` (grid only).
    ``seconds``: the value is seconds and is passed as the string ``"<value>s"``.
    ``low``, ``high``: bounds for the optimiser (defaults: the grid's ends).
    """

    name: str
    grid: tuple[float, ...]
    scale: str = "linear"
    seconds: bool = False
    low: float | None = None
    high: float | None = None

    @property
    def continuous(self) -> bool:
        return self.scale in ("log", "linear")

    def bounds(self) -> tuple[float, float]:
        low = min(self.grid) if self.low is None else self.low
        high = max(self.grid) if self.high is None else self.high
        return (math.log10(low), math.log10(high)) if self.scale == "log" else (low, high)

    def to_unit(self, value: float) -> float:
        return math.log10(value) if self.scale == "log" else value

    def from_unit(self, u: float) -> float:
        value = 10.0**u if self.scale == "log" else u
        return float(f"{value:.{SIGNIFICANT}g}")

    def param(self, value: float) -> float | int | str:
        if self.seconds:
            return f"{value:g}s"
        return int(value) if self.scale == "int" else float(value)


def _seconds_grid(start: float, stop: float, step: float) -> tuple[float, ...]:
    return tuple(round(v, 3) for v in np.arange(start, stop + step / 2, step))


_SPLINE_S = Dim("s", (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3), "log", low=1e-5, high=3.0)

SPACES: dict[str, tuple[Dim, ...]] = {
    "bspline": (_SPLINE_S,),
    "spline": (_SPLINE_S,),  # the same smoothing condition, solved exactly (processing/smoothing/spline.py)
    "savgol": (
        Dim("window_length", _seconds_grid(0.1, 1.0, 0.05), "int", seconds=True),
        Dim("polyorder", (1, 2, 3, 4, 5, 6), "int"),
    ),
    "des": (
        Dim("alpha", (0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.0), "linear", low=0.01, high=1.0),
        Dim("beta", (0.0, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0), "linear", low=0.0, high=1.0),
        # eq. 2.4's look-ahead h: extrapolating along the trend can offset the lag of the causal filter
        Dim("horizon", (0.0, 1.0, 2.0, 4.0), "linear", low=0.0, high=8.0),
    ),
    "one_euro": (
        Dim("min_cutoff", (0.1, 0.3, 1.0, 3.0, 10.0), "log", low=0.01, high=30.0),
        Dim("beta", (0.0, 0.1, 0.3, 1.0, 3.0, 10.0), "linear", low=0.0, high=50.0),
    ),
    "butterworth": (
        # 7.5 Hz stays below the Nyquist frequency of the slowest embedded clip (backflip, 16 fps).
        Dim("cutoff", (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.5), "log", low=0.2, high=7.9),
        Dim("order", (1, 2, 3, 4), "int"),
    ),
    "gaussian": (
        Dim("sigma", (0.005, 0.01, 0.02, 0.03, 0.05, 0.08, 0.12, 0.2, 0.3), "log", seconds=True, low=0.002,
            high=0.5),
    ),
}


def space(method: str) -> tuple[Dim, ...]:
    """The search space of ``method``: :data:`SPACES`, else the ``grid`` of its parameter specs (plugins).

    A plugin's integer parameter is searched on its grid only; a real one is refined by the optimiser between
    its grid's ends, on a log scale when all of its grid is positive and spans a factor of 10 or more.
    """
    if method in SPACES:
        return SPACES[method]
    from processing.smoothing import get

    dims = []
    for p in get(method).params:
        if not p.grid:
            continue
        positive = min(p.grid) > 0
        scale = "int" if p.type is int else ("log" if positive and max(p.grid) >= 10 * min(p.grid) else "linear")
        dims.append(Dim(p.name, tuple(p.grid), scale))
    if not dims:
        raise ValueError(f"method {method!r} has no search space: give its parameters a grid (Param(grid=...)); "
                         f"tunable built-in methods: {', '.join(SPACES)}")
    return tuple(dims)


def _params(dims: Sequence[Dim], values: Sequence[float]) -> dict[str, Any]:
    return {d.name: d.param(v) for d, v in zip(dims, values, strict=True)}


def mean_error_search(
    ev: Evaluator,
    method: str,
    weight: float,
    dims: Sequence[Dim] | None = None,
    *,
    maxfev: int = 60,
) -> dict[str, Any]:
    """Minimise the mean normalised weighted error of ``method`` over all of ``ev``'s cases.

    Returns ``{"params", "objective", "grid_best", "optimiser", "trace"}``; the trace lists every parameter set
    scored, in order, with its objective (``None``: infeasible on some case) and stage (``grid``/``optimiser``).
    """
    dims = tuple(space(method) if dims is None else dims)
    trace: list[dict[str, Any]] = []

    def objective(values: Sequence[float], stage: str) -> float:
        p = _params(dims, values)
        errors = ev.errors(method, p)
        value = None if errors is None else float(np.mean(errors.normalised(weight)))
        trace.append({"stage": stage, "params": p, "objective": value})
        return math.inf if value is None else value

    grid = list(itertools.product(*(d.grid for d in dims)))
    ev.prefetch(method, [_params(dims, v) for v in grid])  # one pass over the cases for the whole grid
    grid_scores = {v: objective(v, "grid") for v in grid}
    best_values, best_score = min(grid_scores.items(), key=lambda kv: kv[1])
    if not math.isfinite(best_score):
        reason = ev.rejection(method, _params(dims, best_values))
        raise ValueError(f"{method}: no grid point is valid on every training case ({reason})")
    grid_best = {"params": _params(dims, best_values), "objective": best_score}

    free = [i for i, d in enumerate(dims) if d.continuous]
    optimiser = "none (grid only: the parameters are integers or whole frames)"
    if free:
        fixed = list(best_values)

        def on_unit(u: Sequence[float]) -> float:
            values = list(fixed)
            for i, ui in zip(free, u, strict=True):
                values[i] = dims[i].from_unit(float(ui))
            return objective(values, "optimiser")

        if len(free) == 1:
            d = dims[free[0]]
            lo, hi = _neighbours(d, best_values[free[0]])
            minimize_scalar(lambda u: on_unit([u]), bounds=(lo, hi), method="bounded",
                            options={"xatol": 0.01 if d.scale == "log" else 0.002, "maxiter": maxfev})
            optimiser = f"scipy.optimize.minimize_scalar(method='bounded') on {d.scale} {d.name}"
        else:
            start = [dims[i].to_unit(best_values[i]) for i in free]
            steps = [_step(dims[i], best_values[i]) for i in free]
            simplex = [start] + [[s + (steps[k] if k == j else 0.0) for k, s in enumerate(start)]
                                 for j in range(len(free))]
            initial = np.clip(simplex, [dims[i].bounds()[0] for i in free], [dims[i].bounds()[1] for i in free])
            minimize(on_unit, start, method="Nelder-Mead", bounds=[dims[i].bounds() for i in free],
                     options={"initial_simplex": initial, "maxfev": maxfev, "xatol": 1e-3, "fatol": 1e-5})
            optimiser = "scipy.optimize.minimize(method='Nelder-Mead', bounds) on " + ", ".join(
                f"{dims[i].scale} {dims[i].name}" for i in free)

    scored = [t for t in trace if t["objective"] is not None]
    best = min(scored, key=lambda t: t["objective"])  # the first of equals: grid order, then optimiser order
    return {"params": best["params"], "objective": best["objective"], "grid_best": grid_best,
            "optimiser": optimiser, "trace": trace}


def _neighbours(d: Dim, value: float) -> tuple[float, float]:
    """The unit-space interval between the grid points on either side of ``value`` (or the bound)."""
    grid = sorted(d.grid)
    k = grid.index(value)
    lo = d.to_unit(grid[k - 1]) if k > 0 else d.bounds()[0]
    hi = d.to_unit(grid[k + 1]) if k + 1 < len(grid) else d.bounds()[1]
    return lo, hi


def _step(d: Dim, value: float) -> float:
    """A simplex step of one grid spacing in unit space, pointing inwards at the upper bound."""
    lo, hi = _neighbours(d, value)
    u = d.to_unit(value)
    step = max(hi - u, u - lo) / 2 or 0.1
    return -step if u + step > d.bounds()[1] else step
