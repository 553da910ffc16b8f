"""The run model's forward-backward, compiled: emissions and both recursions in one pass per joint.

:func:`processing.smoothing.lstm.runmodel.run_posterior` spent most of its time here as numpy: each frame of the
recursion is a few operations on a (J, K) array, so the interpreter's cost per call, not the arithmetic, set the
speed (1,800 frames x 2 passes x 6 calls), and the (T, J, K) emission arrays (19 MB each on 21 joints and 64
levels) took ten passes through memory each. Compiled with numba, one joint's emissions (T, K) are made as the
forward pass reaches them and stay in cache for the backward pass; the arithmetic is that of the numpy version
it replaced (the tests hold it to the textbook dense forward-backward, tests/processing/test_run_model.py).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["posterior_mean"]

# Below this exponent exp() is exactly 0.0 in float64: skipping it changes no result.
_UNDERFLOW = -745.2


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _joint_emissions(spike: np.ndarray, core: np.ndarray, core_gain: np.ndarray, tail_gain: np.ndarray,
                     unseen: np.ndarray, levels: np.ndarray, tail_c: float, max_ratio: float,
                     enter: np.ndarray, leave: np.ndarray) -> None:
    """One joint's likelihoods of entering and leaving each level, relative to staying, into (T, K) arrays."""
    n_frames, n_levels = enter.shape
    tail_l = np.exp(tail_c * levels * levels)  # the tail's exp(c (x -+ l)^2) = exp(c x^2) exp(c l^2) exp(-+2 c x l)
    for t in range(n_frames):
        x, c = spike[t], core[t]
        if unseen[t]:
            enter[t, :] = 1.0
            leave[t, :] = 1.0
            continue
        tail_x = np.exp(tail_c * x * x) * tail_gain[t]
        for k in range(n_levels):
            lv = levels[k]
            cross = np.exp(-2.0 * tail_c * x * lv)
            a, b = c * (x - lv) ** 2, c * (x + lv) ** 2
            e = core_gain[t] * np.exp(a) if a > _UNDERFLOW else 0.0
            d = core_gain[t] * np.exp(b) if b > _UNDERFLOW else 0.0
            enter[t, k] = min(e + tail_x * tail_l[k] * cross, max_ratio)
            leave[t, k] = min(d + tail_x * tail_l[k] / cross, max_ratio)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def posterior_mean(spike: np.ndarray, core: np.ndarray, core_gain: np.ndarray, tail_gain: np.ndarray,
                   unseen: np.ndarray, levels: np.ndarray, enter_prior: np.ndarray, leave_p: float,
                   p_off: float, p_stay: float, tail_c: float, max_ratio: float) -> np.ndarray:
    """The posterior mean level per frame and joint of the chain "off" / "on at level k".

    Parameters
    ----------
    spike, core, core_gain, tail_gain : ndarray, shape (T, J) float64
        The step and its evidence model: entering level ``l`` has the relative likelihood
        ``core_gain exp(core (x - l)^2) + tail_gain exp(tail_c (x - l)^2)``, leaving it the same at ``x + l``.
    unseen : ndarray, shape (T, J) bool
        Steps that favour no level (all likelihoods 1).
    levels, enter_prior : ndarray, shape (K,)
        The levels and the probability of going from off to each.
    leave_p, p_off, p_stay : float
        On -> off, off -> off, on -> on.
    tail_c, max_ratio : float
        The tail's exponent factor (``-0.5 / outlier_sd^2``) and the largest likelihood ratio a frame may have.

    Returns
    -------
    ndarray, shape (T, J): the sum over levels of each level's posterior times the level.
    """
    n_frames, n_joints = spike.shape
    n_levels = levels.shape[0]
    out = np.zeros((n_frames, n_joints))
    enter, leave = np.empty((n_frames, n_levels)), np.empty((n_frames, n_levels))
    f_on, f_off = np.empty((n_frames, n_levels)), np.empty(n_frames)
    b_on, b_next = np.empty(n_levels), np.empty(n_levels)
    for j in range(n_joints):
        _joint_emissions(spike[:, j], core[:, j], core_gain[:, j], tail_gain[:, j], unseen[:, j], levels, tail_c,
                         max_ratio, enter, leave)
        # Forward, each frame's messages normalised (their scale cancels in the posterior).
        f_off[0] = 1.0  # a clip starts off a run (its first step is not seen)
        f_on[0, :] = 0.0
        for t in range(1, n_frames):
            off, z = f_off[t - 1] * p_off, 0.0
            for k in range(n_levels):
                off += f_on[t - 1, k] * leave[t, k] * leave_p
            for k in range(n_levels):
                f_on[t, k] = f_off[t - 1] * enter[t, k] * enter_prior[k] + p_stay * f_on[t - 1, k]
                z += f_on[t, k]
            z += off
            f_off[t] = off / z
            for k in range(n_levels):
                f_on[t, k] /= z
        # Backward, the posterior of each frame made as its message is.
        b_off = 1.0
        b_on[:] = 1.0
        for t in range(n_frames - 1, -1, -1):
            num, den = 0.0, f_off[t] * b_off
            for k in range(n_levels):
                g = f_on[t, k] * b_on[k]
                num += g * levels[k]
                den += g
            out[t, j] = num / den
            if t == 0:
                break
            off, z = p_off * b_off, 0.0
            for k in range(n_levels):
                off += enter[t, k] * enter_prior[k] * b_on[k]
            for k in range(n_levels):
                b_next[k] = leave[t, k] * leave_p * b_off + p_stay * b_on[k]
                z += b_next[k]
            z += off
            b_off = off / z
            for k in range(n_levels):
                b_on[k] = b_next[k] / z
    return out
