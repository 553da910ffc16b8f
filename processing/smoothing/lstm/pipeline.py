"""A trained network on a whole clip, with the network itself left out: the torch and ONNX paths share this.

``denoise_with(run, config, motion)`` cuts the clip's features into windows, calls ``run`` on batches of them
(the network: torch in :mod:`processing.training.infer`, onnxruntime in
:mod:`processing.smoothing.lstm.runtime`), puts the predictions back together and decodes them to rotations.
Nothing here imports torch.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from processing import rotations as rot
from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.smoothing.holds import fill_holds
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.features import decode_quats
from processing.smoothing.lstm.inputs import heading_of, network_input, turned_root
from processing.smoothing.lstm.windows import cut, cut_context, stitch, stitch_context

__all__ = ["BATCH_WINDOWS", "BATCH_FRAMES", "kept_mask", "held_filled", "denoise_with", "zero_correction_output",
           "trained_for", "check_skeleton", "cached_loader"]

T = TypeVar("T")

# Windows per network call, and frames: bound memory on long clips (a causal window per frame, or a few long
# windows of a convolutional network) without a per-frame loop.
BATCH_WINDOWS = 4096
BATCH_FRAMES = 4096 * 128


def kept_mask(skeleton: Skeleton, config: ModelConfig) -> np.ndarray:
    """(J,) bool: joints whose output is the input's last block unchanged.

    Fixed joints (DeepMimic's wrists) carry no data of their own, so the network must not invent motion for them;
    the root too unless ``config.correct_root``.
    """
    keep = np.array(skeleton.fixed, dtype=bool)
    if not config.correct_root:
        keep[0] = True
    return keep


def held_filled(motion: Motion, config: ModelConfig) -> Motion:
    """``motion`` with its held poses filled (rotations and translation) when ``config.fill_holds``: what every
    caller of :func:`denoise_with` gives it, at inference, in training and in validation alike."""
    return fill_holds(motion) if config.fill_holds else motion


def zero_correction_output(windows: np.ndarray, config: ModelConfig) -> np.ndarray:
    """What a network whose correction is zero outputs on ``windows`` (N, L, C * F), without running it.

    A scale network's first estimate (:func:`processing.smoothing.lstm.descale.first_estimate`); a per-joint
    pose network's last input block, the filtered pose (``filtered * exp(0) + 0``). The same float32 numbers
    as the graph, ``+ 0`` included (a negative zero comes out positive, as there).
    """
    if config.target == "scale":
        from processing.smoothing.lstm.descale import first_estimate

        return first_estimate(windows, config.any_skeleton)
    windows = np.asarray(windows, dtype=np.float32)
    return windows[..., -(windows.shape[-1] // config.input_copies):] + np.float32(0.0)


def denoise_with(run: Callable[[np.ndarray], np.ndarray], config: ModelConfig, motion: Motion,
                 any_length: bool = True) -> np.ndarray:
    """Smoothed local rotations of ``motion`` (its held poses already filled: :func:`held_filled`).

    Parameters
    ----------
    run : the network: (N, L, C * F) float32 windows -> (N, L, F) outputs
    config : its ModelConfig
    motion : Motion with rotations (T, J, 4); any T >= 1 (see :mod:`windows` for the padding)
    any_length : ``run`` takes windows of any length L. Then a convolutional network
        (:attr:`ModelConfig.context`) gets long windows with a margin of its receptive field
        (:func:`windows.cut_context`); otherwise, and for an LSTM, windows of ``config.seq_len`` frames.

    Returns
    -------
    ndarray, shape (T, J, 4): unit quaternions, unrolled in time.
    """
    if config.target == "scale":
        return _descaled(run, config, motion, any_length)
    q = rot.unroll(motion.rotations, axis=0)
    heading = heading_of(motion, config)
    feats = network_input(turned_root(motion, rot.quat_conjugate(heading)), config)
    windows, back = _windows(config, feats, any_length)
    n_features = motion.n_joints * config.feature_width
    out = _batched(run, windows)
    keep = np.repeat(kept_mask(motion.skeleton, config), config.feature_width)
    out = np.where(keep, windows[..., -n_features:], out)
    smoothed = decode_quats(back(out), config.representation)
    smoothed[:, 0] = rot.quat_multiply(heading, smoothed[:, 0])
    # Fixed joints are copied exactly, not round-tripped through the features.
    fixed = np.asarray(motion.skeleton.fixed)
    smoothed[:, fixed] = q[:, fixed]
    return rot.normalise(rot.unroll(smoothed, axis=0))


def _windows(config: ModelConfig, x: np.ndarray,
             any_length: bool) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]:
    """The inference windows (N, L, F) float32 of the features ``x`` (T, F), and the function that puts the
    network's outputs on them (N, L, G) back together into (T, G)."""
    n_frames = len(x)
    margin = config.context
    # Copies: one window of a short clip is a read-only view of the features, which torch warns about.
    if margin is not None and any_length:
        return np.array(cut_context(x, margin), dtype=np.float32), lambda out: stitch_context(out, n_frames, margin)
    windows = cut(x, config.seq_len, config.window, stride=1 if config.window == "causal" else 0)
    return np.array(windows, dtype=np.float32), lambda out: stitch(out, n_frames, config.seq_len, config.window)


def _batched(run: Callable[[np.ndarray], np.ndarray], x: np.ndarray, scale: int = 1) -> np.ndarray:
    """``run`` on the sequences ``x`` (N, L, F), in calls of at most ``scale`` x :data:`BATCH_WINDOWS`
    sequences and ``scale`` x :data:`BATCH_FRAMES` frames."""
    step = scale * max(1, min(BATCH_WINDOWS, BATCH_FRAMES // x.shape[1]))
    return np.concatenate([run(x[i:i + step]) for i in range(0, len(x), step)])


def _descaled(run: Callable[[np.ndarray], np.ndarray], config: ModelConfig, motion: Motion,
              any_length: bool) -> np.ndarray:
    """:func:`denoise_with` for a scale network: the log-factors it predicts divided out, then the filters."""
    from processing.smoothing import smooth
    from processing.smoothing.lstm.descale import apply_logscale, bound_logscale, fade_root, scale_input

    inp = scale_input(motion, config.destep, config.run_model)
    if config.any_skeleton:
        logscale = _per_joint_run(run, config, motion, inp.features, any_length)
    else:
        windows, back = _windows(config, inp.features, any_length)
        logscale = back(_batched(run, windows))
    # The correction bounded to the factors the noise gives (a guard: on BEDLAM this design made large wrong ones).
    logscale = bound_logscale(logscale, inp.levels)
    keep = kept_mask(motion.skeleton, config)
    logscale = np.where(keep, inp.levels, logscale)
    if config.root_fade is not None:  # only with correct_root (ModelConfig checks)
        logscale[:, 0] = fade_root(logscale[:, 0], inp.levels[:, 0], np.linalg.norm(inp.rotvecs[:, 0], axis=-1),
                                   config.root_fade)
    smoothed = apply_logscale(motion, inp, logscale)
    for f in config.filters:
        smoothed = smooth(smoothed, f["method"], **f.get("params", {}))
    return rot.normalise(rot.unroll(smoothed.rotations, axis=0))


def _per_joint_run(run: Callable[[np.ndarray], np.ndarray], config: ModelConfig, motion: Motion,
                   features: np.ndarray, any_length: bool) -> np.ndarray:
    """An any-skeleton scale network's log-factors (T, J): each joint's features and geometry
    (:mod:`processing.smoothing.lstm.geometry`) cut into windows, one sequence per window and joint."""
    from processing.smoothing.lstm.descale import INPUTS
    from processing.smoothing.lstm.geometry import GEOMETRY, from_per_joint, joint_geometry, per_joint

    t, j = motion.n_frames, motion.n_joints
    geometry = np.broadcast_to(joint_geometry(motion.skeleton)[None], (t, j, GEOMETRY))
    joined = np.concatenate([features.reshape(t, j, INPUTS), geometry], axis=-1).reshape(t, -1)
    windows, back = _windows(config, joined, any_length)
    # Four times the windows of a whole-skeleton call: a sequence here holds one joint's numbers, not all.
    return back(from_per_joint(_batched(run, per_joint(windows, INPUTS + GEOMETRY), scale=4), j))


def trained_for(recorded: dict[str, Any], skeleton: Skeleton) -> bool:
    """Whether ``skeleton`` has the joint names and parents a model records (its metadata's ``skeleton``)."""
    return (list(skeleton.joint_names) == list(recorded["joint_names"])
            and [int(p) for p in skeleton.parents] == [int(p) for p in recorded["parents"]])


def check_skeleton(recorded: dict[str, Any], skeleton: Skeleton, path: str, where: str = "motion",
                   any_skeleton: bool = False) -> None:
    """ValueError unless ``skeleton`` has the joint names and parents a model was trained for (``recorded``);
    nothing to check for an ``any_skeleton`` model (:attr:`ModelConfig.any_skeleton`)."""
    if any_skeleton:
        return
    if not trained_for(recorded, skeleton):
        names = skeleton.joint_names
        raise ValueError(
            f"{path}: checkpoint was trained for skeleton {recorded['name']!r} "
            f"({len(recorded['joint_names'])} joints) but the {where} uses skeleton "
            f"{skeleton.name!r} ({len(names)} joints); train a model for it with `jitterlab train-lstm`"
        )


def cached_loader(load: Callable[[str], T], what: str) -> Callable[[str | Path], T]:
    """``load`` remembering the last few files by path, modification time and size (a changed file is read
    again); a missing file is a FileNotFoundError naming it as ``what``."""

    @lru_cache(maxsize=8)
    def cached(path: str, mtime_ns: int, size: int) -> T:
        return load(path)

    def load_cached(path: str | Path) -> T:
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"{p}: no such {what} file")
        st = p.stat()
        return cached(str(p.resolve()), st.st_mtime_ns, st.st_size)

    load_cached.cache_clear = cached.cache_clear  # type: ignore[attr-defined]
    return load_cached
