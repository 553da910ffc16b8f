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
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.features import decode_quats
from processing.smoothing.lstm.inputs import heading_of, network_input, turned_root
from processing.smoothing.lstm.windows import cut, stitch

__all__ = ["BATCH_WINDOWS", "kept_mask", "denoise_with", "trained_for", "check_skeleton", "cached_loader"]

T = TypeVar("T")

# Windows per network call: bounds memory on long clips (a causal window per frame) without a per-frame loop.
BATCH_WINDOWS = 4096


def kept_mask(skeleton: Skeleton, config: ModelConfig) -> np.ndarray:
    """(J,) bool: joints whose output is the input's last block unchanged.

    Fixed joints (DeepMimic's wrists) carry no data of their own, so the network must not invent motion for them;
    the root too unless ``config.correct_root``.
    """
    keep = np.array(skeleton.fixed, dtype=bool)
    if not config.correct_root:
        keep[0] = True
    return keep


def denoise_with(run: Callable[[np.ndarray], np.ndarray], config: ModelConfig, motion: Motion) -> np.ndarray:
    """Smoothed local rotations of ``motion``.

    Parameters
    ----------
    run : the network: (N, L, C * F) float32 windows -> (N, L, F) outputs
    config : its ModelConfig
    motion : Motion with rotations (T, J, 4); any T >= 1 (see :mod:`windows` for the padding)

    Returns
    -------
    ndarray, shape (T, J, 4): unit quaternions, unrolled in time.
    """
    if config.target == "scale":
        return _descaled(run, config, motion)
    q = rot.unroll(motion.rotations, axis=0)
    heading = heading_of(motion, config)
    feats = network_input(turned_root(motion, rot.quat_conjugate(heading)), config)
    stride = 1 if config.window == "causal" else 0
    # A copy: one window of a short clip is a read-only view of the features, which torch warns about.
    windows = np.array(cut(feats, config.seq_len, config.window, stride=stride), dtype=np.float32)
    n_features = motion.n_joints * config.feature_width
    out = np.concatenate([run(windows[i:i + BATCH_WINDOWS]) for i in range(0, len(windows), BATCH_WINDOWS)])
    keep = np.repeat(kept_mask(motion.skeleton, config), config.feature_width)
    out = np.where(keep, windows[..., -n_features:], out)
    smoothed = decode_quats(stitch(out, motion.n_frames, config.seq_len, config.window), config.representation)
    smoothed[:, 0] = rot.quat_multiply(heading, smoothed[:, 0])
    # Fixed joints are copied exactly, not round-tripped through the features.
    fixed = np.asarray(motion.skeleton.fixed)
    smoothed[:, fixed] = q[:, fixed]
    return rot.normalise(rot.unroll(smoothed, axis=0))


def _descaled(run: Callable[[np.ndarray], np.ndarray], config: ModelConfig, motion: Motion) -> np.ndarray:
    """:func:`denoise_with` for a scale network: the log-factors it predicts divided out, then the filters."""
    from processing.smoothing import smooth
    from processing.smoothing.lstm.descale import apply_logscale, bound_logscale, fade_root, scale_input

    inp = scale_input(motion, config.destep)
    if config.any_skeleton:
        out = _per_joint_run(run, config, motion, inp.features)
    else:
        windows = np.array(cut(inp.features, config.seq_len, config.window, stride=0), dtype=np.float32)
        out = np.concatenate([run(windows[i:i + BATCH_WINDOWS]) for i in range(0, len(windows), BATCH_WINDOWS)])
    # The correction bounded to the factors the noise gives (a guard: on BEDLAM this design made large wrong ones).
    logscale = bound_logscale(stitch(out, motion.n_frames, config.seq_len, config.window), inp.levels)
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
                   features: np.ndarray) -> np.ndarray:
    """An any-skeleton scale network's (N, L, J) output: each joint's features and geometry
    (:mod:`processing.smoothing.lstm.geometry`) cut into windows, one sequence per window and joint."""
    from processing.smoothing.lstm.descale import INPUTS
    from processing.smoothing.lstm.geometry import GEOMETRY, from_per_joint, joint_geometry, per_joint

    t, j = motion.n_frames, motion.n_joints
    geometry = np.broadcast_to(joint_geometry(motion.skeleton)[None], (t, j, GEOMETRY))
    joined = np.concatenate([features.reshape(t, j, INPUTS), geometry], axis=-1).reshape(t, -1)
    seqs = per_joint(np.asarray(cut(joined, config.seq_len, config.window, stride=0), dtype=np.float32),
                     INPUTS + GEOMETRY)
    step = BATCH_WINDOWS * 4
    out = np.concatenate([run(seqs[i:i + step]) for i in range(0, len(seqs), step)])
    return from_per_joint(out, j)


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
