"""A cubic smoothing spline under the B-spline's own smoothing condition, vectorised over all channels.

The thesis's B-spline (:func:`processing.smoothing.classical.bspline`, FITPACK ``curfit``) fits each channel
with knots that FITPACK places adaptively until *that channel's* residual meets ``s``; its result depends on a
sequential, per-channel knot search, so it cannot be computed for many channels in one call. This module
solves the classical problem behind it exactly instead (Reinsch 1967): for each channel ``y`` (frames
``0 .. T-1``) the natural cubic spline ``g`` with knots at every frame that minimises ``integral g''(t)^2 dt``
subject to ``sum((g - y)^2) <= s``. Equivalently ``g`` minimises ``sum((g - y)^2) + lam integral g''^2`` for
the ``lam`` (one per channel) at which the residual equals ``s``; that is what
``scipy.interpolate.make_smoothing_spline(frames, y, lam=lam)`` computes for one channel.

How it runs on all channels at once: with ``K`` the penalty matrix of the spline's values (Green and
Silverman 1994, 2.1: ``K = Q R^-1 Q^T``, which depends only on T) and its eigendecomposition
``K = U diag(d) U^T`` (the Demmler-Reinsch basis, computed once per clip length and cached), the fit is
``g = U diag(1 / (1 + lam d)) U^T y`` and its residual is
``sum_i (lam d_i / (1 + lam d_i))^2 z_i^2`` with ``z = U^T y``. So every channel costs two matrix products
shared by all channels and a scalar root search for its ``lam``, run for all channels together by
``scipy.optimize.elementwise.find_root``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize.elementwise import find_root

from processing.smoothing.classical import SMOOTHING_CONDITION
from processing.smoothing.registry import Method, register

__all__ = ["MAX_FRAMES", "demmler_reinsch", "smoothing_spline", "smoothing_spline_lam"]

# The basis is a dense (T, T) matrix: 4,000 frames are 128 MB and a few seconds of eigh, once per length.
MAX_FRAMES = 4000


@lru_cache(maxsize=16)
def demmler_reinsch(n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues ``d`` (T,) ascending and eigenvectors ``U`` (T, T) of the penalty matrix for unit spacing.

    ``d[0] = d[1] = 0`` exactly: straight lines are not penalised. Read-only arrays, cached per ``n_frames``.
    """
    if not (isinstance(n_frames, int) and 4 <= n_frames <= MAX_FRAMES):
        raise ValueError(f"n_frames must be an int in [4, {MAX_FRAMES}], got {n_frames!r}")
    n = n_frames
    q = np.zeros((n, n - 2))
    cols = np.arange(n - 2)
    q[cols, cols], q[cols + 1, cols], q[cols + 2, cols] = 1.0, -2.0, 1.0
    r = np.diag(np.full(n - 2, 2.0 / 3.0)) + np.diag(np.full(n - 3, 1.0 / 6.0), 1) + np.diag(
        np.full(n - 3, 1.0 / 6.0), -1)
    k = q @ np.linalg.solve(r, q.T)
    d, u = np.linalg.eigh((k + k.T) / 2.0)
    d[:2] = 0.0  # the null space (lines); eigh returns round-off there
    d[2:] = np.maximum(d[2:], 0.0)
    d.setflags(write=False)
    u.setflags(write=False)
    return d, u


def _log_rss_ratio(z2: np.ndarray, d: np.ndarray, log_s: float):
    """``u -> log(rss(exp(u)) / s)`` for the channels ``idx`` (find_root passes only the unconverged ones)."""
    def f(u: np.ndarray, idx: np.ndarray) -> np.ndarray:
        lam = np.exp(u)[:, None]
        shrink = lam * d / (1.0 + lam * d)
        return np.log(np.sum(shrink * shrink * z2[idx], axis=1)) - log_s
    return f


def smoothing_spline_lam(x: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """The smoothing spline of every channel and the ``lam`` at which its residual is ``s``.

    Parameters
    ----------
    x : ndarray, shape (T, C)
        Channels sampled at frames 0 .. T-1, 4 <= T <= :data:`MAX_FRAMES`.
    s : float
        Residual bound per channel, ``sum((g - y)**2) <= s``, >= 0.

    Returns
    -------
    g : ndarray, shape (T, C)
    lam : ndarray, shape (C,)
        ``0`` where ``s = 0`` (interpolation), ``inf`` where the least-squares line already meets ``s``.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"x must have shape (T, C), got {x.shape}")
    if not (np.isfinite(s) and s >= 0):
        raise ValueError(f"s must be a finite number >= 0, got {s!r}")
    d, u = demmler_reinsch(int(x.shape[0]))
    z = u.T @ x  # (T, C): the channels in the Demmler-Reinsch basis
    z2 = (z * z).T  # (C, T)
    rss_line = z2[:, 2:].sum(axis=1)  # the residual of the least-squares line (lam -> inf)
    lam = np.zeros(x.shape[1])
    line = rss_line <= s
    lam[line] = np.inf
    solve = ~line & (s > 0)
    if solve.any():
        idx = np.flatnonzero(solve)
        # Brackets that hold by construction: lam d / (1 + lam d) < lam d gives rss(lam_lo) < s, and
        # every shrink factor is at least the one of the smallest positive d, which gives rss(lam_hi) > s.
        low = np.sqrt(s / np.sum(d * d * z2[idx], axis=1)) / 2.0
        q = np.sqrt(s / rss_line[idx])
        high = 2.0 * q / ((1.0 - q) * d[2])
        res = find_root(_log_rss_ratio(z2, d, float(np.log(s))), (np.log(low), np.log(high)), args=(idx,))
        lam[idx] = np.exp(res.x)
    with np.errstate(invalid="ignore"):
        keep = np.where(np.isinf(lam)[None, :], (d == 0.0)[:, None].astype(np.float64),
                        1.0 / (1.0 + lam[None, :] * d[:, None]))
    return u @ (keep * z), lam


def smoothing_spline(x: np.ndarray, fps: float, *, s: float) -> np.ndarray:
    """Cubic smoothing spline per channel with ``sum((g - y)**2) <= s``, all channels in one computation.

    Parameters
    ----------
    x : ndarray, shape (T, C)
    fps : float
        Unused: the spline is fitted over frame indices, as the B-spline of the thesis.
    s : float
        The B-spline's smoothing condition (same units and meaning as ``bspline``'s ``s``).

    Returns
    -------
    ndarray, shape (T, C)
    """
    return smoothing_spline_lam(x, s)[0]


def _check(p: dict, n_frames: int, fps: float) -> None:
    if not 4 <= n_frames <= MAX_FRAMES:
        raise ValueError(f"spline: the clip must have 4 to {MAX_FRAMES} frames, got {n_frames}")


register(Method(
    name="spline",
    summary="cubic smoothing spline with the B-spline's condition sum((g - y)^2) <= s, vectorised (Reinsch)",
    params=(SMOOTHING_CONDITION,),
    filter=smoothing_spline,
    check=_check,
))
