"""Apply a registered smoothing method to a Motion or to plain channel arrays."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from processing.smoothing.registry import Method, get, resolve

if TYPE_CHECKING:
    from processing.motion import Motion

__all__ = ["smooth", "smooth_channels", "switch"]


def smooth(motion: Motion, method: str, *, translation: bool = False, fill_holds: bool = False,
           **params: Any) -> Motion:
    """Smooth ``motion`` with the registered ``method`` and return a new Motion.

    Channel filters (thesis 3.3) see the rotations as unrolled quaternion channels: the (T, J, 4) quaternions
    are made continuous in time (``processing.rotations.unroll``: no sign flips between frames), reshaped to
    (T, 4 J), filtered along the frame axis all at once, and renormalised to unit quaternions.

    Parameters
    ----------
    motion : Motion
        Rotations (T, J, 4) scalar-last unit quaternions, translation (T, 3), ``fps``.
    method : str
        A name from :func:`processing.smoothing.names`.
    translation : bool, optional
        Also smooth the root translation (T, 3) with the same filter and parameters. Default False: the thesis
        smoothed rotations only, and the noise models perturb rotations only.
    fill_holds : bool, optional
        First fill held poses (frames equal to the one before them: a tracker that lost its subject) by
        interpolation, rotations and translation (:func:`processing.smoothing.holds.fill_holds`), so that
        any method sees them as the gaps they are. Default False; the shipped learned smoothers fill anyway.
    **params
        The method's parameters; see :func:`processing.smoothing.registry.resolve` for validation and the
        frames/seconds convention.

    Returns
    -------
    Motion
        Same skeleton, fps and metadata; rotations (T, J, 4) unit quaternions.

    Raises
    ------
    ValueError
        Unknown method, unknown or out-of-range parameter (named with its limit).
    """
    m = get(method)
    switch("translation", translation)
    if switch("fill_holds", fill_holds):
        from processing.smoothing.holds import fill_holds as fill

        motion = fill(motion)
    n_frames = int(motion.rotations.shape[0])
    used = resolve(m, params, n_frames=n_frames, fps=float(motion.fps))
    if m.apply is not None:
        if translation:
            raise ValueError(f"method {m.name!r} smooths rotations only; translation=True is not supported")
        out = m.apply(motion, **used)
        _check_unit(m, out.rotations)
        return out

    from processing import rotations

    q = rotations.unroll(motion.rotations, axis=0)
    filtered = _run(m, q.reshape(n_frames, -1), motion.fps, used).reshape(q.shape)
    _check_nonzero(m, filtered)
    changes: dict[str, np.ndarray] = {"rotations": rotations.normalise(filtered)}
    if translation:
        changes["translation"] = _run(m, np.asarray(motion.translation, dtype=np.float64), motion.fps, used)
    return motion.replace(**changes)


def switch(name: str, value: Any) -> bool:
    """``value`` of :func:`smooth`'s own switch ``name`` (not a method parameter); ValueError unless a bool."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return value


def smooth_channels(x: np.ndarray, method: str, *, fps: float, **params: Any) -> np.ndarray:
    """Filter plain channels ``x`` of shape (T, C) (or (T,)) along axis 0 with a channel-filter ``method``.

    No unrolling or renormalising: this is the filter itself, as tests and benchmarks use it.
    """
    m = get(method)
    if m.filter is None:
        raise ValueError(f"method {m.name!r} needs a whole Motion; use smooth(motion, {m.name!r}, ...)")
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim not in (1, 2) or arr.shape[0] == 0:
        raise ValueError(f"x must have shape (T,) or (T, C) with T >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("x contains NaN or infinite values")
    used = resolve(m, params, n_frames=int(arr.shape[0]), fps=float(fps))
    two_d = arr.reshape(arr.shape[0], -1)
    return _run(m, two_d, fps, used).reshape(arr.shape)


def _run(m: Method, x: np.ndarray, fps: float, used: dict[str, Any]) -> np.ndarray:
    assert m.filter is not None  # internal invariant: callers dispatch apply-methods elsewhere
    out = m.filter(np.ascontiguousarray(x, dtype=np.float64), float(fps), **used)
    out = np.asarray(out, dtype=np.float64)
    if out.shape != x.shape:
        raise RuntimeError(f"method {m.name!r} returned shape {out.shape} for input {x.shape}")
    return out


def _check_nonzero(m: Method, q: np.ndarray) -> None:
    norms = np.linalg.norm(q, axis=-1)
    bad = ~np.isfinite(norms) | (norms < 1e-8)
    if bad.any():
        t, j = np.argwhere(bad)[0]
        raise ValueError(
            f"method {m.name!r} produced a zero or non-finite quaternion (frame {t}, joint {j}); "
            "its parameters smooth too little data to renormalise"
        )


def _check_unit(m: Method, q: np.ndarray) -> None:
    norms = np.linalg.norm(np.asarray(q), axis=-1)
    if not np.all(np.isfinite(norms)) or np.max(np.abs(norms - 1.0)) > 1e-6:
        raise RuntimeError(f"method {m.name!r} returned rotations that are not unit quaternions")
