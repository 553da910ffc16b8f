"""A cubic smoothing spline whose smoothing each channel chooses itself, by generalised cross-validation.

A fixed filter (a Gaussian of 2 frames, a 6 Hz Butterworth) smooths every channel of every clip alike: a fast
punch recorded at 24 or 30 fps loses most of its real acceleration while a slow 60 fps walk keeps jitter. Here
each channel ``y`` (frames ``0 .. T-1``) gets the cubic smoothing spline ``g = S(lam) y`` (the minimiser of
``sum((g - y)^2) + lam integral g''^2``, :mod:`processing.smoothing.spline`) at the ``lam`` that minimises the
generalised cross-validation score (Craven and Wahba 1979)

    V(lam) = T sum((y - g)^2) / (T - gamma tr S(lam))^2,

an estimate of the fit's mean squared error against the unknown clean signal under white noise of unknown
level, which is the jitter's model. ``gamma = 1`` is the classical score (scipy's
``make_smoothing_spline(x, y, lam=None)`` minimises it per channel, one channel at a time); ``gamma > 1``
charges each degree of freedom more and guards against the score's known tendency to undersmooth on short
series (Cummins, Filloon and Nychka 2001 recommend 1.4; Kim and Gu 2004).

In the Demmler-Reinsch basis (``K = U diag(d) U^T``, cached per length) both terms are sums over the basis:
``rss = sum_i (lam d_i / (1 + lam d_i))^2 z_i^2`` with ``z = U^T y`` and ``tr S = sum_i 1 / (1 + lam d_i)``, so
every channel is scored on a grid of ``lam`` by one matrix product and refined by a bracketing minimisation
that runs on all channels at once (``scipy.optimize.elementwise.find_minimum``). Clips longer than
:data:`CHUNK_FRAMES` are fitted in overlapping pieces of that length (each with its own ``lam`` per channel)
and blended linearly across the overlaps, so any length runs in bounded memory and time.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize.elementwise import find_minimum

from processing.smoothing.registry import Method, Param, register
from processing.smoothing.spline import demmler_reinsch

__all__ = ["CHUNK_FRAMES", "OVERLAP_FRAMES", "GRID_POINTS", "gcv_lam", "gcv_spline"]

# Longest piece fitted in one basis: the change of basis costs 2 T operations per frame and channel, so longer
# pieces cost more per frame (a 60 s clip at 30 fps: 88,000 frames/s in pieces of 512, 58,000 in pieces of
# 1,024, one thread); the (T, T) basis is 2 MB and a few hundredths of a second of eigh, once per process. The
# least overlap of neighbouring pieces: several times the widest kernel GCV picks on motion (a few frames).
CHUNK_FRAMES = 512
OVERLAP_FRAMES = 64
# log(lam) grid per channel before refinement: from well below the largest eigenvalue's scale (interpolation)
# to well beyond the smallest positive one's (the least-squares line).
GRID_POINTS = 97
# How closely log(lam) is refined: the fit moves by about this fraction of the change lam makes, far below
# what the score can tell apart.
LOG_LAM_TOLERANCE = 1e-4


def _log_score(rss: np.ndarray, dof: np.ndarray) -> np.ndarray:
    """``log V`` up to a constant, from the residual and the degrees of freedom left (broadcast); inf where
    none are left."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(dof > 0, np.log(np.maximum(rss, 1e-300)) - 2.0 * np.log(np.abs(dof)), np.inf)


def _score(z2: np.ndarray, d: np.ndarray, n: int, gamma: float):
    """``u -> log V(exp(u))`` for the channels ``idx`` (find_minimum passes the unconverged ones)."""
    def f(u: np.ndarray, idx: np.ndarray) -> np.ndarray:
        keep = 1.0 / (1.0 + np.exp(u)[..., None] * d)
        return _log_score(np.sum((1.0 - keep) ** 2 * z2[idx], axis=-1), n - gamma * np.sum(keep, axis=-1))
    return f


def gcv_lam(x: np.ndarray, gamma: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The GCV smoothing spline of every channel of one piece and its ``lam``.

    Parameters
    ----------
    x : ndarray, shape (T, C)
        Channels sampled at frames 0 .. T-1, 4 <= T <= :data:`CHUNK_FRAMES`.
    gamma : float
        Cost of a degree of freedom in the score, >= 1.

    Returns
    -------
    g : ndarray, shape (T, C)
    lam : ndarray, shape (C,)
        The minimiser of the score, searched over ``log lam``; at a grid end (a channel that is a line, or one
        that GCV would interpolate) the end itself.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or not 4 <= x.shape[0] <= CHUNK_FRAMES:
        raise ValueError(f"x must have shape (T, C) with 4 <= T <= {CHUNK_FRAMES}, got {x.shape}")
    if not (isinstance(gamma, int | float) and np.isfinite(gamma) and gamma >= 1.0):
        raise ValueError(f"gamma must be a number >= 1, got {gamma!r}")
    n = x.shape[0]
    d, u = demmler_reinsch(n)
    z = u.T @ x
    z2 = (z * z).T  # (C, T)
    grid = np.linspace(np.log(1e-3 / d[-1]), np.log(1e3 / d[2]), GRID_POINTS)
    # On the grid the shrink factors are the same for every channel, so the residuals are one matrix product.
    keep_grid = 1.0 / (1.0 + np.exp(grid)[:, None] * d[None])  # (GRID_POINTS, T)
    on_grid = _log_score((1.0 - keep_grid) ** 2 @ z2.T, (n - gamma * keep_grid.sum(axis=1))[:, None])
    best = np.argmin(on_grid, axis=0)
    inside = (best > 0) & (best < GRID_POINTS - 1)
    log_lam = grid[best]
    if inside.any():
        idx = np.flatnonzero(inside)
        b = best[idx]
        res = find_minimum(_score(z2, d, n, float(gamma)), (grid[b - 1], grid[b], grid[b + 1]), args=(idx,),
                           tolerances={"xatol": LOG_LAM_TOLERANCE, "xrtol": 0.0})
        log_lam[idx] = res.x
    lam = np.exp(log_lam)
    keep = 1.0 / (1.0 + lam[None, :] * d[:, None])  # (T, C)
    return u @ (keep * z), lam


def _pieces(n_frames: int) -> list[int]:
    """Start frames of the pieces of a clip longer than :data:`CHUNK_FRAMES`, evenly spread, each
    :data:`CHUNK_FRAMES` long, neighbours overlapping by at least :data:`OVERLAP_FRAMES`."""
    count = -(-(n_frames - OVERLAP_FRAMES) // (CHUNK_FRAMES - OVERLAP_FRAMES))
    return [int(round(s)) for s in np.linspace(0, n_frames - CHUNK_FRAMES, count)]


def gcv_spline(x: np.ndarray, fps: float, *, gamma: float) -> np.ndarray:
    """Cubic smoothing spline per channel, its ``lam`` chosen by GCV, all channels in one computation.

    Parameters
    ----------
    x : ndarray, shape (T, C), T >= 4
    fps : float
        Unused: the choice adapts to the clip, whatever its frame rate.
    gamma : float
        Cost of a degree of freedom in the GCV score (module docstring), >= 1.

    Returns
    -------
    ndarray, shape (T, C)
    """
    n = x.shape[0]
    if n <= CHUNK_FRAMES:
        return gcv_lam(x, gamma)[0]
    out = np.zeros(x.shape)
    total = np.zeros(n)
    ramp = np.minimum(np.arange(1, CHUNK_FRAMES + 1), np.arange(CHUNK_FRAMES, 0, -1)).astype(np.float64)
    weight = np.minimum(ramp, OVERLAP_FRAMES / 2)  # flat inside, falling to the piece's ends
    starts = _pieces(n)
    # The pieces share one length, so one basis: all their channels are scored side by side in one call (the
    # refinement's cost is mostly per call, not per channel).
    fits = gcv_lam(np.concatenate([x[s:s + CHUNK_FRAMES] for s in starts], axis=1), gamma)[0]
    for start, fit in zip(starts, np.split(fits, len(starts), axis=1), strict=True):
        out[start:start + CHUNK_FRAMES] += weight[:, None] * fit
        total[start:start + CHUNK_FRAMES] += weight
    return out / total[:, None]


def _check(p: dict, n_frames: int, fps: float) -> None:
    if n_frames < 4:
        raise ValueError(f"spline_gcv: the clip must have at least 4 frames, got {n_frames}")


register(Method(
    name="spline_gcv",
    summary="cubic smoothing spline per channel, its smoothing chosen by generalised cross-validation",
    params=(Param("gamma", float, default=1.4, low=1.0,
                  help="cost of a degree of freedom in the GCV score (1: classical; 1.4: Cummins et al. 2001)",
                  grid=(1.0, 1.4, 2.0, 3.0)),),
    filter=gcv_spline,
    check=_check,
))
