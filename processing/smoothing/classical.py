"""The thesis's three filters (section 3.3) on channels of shape (T, C): B-spline, Savitzky-Golay, DES.

Each works on all C channels at once along axis 0, except where noted in :func:`bspline` why it cannot.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from scipy.interpolate import splev, splrep
from scipy.signal import lfilter, savgol_filter

from processing.smoothing.registry import Method, Param, register

__all__ = ["SMOOTHING_CONDITION", "bspline", "des", "des_coefficients", "savgol", "savgol_max_polyorder"]

SPLINE_DEGREE = 3  # scipy's default, which the thesis kept


def bspline(x: np.ndarray, fps: float, *, s: float) -> np.ndarray:
    """Smoothing cubic B-spline per channel (scipy ``splrep``/``splev``, FITPACK ``curfit``).

    Parameters
    ----------
    x : ndarray, shape (T, C)
        Channels sampled at frames 0 .. T-1.
    fps : float
        Unused; the spline is fitted over frame indices as the thesis did.
    s : float
        Smoothing condition: each channel's fit ``g`` satisfies ``sum((g - y)**2) <= s`` (squared channel
        units summed over the clip's T frames, so the same ``s`` smooths a longer clip less).

    Returns
    -------
    ndarray, shape (T, C)

    Notes
    -----
    The loop over channels is inherent: with ``s > 0`` FITPACK places knots adaptively until *that channel's*
    residual meets ``s``, so every channel gets its own knot vector and there is no shared system to solve in
    one call. ``make_splrep`` takes 1-D ``y`` only, and ``make_splprep`` fits one parametric curve with shared
    knots and a single ``s`` summed over all channels, which is a different estimator from the thesis's. The
    loop is C compiled calls per clip (about 60 for a DeepMimic humanoid), not a loop over frames.
    """
    frames = np.arange(x.shape[0], dtype=np.float64)
    out = np.empty_like(x)
    with warnings.catch_warnings():
        # FITPACK warns when a tiny s cannot be met within its knot limit; the fit it returns is then the
        # closest it can get (near interpolation), which is the natural limit of a smaller s, not an error.
        warnings.simplefilter("ignore", RuntimeWarning)
        for c in range(x.shape[1]):
            out[:, c] = splev(frames, splrep(frames, x[:, c], k=SPLINE_DEGREE, s=s))
    return out


def savgol(x: np.ndarray, fps: float, *, window_length: int, polyorder: int) -> np.ndarray:
    """Savitzky-Golay filter along frames (``scipy.signal.savgol_filter``, ``axis=0``, edge mode
    ``"interp"``).

    Parameters
    ----------
    x : ndarray, shape (T, C)
    fps : float
        Unused (window given in frames; seconds are converted by the registry).
    window_length : int
        Odd number of frames, ``polyorder < window_length <= T``.
    polyorder : int
        Degree of the local polynomial; a polynomial of this degree passes through unchanged.

    Returns
    -------
    ndarray, shape (T, C)
    """
    return savgol_filter(x, window_length, polyorder, axis=0, mode="interp")


def des_coefficients(alpha: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
    """Transfer function ``(b, a)`` from the input ``x_t`` to the level ``a_t`` of eq. 2.3.

    Eliminating the trend ``b_t`` from eq. 2.3 gives the second-order linear recursion
    ``a_t = (2 - alpha - alpha beta) a_{t-1} - (1 - alpha) a_{t-2} + alpha x_t - alpha (1 - beta) x_{t-1}``,
    whose gain at frequency zero is 1 (a constant passes through).
    """
    b = np.array([alpha, -alpha * (1.0 - beta)])
    a = np.array([1.0, -(2.0 - alpha - alpha * beta), 1.0 - alpha])
    return b, a


def des(x: np.ndarray, fps: float, *, alpha: float, beta: float, horizon: float = 0.0) -> np.ndarray:
    """Double exponential smoothing (thesis eq. 2.3 and 2.4), causal, all channels in one lfilter per stage.

    Parameters
    ----------
    x : ndarray, shape (T, C)
    fps : float
        Unused: alpha and beta are per-frame constants, as in the thesis (so the same values smooth a 60 fps
        clip over half the time span of a 30 fps clip).
    alpha : float
        Level smoothing constant in (0, 1]; 1 returns the input.
    beta : float
        Trend smoothing constant in [0, 1].
    horizon : float
        ``h`` of eq. 2.4 in frames: frame t shows ``F_{t+h} = a_t + h b_t``. The default 0 shows the level
        ``a_t`` itself; h > 0 extrapolates along the trend, which offsets the lag of a causal filter.

    Returns
    -------
    ndarray, shape (T, C)

    Notes
    -----
    The first frame cannot be computed from the past, so ``a_0 = x_0`` and ``b_0 = 0``, as the thesis did.
    That start equals the recursion resting at ``x_0`` before the clip (``a_{-1} = x_0, b_{-1} = 0``), so
    filtering ``x - x_0`` from a zero state and adding ``x_0`` back is exact. The trend follows from the level
    by its own recursion, ``b_t = beta (a_t - a_{t-1}) + (1 - beta) b_{t-1}``, a second lfilter.
    """
    b, a = des_coefficients(alpha, beta)
    x0 = x[:1]
    level = lfilter(b, a, x - x0, axis=0)
    if horizon == 0.0:
        return level + x0
    trend = lfilter([beta, -beta], [1.0, beta - 1.0], level, axis=0)
    return level + horizon * trend + x0


def savgol_max_polyorder(window_length: int) -> int:
    """The highest polynomial order ``savgol_filter`` computes accurately for ``window_length``.

    ``savgol_coeffs`` solves a least-squares problem in the raw frame offsets -h .. h (h = half the window),
    whose conditioning grows like h ** polyorder: with h ** polyorder above about 1e13 its output is wrong by
    O(1) (a polynomial of that order no longer passes through; found by a property test). Keeping
    h ** polyorder <= 1e12 bounds the error on such a polynomial near 1e-4 of its size.
    """
    half = window_length // 2
    if half < 2:
        return window_length - 1
    return min(window_length - 1, math.floor(12.0 / math.log10(half) + 1e-9))


def _check_savgol(p: dict[str, Any], n_frames: int, fps: float) -> None:
    if p["window_length"] > n_frames:
        raise ValueError(
            f"savgol: parameter 'window_length' ({p['window_length']} frames) must not exceed the clip's "
            f"{n_frames} frames"
        )
    if p["polyorder"] >= p["window_length"]:
        raise ValueError(
            f"savgol: parameter 'polyorder' ({p['polyorder']}) must be below window_length "
            f"({p['window_length']})"
        )
    limit = savgol_max_polyorder(p["window_length"])
    if p["polyorder"] > limit:
        raise ValueError(
            f"savgol: parameter 'polyorder' ({p['polyorder']}) must be at most {limit} for window_length "
            f"{p['window_length']}: scipy's least-squares fit over frame offsets up to "
            f"{p['window_length'] // 2} loses all precision beyond (half-window ** polyorder <= 1e12)"
        )


def _check_bspline(p: dict[str, Any], n_frames: int, fps: float) -> None:
    if n_frames <= SPLINE_DEGREE:
        raise ValueError(f"bspline: the clip needs more than {SPLINE_DEGREE} frames, got {n_frames}")


# The smoothing condition of the thesis's B-spline (table 4.7's value as default); `spline` shares it.
SMOOTHING_CONDITION = Param("s", float, default=0.0041, low=0.0, help="max sum of squared residuals per channel")

register(Method(
    name="bspline",
    summary="smoothing cubic B-spline per channel (thesis 3.3, scipy splrep/splev)",
    params=(SMOOTHING_CONDITION,),
    filter=bspline,
    check=_check_bspline,
))
register(Method(
    name="savgol",
    summary="Savitzky-Golay filter (thesis 3.3, scipy savgol_filter)",
    params=(
        Param("window_length", int, default=21, low=1, unit="frames", seconds=True, odd=True,
              help="window in frames (odd), or seconds as '0.7s'"),
        Param("polyorder", int, default=3, low=0, help="polynomial order, below window_length"),
    ),
    filter=savgol,
    check=_check_savgol,
))
register(Method(
    name="des",
    summary="double exponential smoothing (thesis eq. 2.3/2.4), causal",
    params=(
        Param("alpha", float, default=0.51, low=0.0, low_open=True, high=1.0, help="level constant"),
        Param("beta", float, default=0.09, low=0.0, high=1.0, help="trend smoothing constant"),
        Param("horizon", float, default=0.0, low=0.0, unit="frames", help="h of eq. 2.4: frames to look ahead"),
    ),
    filter=des,
    causal=True,
))
